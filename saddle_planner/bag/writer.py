"""
A session log written as rosbag2 writes MCAP, on its own thread, crash-safe.

Callers hand over serialised messages (`write`, a deque append: never blocks the caller). The
writer thread writes them, and every `flush_period` flushes the MCAP chunk and atomically rewrites
`metadata.yaml`, so that after SIGKILL the bag opens with at most that period lost. A disk error
stops logging, never the caller: it is kept in `error` and every message after it is counted in
`dropped`. So does any other fault of the writer thread: it never ends without saying why.
"""

import collections
import os
import threading
import time

from mcap.writer import CompressionType, Writer
import yaml

from .topics import BagError

ROS_DISTRO = 'jazzy'
_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
QUEUE_LIMIT = 200_000
#: Longest the writer thread sleeps with messages queued (s).
WAKE_PERIOD = 0.05


class BagWriter:
    """Write `<directory>/<name>_<N>.mcap` and `metadata.yaml`; see module docstring."""

    def __init__(self, directory, topics, custom_data=None, mcap_metadata=None,
                 max_bag_size=0, max_bag_duration=0.0, flush_period=0.25):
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
        self.max_bag_size, self.max_bag_duration = max_bag_size, max_bag_duration
        self.flush_period = flush_period
        self.error = None
        self.dropped = 0
        self.written = 0
        self.files = []          # [path, first_ns, last_ns, count]
        self._queue = collections.deque()
        self._writer = self._stream = None
        self._first_ns = self._last_ns = None
        self._closing = threading.Event()
        self._wake = threading.Event()
        self._open_file()
        self._write_metadata_yaml()
        self._thread = threading.Thread(target=self._run, name='saddle_planner_bag',
                                        daemon=True)
        self._thread.start()

    # ---- the caller's side -------------------------------------------------------------
    def write(self, topic, data, log_time_ns, publish_time_ns=None):
        """Queue one serialised message; never blocks. A topic not registered: ValueError."""
        if topic not in self.topics:
            raise ValueError(f'bag writer: topic {topic!r} was not registered; registered: '
                             f'{", ".join(sorted(self.topics))}')
        if self.error is not None or len(self._queue) >= QUEUE_LIMIT:
            self.dropped += 1
            return
        self._queue.append((topic, data, log_time_ns,
                            log_time_ns if publish_time_ns is None else publish_time_ns))

    def wake(self):
        """Have the writer thread write what is queued now (it wakes at least every 50 ms)."""
        self._wake.set()

    def close(self, timeout=10.0):
        """Write what is queued, finish the file with its index, write metadata.yaml."""
        self._closing.set()
        self._wake.set()
        self._thread.join(timeout)

    @property
    def pending(self):
        """Return how many messages wait to be written."""
        return len(self._queue)

    # ---- the writer thread -------------------------------------------------------------
    def _run(self):
        next_flush = time.monotonic() + self.flush_period
        while True:
            closing = self._closing.is_set()
            try:
                while self._queue and self.error is None:
                    self._write_one(*self._queue.popleft())
                if self.error is None and (closing or time.monotonic() >= next_flush):
                    self._writer.flush()
                    self._write_metadata_yaml()
                    next_flush = time.monotonic() + self.flush_period
            except Exception as error:     # a disk error or a bug: either way, say so
                self._fail(error)
            if closing:
                break
            # Few wake-ups: each one can take a core from a real-time thread as it wakes.
            self._wake.wait(min(max(next_flush - time.monotonic(), 0.0), WAKE_PERIOD))
            self._wake.clear()
        self.dropped += len(self._queue)
        self._queue.clear()
        if self.error is None:
            try:
                self._finish_file()
                self._write_metadata_yaml()
            except Exception as error:
                self._fail(error)

    @property
    def alive(self):
        """Whether the writer thread is running."""
        return self._thread.is_alive()

    def _fail(self, error):
        if isinstance(error, OSError):
            self.error = (f'{error.strerror or error} '
                          f'({getattr(error, "filename", "") or "bag"})')
        else:
            self.error = f'writer fault: {type(error).__name__}: {error}'
        self.dropped += len(self._queue)
        self._queue.clear()
        try:
            self._stream.close()
        except Exception:
            pass

    def _write_one(self, topic, data, log_time_ns, publish_time_ns):
        if self._needs_split(log_time_ns):
            self._finish_file()
            self._open_file()
        channel = self._channels[topic]
        self._writer.add_message(channel, log_time_ns, data, publish_time_ns)
        record = self.files[-1]
        record[1] = log_time_ns if record[1] is None else min(record[1], log_time_ns)
        record[2] = log_time_ns if record[2] is None else max(record[2], log_time_ns)
        record[3] += 1
        self.topics[topic].count += 1
        self.written += 1
        if self._first_ns is None or log_time_ns < self._first_ns:
            self._first_ns = log_time_ns
        if self._last_ns is None or log_time_ns > self._last_ns:
            self._last_ns = log_time_ns

    def _needs_split(self, log_time_ns):
        record = self.files[-1]
        if record[3] == 0:
            return False
        if self.max_bag_size and self._stream.tell() >= self.max_bag_size:
            return True
        return bool(self.max_bag_duration and record[1] is not None
                    and (log_time_ns - record[1]) * 1e-9 >= self.max_bag_duration)

    def _open_file(self):
        path = os.path.join(self.directory, f'{self.name}_{len(self.files)}.mcap')
        self._stream = open(path, 'wb')
        writer = Writer(self._stream, chunk_size=1 << 20, compression=CompressionType.ZSTD,
                        enable_data_crcs=True)
        writer.start(profile='ros2', library='saddle_planner')
        self._channels = {}
        for topic in self.topics.values():
            # A channel recorded without a schema (id 0 in MCAP) is copied as it was.
            schema = writer.register_schema(topic.type_name, 'ros2msg', topic.definition()) \
                if topic.type_name or topic.schema else 0
            self._channels[topic.name] = writer.register_channel(
                topic.name, 'cdr', schema, {
                    'offered_qos_profiles': yaml.safe_dump(topic.qos, sort_keys=False),
                    'topic_type_hash': topic.type_hash})
        writer.add_metadata('rosbag2', {'serialized_metadata': self._metadata_text()})
        for name, values in self.mcap_metadata.items():
            writer.add_metadata(name, values)
        self._writer = writer
        self.files.append([os.path.basename(path), None, None, 0])

    def _finish_file(self):
        self._writer.add_metadata('rosbag2', {'serialized_metadata': self._metadata_text()})
        self._writer.finish()
        self._stream.close()

    # ---- metadata ------------------------------------------------------------------------
    def metadata(self):
        """Return the `rosbag2_bagfile_information` mapping, version 9."""
        start = self._first_ns or 0
        duration = (self._last_ns - self._first_ns) if self._first_ns is not None else 0
        return {'rosbag2_bagfile_information': {
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.written,
            'topics_with_message_count': [
                {'topic_metadata': topic.metadata(), 'message_count': topic.count}
                for topic in self.topics.values()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [record[0] for record in self.files],
            'files': [{'path': path,
                       'starting_time': {'nanoseconds_since_epoch': first or 0},
                       'duration': {'nanoseconds': (last - first) if first is not None else 0},
                       'message_count': count}
                      for path, first, last, count in self.files],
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
