"""
The session writer: a bag written by a process of its own, so that it never holds the tick's GIL.

A session is logged in three layers: node/session_log.py says what goes into the bag, this
module gets the messages out of the node and lays the bag out as rosbag2 does (files, splits,
metadata.yaml), and bag/mcap_file.py encodes one MCAP file.

The node's side (`BagWriterProcess`): `write()` appends to a queue (never blocks), and a sender
thread hands the queue over every `batch_period` as one pickled batch on the child's stdin: one
small pickle per batch is all the Python work logging leaves in the node. The child (`_child`, one
thread) writes each batch into the open MCAP chunk as it comes (`BagFiles`), and every
`flush_period` writes the chunk, flushes the file and atomically rewrites metadata.yaml, so that
after SIGKILL the bag opens with at most that period lost; then it reports its counts and any
error back on its stdout.

The child runs under SCHED_IDLE: it only uses CPU time that no normal thread wants, so it never
delays the tick's wake-up. On a saturated machine logging falls behind before setpoints do; the
backlog waits in the node's queue (`pending`, reported in diagnostics) and beyond QUEUE_LIMIT
messages are dropped and counted.

Faults: a disk error (or any other fault of the writing) stops logging, never the node: it is
kept in `error` and every message after it is counted in `dropped`. If the node dies, even by
SIGKILL, the child reads to the end of its input and finishes the bag with everything it was sent
(at most one batch is lost). If the child dies, the node's writes fail over to counting
`dropped`, `error` says so, and setpoints go on. The child ignores SIGINT and SIGTERM: a Ctrl-C in
the terminal reaches the whole process group, and the child must outlive the node long enough to
finish the bag.

`BagFiles`, the child's part, is also the offline writer (`gait bag recover`): the same bag,
written in the caller's thread. It alone imports bag/mcap_file.py (and with it `mcap` and
`zstandard`), when it opens a file: the node imports this module, and runs with logging off
where those are not installed.
"""

import collections
import dataclasses
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import time

import yaml

from .topics import BagError
from ..units import NS_PER_S

ROS_DISTRO = 'jazzy'
#: The rosbag2_bagfile_information version written (Jazzy's).
METADATA_VERSION = 9
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
_LENGTH = struct.Struct('<Q')
#: Most messages the node's side holds for the child; beyond, writes are dropped and counted.
QUEUE_LIMIT = 200_000
#: Pending messages beyond which the node's side says logging falls behind (~6 s at 1 kHz).
BACKLOG_WARNING = 20_000
#: How long the node waits for the child to create the bag, and to finish it at close (s).
START_TIMEOUT, CLOSE_TIMEOUT = 30.0, 30.0
#: Most bytes the child reads from its input at a time.
_READ_SIZE = 1 << 20
#: Where a message tuple (topic, data, log_time_ns, publish_time_ns) holds its topic and log time.
_TOPIC, _LOG_TIME = 0, 2


