#!/usr/bin/env python3
"""
Benchmark session logging and replay against baselines measured in the same run.

1. The planner node at 1 kHz with and without logging: CPU per tick and late ticks.
2. MCAP encoding alone: the package's McapFile taking batches against the mcap package's Writer
   taking one message per call, the same serialised messages (CPU per message).
3. Log write throughput: the node's BagWriterProcess (serialise + queue + batches piped to a
   child process that writes them) against a bare mcap Writer fed the same messages.
   `--writer`: only the batch encoder's share of the writer: N serialised messages through
   the writer process's bag (BagFiles, batches of 250 and a flush per 5 batches, as at 1 kHz)
   with its McapFile and with the mcap package's Writer in its place, same run.
4. Replay throughput at full speed (no pacing) against reading the same bag with rosbags.
5. `--damaged`: a real session bag of about 100 MB (the node at 1 kHz, logging on) and a copy
   with damaged chunks (a byte inserted into 20 chunks, 20 more with bytes flipped, one chunk
   duplicated, 1 MB of junk appended): `gait bag info`, `gait bag recover`, `replay` and
   `gait replan` on each, wall time (replay and replan refuse the damaged copy after reading it).
Goals (issues 4, 10, 19): logging adds <= 10 % CPU (writer process included) and no late
ticks; replay >= 20 k msg/s; every tool on the damaged bag within 3x its time on the bag whole.
Run: .venv/bin/python bench/bench_bag.py [--seconds 20] [--messages 100000]
     .venv/bin/python bench/bench_bag.py --writer [--messages 100000]
     .venv/bin/python bench/bench_bag.py --damaged [--size-mb 100] [--bag DIR]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from bench_node import figures, FLOOR, REPO, run_publisher  # noqa: E402


def poses(count):
    from geometry_msgs.msg import PoseStamped
    message = PoseStamped()
    message.header.frame_id = 'odom'
    for i in range(count):
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(i * 1_000_000, 10 ** 9)
        message.pose.position.x = i * 0.0012
        message.pose.orientation.w = 1.0
        yield i * 1_000_000, message


def write_throughput(directory, count):
    from mcap.writer import CompressionType, Writer
    from rclpy.serialization import serialize_message

    from saddle_planner.bag.definitions import full_definition
    from saddle_planner.bag.topics import Topic
    from saddle_planner.bag.writer_process import BagWriterProcess

    start = time.perf_counter()
    with open(os.path.join(directory, 'bare.mcap'), 'wb') as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile='ros2')
        schema = writer.register_schema('geometry_msgs/msg/PoseStamped', 'ros2msg',
                                        full_definition('geometry_msgs/msg/PoseStamped').encode())
        channel = writer.register_channel('/com_setpoint', 'cdr', schema)
        for stamp, message in poses(count):
            writer.add_message(channel, stamp, serialize_message(message), stamp)
        writer.finish()
    bare = count / (time.perf_counter() - start)

    start = time.perf_counter()
    bag = BagWriterProcess(os.path.join(directory, 'session'),
                           [Topic('/com_setpoint', 'geometry_msgs/msg/PoseStamped')])
    for stamp, message in poses(count):
        while bag.pending > 50_000:
            time.sleep(0.001)
        bag.write('/com_setpoint', serialize_message(message), stamp)
    bag.close(timeout=120)
    process = count / (time.perf_counter() - start)
    return bare, process, os.path.join(directory, 'session')


class McapWriterFile:
    """The mcap package's Writer behind McapFile's interface (the baseline of `writer_cost`)."""

    def __init__(self, stream, profile, library, chunk_size=1 << 20):
        from mcap.writer import CompressionType, Writer
        self._stream = stream
        self._writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                              enable_data_crcs=True)
        self._writer.start(profile, library)
        self.open_messages, self.chunk_full = 0, False      # Writer ends full chunks itself

    @property
    def size(self):
        return self._stream.tell()

    def register_schema(self, name, encoding, data):
        return self._writer.register_schema(name, encoding, data)

    def register_channel(self, topic, message_encoding, schema_id, metadata):
        return self._writer.register_channel(topic, message_encoding, schema_id, metadata)

    def add_metadata(self, name, mapping):
        self._writer.add_metadata(name, mapping)

    def add_messages(self, messages, channel_ids):
        add = self._writer.add_message
        for topic, data, log_time, publish_time in messages:
            add(channel_ids[topic], log_time, data, publish_time)
        self.open_messages += len(messages)

    def flush(self):
        self._writer.flush()
        self.open_messages = 0

    def finish(self):
        self._writer.finish()


def writer_cost(directory, count, batch=250, flushes_every=5, repeats=3):
    """
    CPU per message of the writer process's bag with its batch encoder and with mcap's Writer.

    The same serialised PoseStamped through BagFiles (what the child does with each batch it
    receives, metadata.yaml at each flush included) in batches of `batch`, a flush every
    `flushes_every` batches (1 kHz: ~250 messages every 50 ms, a flush every 0.25 s), once with
    McapFile and once with the mcap package's Writer in its place; best of `repeats`.
    """
    from rclpy.serialization import serialize_message

    from saddle_planner.bag import mcap_file, writer_process
    from saddle_planner.bag.topics import Topic

    messages = [('/com_setpoint', serialize_message(message), stamp, stamp)
                for stamp, message in poses(count)]
    topic = Topic('/com_setpoint', 'geometry_msgs/msg/PoseStamped')
    topic.schema = topic.definition()
    encoder, results = mcap_file.McapFile, {}
    try:
        for run in range(repeats):
            for name, kind in (('McapFile', encoder), ('mcap Writer', McapWriterFile)):
                mcap_file.McapFile = kind           # what BagFiles opens each file with
                start = time.process_time()
                bag = writer_process.BagFiles(os.path.join(directory, f'cost_{name}_{run}'),
                                              [topic])
                for index, first in enumerate(range(0, count, batch)):
                    bag.write_batch(messages[first:first + batch])
                    if index % flushes_every == flushes_every - 1:
                        bag.flush()
                bag.close()
                assert bag.error is None and bag.written == count, bag.error
                cost = (time.process_time() - start) / count * 1e6
                results[name] = min(results.get(name, cost), cost)
    finally:
        mcap_file.McapFile = encoder
    return results['McapFile'], results['mcap Writer']


def encoder_cost(directory, count, batch=200):
    """
    CPU per message of the MCAP encoding alone (messages serialised beforehand).

    The mcap package's Writer, one add_message per message (the baseline), against the
    package's McapFile taking batches of `batch` (what a 1 kHz session sends the child every
    50 ms); both zstd, both with their chunk and data CRCs.
    """
    from mcap.writer import CompressionType, Writer
    from rclpy.serialization import serialize_message

    from saddle_planner.bag.definitions import full_definition
    from saddle_planner.bag.mcap_file import McapFile

    type_name = 'geometry_msgs/msg/PoseStamped'
    definition = full_definition(type_name).encode()
    messages = [('/com_setpoint', serialize_message(message), stamp, stamp)
                for stamp, message in poses(count)]
    start = time.process_time()
    with open(os.path.join(directory, 'encode_mcap.mcap'), 'wb') as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD, enable_data_crcs=True)
        writer.start(profile='ros2')
        channel = writer.register_channel(
            '/com_setpoint', 'cdr', writer.register_schema(type_name, 'ros2msg', definition))
        for _, data, log_time, publish_time in messages:
            writer.add_message(channel, log_time, data, publish_time)
        writer.finish()
    baseline = (time.process_time() - start) / count * 1e6
    start = time.process_time()
    with open(os.path.join(directory, 'encode_ours.mcap'), 'wb') as stream:
        mcap = McapFile(stream, 'ros2', 'bench')
        ids = {'/com_setpoint': mcap.register_channel(
            '/com_setpoint', 'cdr', mcap.register_schema(type_name, 'ros2msg', definition), {})}
        for first in range(0, count, batch):
            mcap.add_messages(messages[first:first + batch], ids)
            if mcap.chunk_full:
                mcap.flush()
        mcap.finish()
    ours = (time.process_time() - start) / count * 1e6
    return baseline, ours


def replay_throughput(bag_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores

    from saddle_planner.bag.reader import Bag
    from saddle_planner.node.replay import parse_args, Player

    start = time.perf_counter()
    count = 0
    with AnyReader([__import__('pathlib').Path(bag_path)]) as reader:
        for _ in reader.messages():
            count += 1
    rosbags_raw = count / (time.perf_counter() - start)
    store = get_typestore(Stores.ROS2_JAZZY)
    start = time.perf_counter()
    with AnyReader([__import__('pathlib').Path(bag_path)], default_typestore=store) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
    rosbags_decoded = count / (time.perf_counter() - start)

    rclpy.init()
    node = rclpy.create_node('bench_replay')
    player = Player(node, Bag(bag_path), parse_args([bag_path, '--rate', '1000000']))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    start = time.perf_counter()
    player.play_once(executor, rclpy.ok)
    replay = player.published / (time.perf_counter() - start)
    node.destroy_node()
    rclpy.shutdown()
    return rosbags_raw, rosbags_decoded, replay, count


def record_session(directory, size_mb, env):
    """Run the planner at 1 kHz, logging, until its bag holds `size_mb` MB; return the bag."""
    import signal
    bag = os.path.join(directory, 'session')
    process = subprocess.Popen(
        [sys.executable, '-m', 'saddle_planner.node.main', '--ros-args', '-r', '__ns:=/bench',
         '-p', 'rate_hz:=1000.0', '-p', f'log.directory:={bag}', '-p', 'command_timeout:=0.0'],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while True:
            time.sleep(1.0)
            size = sum(os.path.getsize(os.path.join(bag, name)) for name in os.listdir(bag)
                       if name.endswith('.mcap')) if os.path.isdir(bag) else 0
            if size >= size_mb * 1e6 or process.poll() is not None:
                break
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(60)
    return bag


def damage_copy(bag, directory):
    """Copy the bag's file with damaged chunks (see the module docstring); return the copy."""
    import random

    from saddle_planner.bag.reader import chunk_header
    source = sorted(name for name in os.listdir(bag) if name.endswith('.mcap'))[0]
    with open(os.path.join(bag, source), 'rb') as stream:
        data = bytearray(stream.read())
    chunks, pos = [], data.find(b'\x06', 8)
    while pos >= 0:
        header = chunk_header(data, pos)
        if header is not None:
            chunks.append((pos, header.end))
            pos = header.end
        pos = data.find(b'\x06', pos + 1)
    random.seed(19)
    picked = sorted(random.sample(range(1, len(chunks) - 1), 41))
    inserted, flipped = picked[:20], picked[20:40]        # and picked[40] duplicated
    for index in reversed(picked):        # from the end, so that offsets stay valid
        offset, end = chunks[index]
        middle = (offset + end) // 2
        if index in inserted:
            data[middle:middle] = b'\x00'
        elif index in flipped:
            data[middle] ^= 0x5A
        else:
            data[end:end] = data[offset:end]
    data += os.urandom(1 << 20)
    path = os.path.join(directory, 'damaged.mcap')
    with open(path, 'wb') as stream:
        stream.write(data)
    return path, len(chunks)


