"""A rosbag2-compatible bag writer (storage `mcap`, metadata version 9) that never blocks its caller.

Layout of a bag directory `<dir>/`:
  metadata.yaml     rosbag2 version 9 (written on close)
  <name>_0.mcap     profile `ros2`, schemas `ros2msg` (full concatenated definitions), messages `cdr`,
                    channel metadata `offered_qos_profiles` + `topic_type_hash`, zstd chunks, a
                    Statistics record and a `rosbag2` metadata record (serialized_metadata) on close.

`write()` appends the serialized message to a bounded in-memory queue and returns: a writer thread
drains it every `drain_period_s`. If the queue is full the message is counted in `dropped` (per
topic in `dropped_by_topic`, and in metadata.yaml custom_data) rather than waiting. A chunk is
closed when it holds `chunk_size_bytes` or its oldest message was queued `max_chunk_age_s` ago, then
flushed (and fsync'ed): after a crash everything but the open chunk is on disk (see repair.py).
"""
from __future__ import annotations

import collections
import dataclasses
import os
import threading
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer

from sit_controller.bag.msgdefs import full_message_definition, type_description_hash
from sit_controller.bag.qos import dump_yaml, profiles_to_yaml
from sit_controller.ros.loop.threads import lower_this_thread_priority

METADATA_VERSION = 9
ROS_DISTRO = 'jazzy'
LIBRARY = 'sit_controller.bag (mcap-python)'
CUSTOM_DATA_RECORD = 'sit_controller.custom_data'   # MCAP metadata record, so repair can restore it
DROPPED_KEY = 'sit_controller.dropped_messages'


@dataclasses.dataclass(frozen=True)
class TopicSpec:
    """A topic of the bag: name, full type ('pkg/msg/Type') and the QoS profiles its publishers offer."""

    name: str
    type: str
    offered_qos_profiles: tuple[Mapping[str, Any], ...] = ()
    serialization_format: str = 'cdr'


def rosbag2_metadata(*, file_name: str, topics: Iterable[TopicSpec],
                     counts: Mapping[str, int], start_ns: int, end_ns: int,
                     custom_data: Mapping[str, str] | None) -> dict[str, Any]:
    """The `rosbag2_bagfile_information` mapping (version 9, keys in rosbag2's order)."""
    total = int(sum(counts.values()))
    duration = {'nanoseconds': int(max(end_ns - start_ns, 0)) if total else 0}
    starting = {'nanoseconds_since_epoch': int(start_ns) if total else 0}
    topics_with_count = [{
        'topic_metadata': {
            'name': t.name,
            'type': t.type,
            'serialization_format': t.serialization_format,
            'offered_qos_profiles': [dict(p) for p in t.offered_qos_profiles],
            'type_description_hash': type_description_hash(t.type),
        },
        'message_count': int(counts.get(t.name, 0)),
    } for t in topics]
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': duration,
        'starting_time': starting,
        'message_count': total,
        'topics_with_message_count': topics_with_count,
        # rosbag2's own (file/message) compression: none. Our zstd is MCAP chunk compression,
        # inside the storage plugin, as with `ros2 bag record --storage-preset-profile zstd_fast`.
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': dict(starting), 'duration': dict(duration),
                   'message_count': total}],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ROS_DISTRO,
    }


def open_mcap(file, chunk_size_bytes: int = 1 << 20, compression: str = 'zstd') -> Writer:
    """An MCAP writer on an open binary file, started with profile `ros2` (chunked, indexed, with
    statistics and summary offsets)."""
    kinds = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}
    if compression not in kinds:
        raise ValueError(f"compression '{compression}' is not one of {', '.join(kinds)}")
    writer = Writer(file, chunk_size=chunk_size_bytes, compression=kinds[compression])
    writer.start(profile='ros2', library=LIBRARY)
    return writer