def _send(stream, item):
    """Write one pickled item, framed by its length, to a pipe."""
    data = pickle.dumps(item, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


class _Frames:
    """The items `_send` writes, read from a pipe's file descriptor with a timeout."""

    def __init__(self, fd):
        self.fd, self.ended = fd, False
        self._buffer = bytearray()

    def items(self, timeout):
        """Return the items complete after waiting up to `timeout` s for input (None: no limit)."""
        if not self.ended and select.select([self.fd], [], [], timeout)[0]:
            data = os.read(self.fd, _READ_SIZE)
            if data:
                self._buffer += data
            else:
                self.ended = True           # a torn last frame is dropped with the rest
        found, buffer = [], self._buffer
        while len(buffer) >= _LENGTH.size:
            end = _LENGTH.size + _LENGTH.unpack_from(buffer)[0]
            if len(buffer) < end:
                break
            found.append(pickle.loads(buffer[_LENGTH.size:end]))
            del buffer[:end]
        return found

    def first(self, timeout=None):
        """Return the first item and those that came with it; (None, []) at the end or timeout."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self.ended:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                break
            items = self.items(left)
            if items:
                return items[0], items[1:]
        return None, []


class BagWriterProcess:
    """The session bag, written by a child process; see module docstring."""

    def __init__(self, directory, topics, custom_data=None, mcap_metadata=None,
                 max_bag_size=0, max_bag_duration=0.0, flush_period=0.25, batch_period=0.05):
        for topic in topics:                        # resolve definitions here: no ROS there
            topic.schema = topic.definition()
        self.topics = {topic.name: topic for topic in topics}
        self.batch_period = batch_period
        self.error = None
        self._refused = 0          # messages never sent to the child
        self._child_dropped = 0    # messages the child could not write
        self.written = 0
        self.directory = os.path.abspath(directory)
        self._queue = collections.deque()       # append / popleft: safe across threads
        self._closing = threading.Event()
        self._lock = threading.Lock()               # the sender's and close()'s use of stdin
        package_parent = os.path.dirname(os.path.dirname(os.path.dirname(
            os.path.abspath(__file__))))
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join([package_parent] + [
            p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
        self._process = subprocess.Popen(
            [sys.executable, '-m', 'saddle_planner.bag.writer_process'], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, env=env, close_fds=True)
        self.pid = self._process.pid
        try:
            _send(self._process.stdin, {
                'directory': directory, 'topics': topics, 'custom_data': custom_data,
                'mcap_metadata': mcap_metadata, 'max_bag_size': max_bag_size,
                'max_bag_duration': max_bag_duration, 'flush_period': flush_period})
        except OSError:
            pass                                    # the child's answer (or none) says why
        self._reports = _Frames(self._process.stdout.fileno())
        first, more = self._reports.first(START_TIMEOUT)
        if first is None and not self._reports.ended:
            self._process.kill()
            first = {'start_error': f'the bag writer process did not answer in '
                                    f'{START_TIMEOUT:g} s'}
        first = first or {}
        if first.get('start_error') or 'directory' not in first:
            self._process.wait(CLOSE_TIMEOUT)
            raise BagError(first.get('start_error') or 'the bag writer process did not start')
        self.directory = first['directory']
        for report in more:
            self._take(report)
        self._reader = threading.Thread(target=self._read_reports, name='saddle_planner_bag_rx',
                                        daemon=True)
        self._sender = threading.Thread(target=self._send_batches,
                                        name='saddle_planner_bag_tx', daemon=True)
        self._reader.start()
        self._sender.start()

    # ---- the caller's side -------------------------------------------------------------
    def write(self, topic, data, log_time_ns, publish_time_ns=None):
        """Queue one serialised message; never blocks. A topic not registered: ValueError."""
        if topic not in self.topics:
            raise ValueError(f'bag writer: topic {topic!r} was not registered; registered: '
                             f'{", ".join(sorted(self.topics))}')
        queued = self._queue
        if self.error is not None or len(queued) >= QUEUE_LIMIT:
            self._refused += 1
            return
        queued.append((topic, data, log_time_ns,
                       log_time_ns if publish_time_ns is None else publish_time_ns))

    @property
    def pending(self):
        """Return how many messages wait to be sent to the writer process."""
        return len(self._queue)

    @property
    def dropped(self):
        """Return how many messages were not logged: refused here or lost by the child."""
        return self._refused + self._child_dropped

    @property
    def alive(self):
        """Whether the writer process is running."""
        return self._process.poll() is None

    def close(self, timeout=CLOSE_TIMEOUT):
        """Send what is queued, let the child finish the bag, wait for it."""
        if self._closing.is_set():
            return
        self._closing.set()
        self._sender.join(timeout)
        self._flush_batch()
        with self._lock:
            try:
                self._process.stdin.close()
            except OSError:
                pass
        try:
            self._process.wait(timeout)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._fail(f'the bag writer process did not finish in {timeout:g} s; killed')
        self._reader.join(timeout)

    # ---- threads ---------------------------------------------------------------------
    def _send_batches(self):
        while not self._closing.wait(self.batch_period):
            self._flush_batch()

    def _flush_batch(self):
        queued = self._queue
        batch = [queued.popleft() for _ in range(len(queued))]
        if not batch:
            return
        if self.error is not None:
            self._refused += len(batch)
            return
        with self._lock:
            try:
                _send(self._process.stdin, batch)
            except (OSError, ValueError):           # broken pipe, or stdin closed
                self._refused += len(batch)
                self._fail(self._death())

    def _read_reports(self):
        while not self._reports.ended:
            for report in self._reports.items(None):
                self._take(report)
        status = self._process.wait()
        if not self._closing.is_set() or status != 0:
            self._fail(self._death(status))

    def _take(self, report):
        self.written = report.get('written', self.written)
        self._child_dropped = report.get('dropped', 0)
        if report.get('error') and self.error is None:
            self._fail(report['error'])

    def _death(self, status=None):
        status = self._process.poll() if status is None else status
        if status is None:
            return 'the bag writer process stopped reading'
        how = f'killed by signal {-status}' if status < 0 else f'exit status {status}'
        return f'the bag writer process (pid {self.pid}) died: {how}'

    def _fail(self, text):
        if self.error is None:
            self.error = text


# ---- the child's side: the bag's files ----------------------------------------------------
@dataclasses.dataclass
class FileRecord:
    """One MCAP file of the bag as metadata.yaml lists it."""

    path: str                   # relative to the bag directory
    first_ns: int = None        # the first and last log time in it; None: no message yet
    last_ns: int = None
    count: int = 0


class BagFiles:
    """
    Write `<directory>/<name>_<N>.mcap` and `metadata.yaml`, in the caller's thread.

    `write_batch` adds messages to the open chunk (a new file where a split falls); `flush`
    writes the chunk and rewrites metadata.yaml; `close` finishes the last file with its index.
    A fault is kept in `error` (never raised) and every message not on disk counted in `dropped`.
    """

    def __init__(self, directory, topics, custom_data=None, mcap_metadata=None,
                 max_bag_size=0, max_bag_duration=0.0):
        self.directory = os.path.abspath(directory)
        self.name = os.path.basename(self.directory.rstrip(os.sep))
        if os.path.exists(self.directory):
            raise BagError(f'log directory {self.directory} already exists; rosbag2 bags need '
                           f'a new directory')
        try:
            os.makedirs(self.directory)
        except OSError as error:
            raise BagError(f'cannot create log directory {self.directory}: '
                           f'{error.strerror}') from None
        self.topics = {topic.name: topic for topic in topics}
        self.custom_data = dict(custom_data or {})
        self.mcap_metadata = dict(mcap_metadata or {})
        self.max_bag_size = max_bag_size
        self.max_bag_duration = max_bag_duration
        self._max_duration_ns = max_bag_duration * NS_PER_S
        self.error = None
        self.dropped = 0
        self.written = 0
        self.files = []                 # FileRecord of each file, the open one last
        self._file = self._stream = None
        self._first_ns = self._last_ns = None
        self._closed = False
        self._open_file()
        self._write_metadata_yaml()

    def write_batch(self, messages):
        """Write (topic, data, log_time_ns, publish_time_ns) messages in order (see class)."""
        unknown = {message[_TOPIC] for message in messages}.difference(self.topics)
        if unknown:
            raise ValueError(f'bag writer: topic {sorted(unknown)[0]!r} was not registered; '
                             f'registered: {", ".join(sorted(self.topics))}')
        if self.error is not None or self._closed:
            self.dropped += len(messages)
            return
        try:
            self._write_messages(messages)
        except Exception as error:     # a disk error or a bug: either way, say so
            self._fail(error)

    def flush(self):
        """Write the open chunk, flush the file and rewrite metadata.yaml (see class)."""
        if self.error is not None or self._closed:
            return
        try:
            self._file.flush()
            self._stream.flush()
            self._write_metadata_yaml()
        except Exception as error:
            self._fail(error)

    def close(self):
        """Finish the open file with its index and write the final metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        if self.error is None:
            try:
                self._finish_file()
                self._write_metadata_yaml()
            except Exception as error:
                self._fail(error)

    def _fail(self, error):
        if isinstance(error, OSError):
            self.error = (f'{error.strerror or error} '
                          f'({getattr(error, "filename", "") or "bag"})')
        else:
            self.error = f'writer fault: {type(error).__name__}: {error}'
        lost = self._file.open_messages if self._file is not None else 0
        self.written -= lost                    # counted when added, never reached the file
        self.dropped += lost
        try:
            self._stream.close()
        except Exception:
            pass

    def _write_messages(self, messages):
        """Write messages in order, a new file wherever a split falls between them."""
        start = 0               # messages[start:] are not in the file yet
        try:
            while start < len(messages):
                if self._needs_split(messages[start][_LOG_TIME]):
                    self._finish_file()
                    self._open_file()
                end = self._file_end(messages, start)
                part = messages[start:end] if start or end < len(messages) else messages
                self._file.add_messages(part, self._channels)
                start = end     # in the open chunk now: a fault counts them (_fail)
                times = [message[_LOG_TIME] for message in part]
                first, last = min(times), max(times)
                record = self.files[-1]
                record.first_ns = first if record.first_ns is None else min(record.first_ns,
                                                                            first)
                record.last_ns = last if record.last_ns is None else max(record.last_ns, last)
                record.count += len(part)
                for topic, count in collections.Counter(m[_TOPIC] for m in part).items():
                    self.topics[topic].count += count
                self.written += len(part)
                self._first_ns = first if self._first_ns is None else min(self._first_ns, first)
                self._last_ns = last if self._last_ns is None else max(self._last_ns, last)
                if self._file.chunk_full:
                    self._file.flush()
        except Exception:
            self.dropped += len(messages) - start
            raise

    def _file_end(self, messages, start):
        """Return where max_bag_duration ends this file in `messages` (len(messages): not)."""
        if not self.max_bag_duration:
            return len(messages)
        first = self.files[-1].first_ns
        first = messages[start][_LOG_TIME] if first is None else first
        for index in range(start + 1, len(messages)):
            if messages[index][_LOG_TIME] - first >= self._max_duration_ns:
                return index
        return len(messages)

    def _needs_split(self, log_time_ns):
        record = self.files[-1]
        if record.count == 0:
            return False
        if self.max_bag_size and self._file.size >= self.max_bag_size:
            return True
        return bool(self.max_bag_duration and record.first_ns is not None
                    and log_time_ns - record.first_ns >= self._max_duration_ns)

    def _open_file(self):
        from .mcap_file import McapFile         # mcap and zstandard: see module docstring
        path = os.path.join(self.directory, f'{self.name}_{len(self.files)}.mcap')
        self._stream = open(path, 'wb')
        mcap = McapFile(self._stream, profile='ros2', library='saddle_planner')
        self._channels = {}
        for topic in self.topics.values():
            # A channel recorded without a schema (id 0 in MCAP) is copied as it was.
            schema = mcap.register_schema(topic.type_name, 'ros2msg', topic.definition()) \
                if topic.type_name or topic.schema else 0
            self._channels[topic.name] = mcap.register_channel(
                topic.name, 'cdr', schema, {
                    'offered_qos_profiles': yaml.safe_dump(topic.qos, sort_keys=False),
                    'topic_type_hash': topic.type_hash})
        mcap.add_metadata('rosbag2', {'serialized_metadata': self._metadata_text()})
        for name, values in self.mcap_metadata.items():
            mcap.add_metadata(name, values)
        self._file = mcap
        self.files.append(FileRecord(os.path.basename(path)))

    def _finish_file(self):
        self._file.add_metadata('rosbag2', {'serialized_metadata': self._metadata_text()})
        self._file.finish()
        self._stream.close()

    def metadata(self):
        """Return the `rosbag2_bagfile_information` mapping, version 9."""
        start = self._first_ns or 0
        duration = (self._last_ns - self._first_ns) if self._first_ns is not None else 0
        return {'rosbag2_bagfile_information': {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.written,
            'topics_with_message_count': [
                {'topic_metadata': topic.metadata(), 'message_count': topic.count}
                for topic in self.topics.values()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [record.path for record in self.files],
            'files': [{'path': record.path,
                       'starting_time': {'nanoseconds_since_epoch': record.first_ns or 0},
                       'duration': {'nanoseconds': (record.last_ns - record.first_ns)
                                    if record.first_ns is not None else 0},
                       'message_count': record.count}
                      for record in self.files],
            'custom_data': self.custom_data,
            'ros_distro': ROS_DISTRO,
        }}

    def _metadata_text(self):
        # libyaml's dumper: the same text 5x faster (this runs at every flush).
        return yaml.dump(self.metadata(), Dumper=_DUMPER, sort_keys=False)

    def _write_metadata_yaml(self):
        path = os.path.join(self.directory, 'metadata.yaml')
        temporary = path + '.tmp'
        with open(temporary, 'w', encoding='utf-8') as stream:
            stream.write(self._metadata_text())
        os.replace(temporary, path)


# ---- the child process -------------------------------------------------------------------
def _child():
    """Run in the writer process: read the set-up, then batches, until the end of stdin."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        # CPU time nobody else wants: woken at normal priority, the writer took the core the
        # tick thread was waking on, ~1 ms late, 0.4-0.7 % of ticks (docs/performance.md).
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except (OSError, AttributeError):
        os.nice(19)
    source, reports = _Frames(sys.stdin.buffer.fileno()), sys.stdout.buffer
    setup, batches = source.first()
    if setup is None:
        return 1
    try:
        bag = BagFiles(setup['directory'], setup['topics'], setup['custom_data'],
                       setup['mcap_metadata'], setup['max_bag_size'],
                       setup['max_bag_duration'])
    except (BagError, OSError) as error:
        _send(reports, {'start_error': str(error)})
        return 2
    _send(reports, {'directory': bag.directory})
    listening = True

    def report():
        nonlocal listening
        if listening:
            try:
                _send(reports, {'written': bag.written, 'dropped': bag.dropped,
                                'error': bag.error})
            except OSError:            # the node is gone: finish the bag all the same
                listening = False
    period = setup['flush_period']
    next_flush, reported_error = time.monotonic() + period, None
    while True:
        for batch in batches:
            bag.write_batch(batch)
        if source.ended:
            break
        if time.monotonic() >= next_flush:
            bag.flush()
            report()
            next_flush = time.monotonic() + period
        elif bag.error != reported_error:
            report()
        reported_error = bag.error
        batches = source.items(max(next_flush - time.monotonic(), 0.0))
    bag.close()
    report()
    return 0


if __name__ == '__main__':
    sys.exit(_child())