def damaged_case(args, env):
    """Time every bag tool on a ~100 MB session bag and on a damaged copy (goal: <= 3x)."""
    with tempfile.TemporaryDirectory() as workdir:
        bag = args.bag or record_session(workdir, args.size_mb, env)
        damaged, chunks = damage_copy(bag, workdir)
        size = os.path.getsize(damaged) / 1e6
        print(f'bag {bag}: {chunks} chunks; damaged copy {size:.1f} MB (20 chunks with a byte '
              f'inserted, 20 with a byte flipped, one duplicated, 1 MB of junk appended)')
        gait = [sys.executable, '-m', 'saddle_planner']
        tools = {
            'gait bag info': lambda path: gait + ['bag', 'info', path],
            'gait bag recover': lambda path: gait + ['bag', 'recover', path,
                                                     os.path.join(workdir, f'out{time.time()}')],
            'replay --rate 1e6': lambda path: [
                sys.executable, '-m', 'saddle_planner.node.replay', path, '--rate', '1000000'],
            'gait replan': lambda path: gait + ['replan', path],
        }
        print(f'\n{"tool":20} {"whole s":>8} {"damaged s":>10} {"ratio":>6}  goal <= 3x')
        for name, command in tools.items():
            seconds = []
            for path in (bag, damaged):
                start = time.perf_counter()
                result = subprocess.run(command(path), env=env, capture_output=True, text=True)
                seconds.append(time.perf_counter() - start)
                if path == bag and result.returncode != 0:
                    print(f'  {name} failed on the whole bag: {result.stderr.strip()[-300:]}')
            ratio = seconds[1] / seconds[0]
            print(f'{name:20} {seconds[0]:8.2f} {seconds[1]:10.2f} {ratio:6.2f}  '
                  f'{"met" if ratio <= 3.0 else "NOT met"}')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=20.0)
    parser.add_argument('--messages', type=int, default=100_000)
    parser.add_argument('--damaged', action='store_true',
                        help='only the damaged-bag case (item 5 above)')
    parser.add_argument('--writer', action='store_true',
                        help="only the batch encoder's share of the writer (item 3 above)")
    parser.add_argument('--size-mb', type=float, default=100.0)
    parser.add_argument('--bag', help='an existing session bag for --damaged (else recorded)')
    args = parser.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '96'),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    os.environ.update(ROS_DOMAIN_ID=env['ROS_DOMAIN_ID'],
                      ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    print(f'machine: {os.cpu_count()} cores, Python {sys.version.split()[0]}')
    if args.damaged:
        return damaged_case(args, env)
    if args.writer:
        with tempfile.TemporaryDirectory() as workdir:
            ours, theirs = writer_cost(workdir, args.messages)
        print(f"\n{args.messages} serialised PoseStamped through the writer process's bag "
              f'(BagFiles: batches of 250, a flush and metadata.yaml every 5), CPU, best of 3')
        print(f"  with the mcap package's Writer (baseline): {theirs:6.2f} us/message")
        print(f'  with its batch encoder, McapFile:            {ours:6.2f} us/message '
              f'({theirs / ours:.1f}x less; at 4,000 messages/s {0.4 * (theirs - ours):.1f} '
              f'points of a core saved)')
        return None
    with tempfile.TemporaryDirectory() as workdir:
        floor_out = os.path.join(workdir, 'floor.json')
        subprocess.run([sys.executable, '-c', FLOOR, '1000', str(args.seconds), floor_out],
                       check=True)
        floor = figures(json.load(open(floor_out)), 1000.0, args.seconds)
        rows = {}
        for label, enabled in (('node 1 kHz, logging off', 'false'),
                               ('node 1 kHz, logging on', 'true')):
            rows[label] = run_publisher(
                [sys.executable, '-m', 'saddle_planner.node.main', '--ros-args', '-r',
                 '__ns:=/bench', '-p', 'rate_hz:=1000.0', '-p', f'log.enabled:={enabled}',
                 '-p', 'command_timeout:=0.0'], '/bench', 1000.0, args.seconds, env, workdir)
        print(f'\n{"":28} {"rate":>8} {"late":>6} {"late %":>7} {"CPU %":>7} {"us/tick":>8}')
        for label, row in rows.items():
            print(f'{label:28} {row["rate"]:8.1f} {row["late"]:6d} {row["late_pct"]:7.3f} '
                  f'{row["cpu_pct"]:7.1f} {row["cpu_us_per_tick"]:8.1f}')
        print(f'{"floor: python sleep loop":28} {floor["rate"]:8.1f} {floor["late"]:6d} '
              f'{floor["late_pct"]:7.3f}')
        off, on = rows['node 1 kHz, logging off'], rows['node 1 kHz, logging on']
        print(f'  logging adds {100 * (on["cpu_pct"] / off["cpu_pct"] - 1):+.1f} % CPU '
              f'({on["cpu_pct"] - off["cpu_pct"]:+.1f} points of a core); late ticks '
              f'{off["late"]} -> {on["late"]}')

        baseline, encoder = encoder_cost(workdir, args.messages)
        print(f'\nencode {args.messages} serialised PoseStamped into MCAP (zstd, CRCs), CPU')
        print(f'  mcap Writer.add_message (baseline): {baseline:6.2f} us/message')
        print(f'  McapFile.add_messages, batches of 200: {encoder:6.2f} us/message '
              f'({baseline / encoder:.1f}x less)')
        bare, process, bag = write_throughput(workdir, args.messages)
        print(f'\nwrite {args.messages} PoseStamped (serialise + write, zstd)')
        print(f'  bare mcap Writer (baseline): {bare:9.0f} msg/s')
        print(f"  BagWriterProcess (the node's: batches to a SCHED_IDLE child): {process:9.0f} "
              f'msg/s ({process / bare:.2f}x)')

        raw, decoded, replay, count = replay_throughput(bag)
        print(f'\nread / replay the same bag ({count} messages)')
        print(f'  rosbags AnyReader, raw (baseline):     {raw:9.0f} msg/s')
        print(f'  rosbags AnyReader + deserialise:       {decoded:9.0f} msg/s')
        print(f'  replay at full speed (publish bytes):  {replay:9.0f} msg/s '
              f'({replay / raw:.2f}x raw read); goal >= 20000: '
              f'{"met" if replay >= 20000 else "NOT met"}')


if __name__ == '__main__':
    main()