def write_metadata_yaml(bag_dir: Path, metadata: Mapping[str, Any]) -> Path:
    """Write `<bag_dir>/metadata.yaml` atomically (temporary file, fsync, rename)."""
    path = Path(bag_dir) / 'metadata.yaml'
    tmp = path.with_suffix('.yaml.tmp')
    with open(tmp, 'w') as f:
        dump_yaml({'rosbag2_bagfile_information': dict(metadata)}, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


class BagWriter:
    """Write serialized messages into a new bag directory from any thread, without blocking."""

    def __init__(self, bag_dir: str | Path, topics: Iterable[TopicSpec] = (), *,
                 queue_capacity: int = 50_000, chunk_size_bytes: int = 1 << 20,
                 max_chunk_age_s: float = 0.5, drain_period_s: float = 0.05,
                 compression: str = 'zstd', fsync: bool = True,
                 custom_data: Mapping[str, str] | None = None):
        self.bag_dir = Path(bag_dir)
        if self.bag_dir.exists() and any(self.bag_dir.iterdir()):
            raise FileExistsError(f'bag directory {self.bag_dir} exists and is not empty')
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.file_name = f'{self.bag_dir.name}_0.mcap'
        self.path = self.bag_dir / self.file_name
        self.queue_capacity = int(queue_capacity)
        self.max_chunk_age_s = float(max_chunk_age_s)
        self.drain_period_s = float(drain_period_s)
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._fsync = fsync
        self._file = open(self.path, 'wb')  # noqa: SIM115  (kept open until close())
        self._mcap = open_mcap(self._file, int(chunk_size_bytes), compression)
        if self.custom_data:
            self._mcap.add_metadata(CUSTOM_DATA_RECORD, self.custom_data)
            self._sync()
        self._lock = threading.Lock()           # guards the MCAP writer (writer thread vs add_topic)
        # guards the message counts against progress(): held per message, never during I/O (the
        # controller's diagnostics read progress under the node lock that its 1 kHz loop needs)
        self._progress_lock = threading.Lock()
        self._queue: collections.deque = collections.deque()
        self._topics: dict[str, TopicSpec] = {}
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.dropped_by_topic: dict[str, int] = {}
        self.dropped = 0
        self._on_disk = 0                       # messages in chunks closed and synced (a crash keeps them)
        self._in_flight = 0                     # a message taken from the queue, not yet counted
        self._start_ns: int | None = None
        self._end_ns = 0
        self._chunk_opened_at: float | None = None
        self._stop = threading.Event()
        self._error: BaseException | None = None
        self.closed = False
        for spec in topics:
            self.add_topic(spec)
        self._thread = threading.Thread(target=self._run, name=f'bag-writer {self.bag_dir.name}', daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ caller side
    def add_topic(self, spec: TopicSpec) -> None:
        """Register a topic (schema from the installed .msg files); registering it again is a no-op."""
        if spec.name in self._topics:
            return
        definition = full_message_definition(spec.type).encode()
        metadata = {'offered_qos_profiles': profiles_to_yaml(spec.offered_qos_profiles),
                    'topic_type_hash': type_description_hash(spec.type)}
        with self._lock:
            schema_id = self._schemas.get(spec.type)
            if schema_id is None:
                schema_id = self._mcap.register_schema(name=spec.type, encoding='ros2msg', data=definition)
                self._schemas[spec.type] = schema_id
            self._channels[spec.name] = self._mcap.register_channel(
                topic=spec.name, message_encoding=spec.serialization_format, schema_id=schema_id,
                metadata=metadata)
            with self._progress_lock:
                self.counts[spec.name] = 0
            self.dropped_by_topic[spec.name] = 0
            self._topics[spec.name] = spec

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> bool:
        """Queue one serialized message; False (and counted as dropped) if the queue is full.

        Never blocks and never raises on the hot path, except KeyError for an unregistered topic.
        """
        channel_id = self._channels[topic]
        if len(self._queue) >= self.queue_capacity or self.closed:
            self.dropped += 1
            self.dropped_by_topic[topic] += 1
            return False
        self._queue.append((channel_id, topic, log_time_ns,
                            log_time_ns if publish_time_ns is None else publish_time_ns, data))
        return True

    @property
    def queued(self) -> int:
        """Messages waiting for the writer thread."""
        return len(self._queue)

    def progress(self) -> tuple[int, int, int]:
        """(queued, written, on disk) at one instant: messages waiting, handed to the MCAP writer, and in
        closed, synced chunks (what a crash now leaves, repair.py). All three equal after a quiet
        max_chunk_age_s: everything logged so far survives a SIGKILL. Never waits for the disk."""
        with self._progress_lock:
            return len(self._queue) + self._in_flight, sum(self.counts.values()), self._on_disk

    @property
    def error(self) -> BaseException | None:
        """The writer thread's failure (e.g. OSError ENOSPC: disk full), None while it is healthy.

        Once set, nothing more reaches the disk and every later write() counts as dropped.
        """
        return self._error

    @property
    def written(self) -> int:
        """Messages handed to the MCAP writer so far."""
        return sum(self.counts.values())

    # ------------------------------------------------------------------ writer thread
    def _run(self) -> None:
        lower_this_thread_priority()
        try:
            while not self._stop.is_set():
                self._stop.wait(self.drain_period_s)
                self._drain()
            self._drain()
        except BaseException as err:  # noqa: BLE001  reported by close(); the queue keeps counting drops
            self._error = err
            self.closed = True

    def _drain(self) -> None:
        queue, counts, progress = self._queue, self.counts, self._progress_lock
        with self._lock:
            while queue:
                with progress:          # progress() counts it as queued until it is counted as written
                    channel_id, topic, log_ns, pub_ns, data = queue.popleft()
                    self._in_flight = 1
                if self._chunk_opened_at is None:
                    self._chunk_opened_at = time.monotonic()
                self._mcap.add_message(channel_id=channel_id, log_time=log_ns, data=data,
                                       publish_time=pub_ns)
                with progress:
                    counts[topic] += 1
                    self._in_flight = 0
                if self._start_ns is None or log_ns < self._start_ns:
                    self._start_ns = log_ns
                self._end_ns = max(self._end_ns, log_ns)
            if self._chunk_opened_at is not None and \
                    time.monotonic() - self._chunk_opened_at >= self.max_chunk_age_s:
                self._close_chunk()
            else:
                self._file.flush()  # chunks closed by size reach the kernel now, fsync at the next age close

    def _close_chunk(self) -> None:
        self._mcap.flush()          # finishes the open chunk and flushes Python's buffer
        self._chunk_opened_at = None
        self._sync()
        with self._progress_lock:
            self._on_disk = sum(self.counts.values())

    def _sync(self) -> None:
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())

    # ------------------------------------------------------------------ finalization
    def metadata(self) -> dict[str, Any]:
        """The rosbag2 metadata of what has been written so far."""
        custom = dict(self.custom_data)
        if self.dropped:
            custom[DROPPED_KEY] = str(self.dropped)
        return rosbag2_metadata(file_name=self.file_name,
                                topics=list(self._topics.values()), counts=self.counts,
                                start_ns=self._start_ns or 0, end_ns=self._end_ns, custom_data=custom)

    def close(self) -> dict[str, Any]:
        """Drain the queue, write summary, statistics and metadata.yaml; returns the metadata.

        Idempotent. Raises the writer thread's error, if it had one, after finalizing what it can.
        """
        if self.closed and self._file.closed:
            return self.metadata()
        self._stop.set()
        self._thread.join()
        self.closed = True
        with self._lock:
            metadata = self.metadata()
            self._mcap.flush()
            self._mcap.add_metadata('rosbag2', {'serialized_metadata': dump_yaml(metadata)})
            self._mcap.finish()
            self._sync()
            self._file.close()
        write_metadata_yaml(self.bag_dir, metadata)
        if self._error is not None:
            raise RuntimeError(f'bag writer for {self.bag_dir} failed: {self._error}') from self._error
        return metadata

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
