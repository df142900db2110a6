"""In-process recording: the sim node hands each message it publishes to a :class:`Recorder`.

No DDS round trip: ``record(topic, msg, stamp_ns)`` encodes the message to exact CDR at
once (so the caller may reuse or change ``msg`` right after) and queues the bytes; a
background thread writes them to the bag (MCAP framing, chunk compression, file I/O).
Nothing is dropped, and a killed process loses at most ``flush_interval`` seconds of wall
time: what it loses is every message not yet in a finished chunk (queued, or written into
the open chunk). The thread ends the chunk once its oldest message is FLUSH_AGE of
``flush_interval`` old, and the caller waits (back-pressure) while the oldest message not
in a finished chunk is more than WAIT_AGE of ``flush_interval`` old, so nothing produced
over a longer span of wall time is ever at risk, however fast the caller records or slow
the writer is (the rest of ``flush_interval`` is margin for a writer thread the scheduler
holds back). In sim time that is ``flush_interval`` times the achieved real-time factor.

Times are integer nanoseconds. ``stamp_ns`` is the message's stamp (its header stamp, or
the sim time it was published at) and becomes the MCAP ``publish_time``; ``log_time``
defaults to the same sim time, which is the recorder's clock in-process (pass
``log_time_ns`` to log another clock).

The caller's wait is on a condition the writer thread signals after each batch it wrote and
each chunk it ended (no polling). The owner closes the recorder (``close()`` or a ``with``
block; the sim node and ``vibro-record`` do at shutdown): nothing is registered with atexit,
so a process that exits without closing leaves the bag unfinished, as a killed one does
(``vibro-recover`` completes it).

Every nav_msgs/Odometry recorded on a topic named ``odom`` also yields a /tf message
(odom -> base_link, from the pose) unless ``derive_tf=False``, or the caller records /tf
itself.
"""

from __future__ import annotations

import os
import shutil
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any, Callable, NamedTuple

from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.messages.cdr import CdrEncoders
from vibro_ros.recording.derive import (ODOMETRY, TF_MESSAGE, TF_QOS, TF_TOPIC, MalformedMessage,
                                       tf_from_odometry)
from vibro_ros.messages.schema import MessageDefinitions, normalize_type_name
from vibro_ros.recording.writer import BagOptions, BagWriter

WAKE_PERIOD = 0.02  # s between writer-thread wake-ups
FLUSH_AGE = 0.5  # of flush_interval: the open chunk's oldest message this old ends the chunk
WAIT_AGE = 0.75  # of flush_interval: the caller waits while unwritten messages are this old
MAX_PENDING = 100_000  # queued messages before record() waits for the writer thread
SCAN_AHEAD = 64  # queued topic declarations to look past for the oldest message
MAX_FLUSH_INTERVAL = 3600.0  # [s] (finite: nan or inf would never flush on time)


class QueuedMessage(NamedTuple):
    """One message for the writer thread (CDR bytes, times in ns); ``queued`` [s, monotonic]."""

    topic: str
    data: bytes
    log_time: int
    publish_time: int
    queued: float


class QueuedInstant(NamedTuple):
    """Messages of one publish instant, sharing their times; ``queued`` [s, monotonic]."""

    log_time: int
    publish_time: int
    pairs: list[tuple[str, bytes]]
    queued: float


class QueuedTopic(NamedTuple):
    """A topic to declare in the bag before its first message."""

    name: str
    type: str
    qos: Any


class QueuedFlush(NamedTuple):
    """End the current chunk, then set ``done``."""

    done: threading.Event


@dataclass
class _Entry:
    name: str  # absolute topic name
    type: str
    cls: type | None
    encode: Callable[[Any], bytes] | None
    tf_source: bool


def resolve_topic(topic: str, namespace: str) -> str:
    """Absolute topic name of ``topic`` in ``namespace`` (relative names get the namespace)."""
    if not isinstance(topic, str) or not topic or topic.startswith("~") or "//" in topic:
        raise ConfigError(f"invalid topic name {topic!r}")
    if topic.startswith("/"):
        return topic
    return f"{namespace.rstrip('/')}/{topic}"


class Recorder:
    """Writes a bag from inside a process; see the module docstring.

    Parameters
    ----------
    path : bag directory to create (see :class:`~.writer.BagWriter` for the checks).
    bag : how the bag's files are written (:class:`~.writer.BagOptions`).
    namespace : namespace for relative topic names (the sim node's namespace).
    qos : offered QoS per topic (absolute or relative name) for the channel metadata.
    derive_tf : write /tf from odometry recorded on topics named ``tf_source``.
    background : write on a background thread (False: write inside ``record``).
    flush_interval : the most a killed process may lose [s of wall time] (0 = no bound:
        chunks end only when full, no back-pressure).
    max_pending : queued items before the caller waits, whatever their age.
    definitions : where message definitions come from (default: the installed packages).
    """

    def __init__(self, path: str | os.PathLike[str], bag: BagOptions = BagOptions(), *,
                 namespace: str = "/", qos: dict[str, Any] | None = None, derive_tf: bool = True,
                 tf_source: str = "odom", background: bool = True, flush_interval: float = 1.0,
                 max_pending: int = MAX_PENDING,
                 definitions: MessageDefinitions | None = None) -> None:
        if not namespace.startswith("/"):
            raise ConfigError(f"namespace must be absolute, got {namespace!r}")
        if not (0 <= flush_interval <= MAX_FLUSH_INTERVAL) or max_pending < 1:
            raise ConfigError(f"flush_interval must be in 0..{MAX_FLUSH_INTERVAL} s and "
                                 f"max_pending >= 1, got {flush_interval!r}, {max_pending!r}")
        self.namespace = namespace
        self.definitions = definitions or MessageDefinitions()
        self._encoders = CdrEncoders(self.definitions)
        self._writer = BagWriter(path, bag, definitions=self.definitions)
        self._qos = {resolve_topic(k, namespace): v for k, v in (qos or {}).items()}
        self.derive_tf = derive_tf
        self.tf_source = tf_source
        self.background = background
        self.flush_interval = flush_interval
        self.flush_age = FLUSH_AGE * flush_interval  # [s] (0: chunks end only when full)
        self.max_lag = WAIT_AGE * flush_interval  # [s] oldest unwritten before the caller waits
        self._unflushed: float | None = None  # queued time of the open chunk's oldest message
        self.max_pending = max_pending
        self._entries: dict[str, _Entry] = {}
        self._pending: deque[Any] = deque()
        self._received: dict[str, int] = {}
        self._malformed: dict[str, int] = {}   # recorded as they came; nothing derived
        self._wake = threading.Event()            # the caller -> the writer thread: work
        self._progress = threading.Condition()    # the writer thread -> a waiting caller
        self._waiters = 0                         # callers waiting on it (under its lock)
        self._stop = False
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._state = "new"

    @property
    def path(self) -> Any:
        return self._writer.path

    # lifecycle -----------------------------------------------------------------------
    def open(self) -> "Recorder":
        """Create the bag (errors for a bad path come from here) and start the writer thread."""
        if self._state != "new":
            raise RecordingError(f"recorder for {self.path} was already opened")
        self._writer.open()
        self._state = "open"
        if self.background:
            self._thread = threading.Thread(target=self._run, name="vibro_ros-recorder", daemon=True)
            self._thread.start()
        return self

    def __enter__(self) -> "Recorder":
        return self.open() if self._state == "new" else self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Write everything queued, finish the bag and its metadata (safe to call twice)."""
        if self._state != "open":
            return
        self._state = "closing"
        if self._thread is not None:
            self._stop = True
            self._wake.set()
            self._thread.join()
        else:
            self._drain()
        self._state = "closed"
        try:
            self._writer.close()
        finally:
            if self._error is not None:
                raise RecordingError(f"recording to {self.path} failed: {self._error}") from self._error

    def flush(self) -> None:
        """Block until everything recorded so far is written and its chunk is in the file."""
        self._check()
        if self._thread is None:
            self._drain()
            self._end_chunk()
            return
        done = threading.Event()
        self._pending.append(QueuedFlush(done))
        self._wake.set()
        while not done.wait(0.05):
            self._check()

    # recording -----------------------------------------------------------------------
    def add_topic(self, topic: str, type_name: object, qos: Any | None = None) -> str:
        """Declare a topic before its first message (optional); returns its absolute name."""
        self._check()
        entry = self._entries.get(topic)
        if entry is None:
            entry = self._register(topic, normalize_type_name(type_name), None, qos)
        return entry.name

    def record(self, topic: str, msg: Any, stamp_ns: int, log_time_ns: int | None = None) -> None:
        """Record one message published on ``topic`` (relative or absolute) at ``stamp_ns``."""
        entry = self._entries.get(topic)
        if entry is None or entry.cls is not type(msg):
            entry = self._entry_for(topic, msg)
        data = entry.encode(msg)  # type: ignore[misc]
        log_time = stamp_ns if log_time_ns is None else log_time_ns
        self._push(entry, data, log_time, stamp_ns)

    __call__ = record

    def record_raw(self, topic: str, data: bytes, log_time_ns: int,
                   publish_time_ns: int | None = None, type_name: object | None = None,
                   malformed: bool = False) -> None:
        """Record serialized CDR bytes (e.g. a raw DDS payload); the topic must be known or
        typed. ``malformed``: the caller found the bytes unreadable (they are recorded as
        they came, counted, and nothing is derived from them)."""
        entry = self._entries.get(topic)
        if entry is None:
            if type_name is None:
                raise RecordingError(f"topic {topic!r} has no type: add_topic() it or pass type_name")
            entry = self._register(topic, normalize_type_name(type_name), None, None)
        if malformed:
            self.note_malformed(entry.name)
        self._push(entry, data, log_time_ns, log_time_ns if publish_time_ns is None else publish_time_ns,
                   derive=not malformed)

    def note_malformed(self, topic: str) -> None:
        """Count a message of ``topic`` (absolute) whose bytes are no serialization of its
        type: it is recorded as it came, and nothing is derived from it."""
        self._malformed[topic] = self._malformed.get(topic, 0) + 1

    def malformed(self) -> dict[str, int]:
        """Malformed messages per topic (recorded as they came, see :meth:`note_malformed`)."""
        return dict(self._malformed)

    def received(self) -> dict[str, int]:
        """Messages handed to the recorder per topic (derived /tf counted under /tf)."""
        return dict(self._received)

    def backlog(self) -> float:
        """Age of the oldest message not yet in a finished chunk (queued, or in the open
        chunk) [s of wall time], what SIGKILL would lose now (0: none)."""
        queued = self._unwritten_since()
        return 0.0 if queued is None else max(0.0, time.monotonic() - queued)

    def _unwritten_since(self) -> float | None:
        """When the oldest message not in a finished chunk was queued (None: none)."""
        since = self._unflushed
        return since if since is not None else self._oldest()

    def _oldest(self) -> float | None:
        """When the oldest queued message was queued (topic declarations ahead of it skipped)."""
        pending = self._pending
        for i in range(SCAN_AHEAD):  # by index: the writer thread pops while this looks
            try:
                queued = getattr(pending[i], "queued", None)
            except IndexError:
                return None
            if queued is not None:
                return queued
        return None

    def bytes_written(self) -> int:
        """Bytes in the bag's files so far (what the writer thread has written)."""
        return self._writer.bytes_written

    @property
    def error(self) -> BaseException | None:
        """The writer's failure (a full disk, say), None while it writes."""
        return self._error

    def discard(self) -> None:
        """Stop recording and remove the bag this recorder created (a refused start must
        leave nothing behind). Safe after :meth:`close`."""
        try:
            self.close()
        except RecordingError:
            pass
        shutil.rmtree(self.path, ignore_errors=True)

    def written(self) -> dict[str, int]:
        """Messages in the bag per topic (equals received() once closed or flushed)."""
        return self._writer.counts()

    # internals -----------------------------------------------------------------------
    def _check(self) -> None:
        if self._error is not None:
            raise RecordingError(f"recording to {self.path} failed: {self._error}") from self._error
        if self._state != "open":
            raise RecordingError(f"recorder for {self.path} is {self._state}, not open")

    def _entry_for(self, topic: str, msg: Any) -> _Entry:
        self._check()
        entry = self._entries.get(topic)
        if entry is not None and entry.cls is None and entry.type == normalize_type_name(msg):
            entry.cls, entry.encode = type(msg), self._encoders.encoder(entry.type, rclpy=True)
            return entry
        if entry is not None:
            raise RecordingError(f"topic {entry.name!r} records {entry.type}, "
                                 f"got a {type(msg).__module__}.{type(msg).__name__}")
        return self._register(topic, normalize_type_name(msg), type(msg), None)

    def _register(self, topic: str, type_name: str, cls: type | None, qos: Any) -> _Entry:
        name = resolve_topic(topic, self.namespace)
        for entry in self._entries.values():
            if entry.name == name:
                if entry.type != type_name:
                    raise RecordingError(f"topic {name!r} records {entry.type}, not {type_name}")
                self._entries[topic] = entry
                return entry
        self.definitions.schema_text(type_name)  # an unknown type fails here, in the caller
        encode = self._encoders.encoder(type_name, rclpy=True) if cls is not None else None
        tf_source = (self.derive_tf and type_name == ODOMETRY
                     and name.rsplit("/", 1)[-1] == self.tf_source)
        if name == TF_TOPIC:
            self.derive_tf = False
            for other in self._entries.values():
                other.tf_source = False
        entry = _Entry(name, type_name, cls, encode, tf_source)
        self._entries[topic] = entry
        self._received.setdefault(name, 0)
        self._enqueue(QueuedTopic(name, type_name, qos if qos is not None else self._qos.get(name)))
        if tf_source and TF_TOPIC not in self._received:
            self._received[TF_TOPIC] = 0
            self._enqueue(QueuedTopic(TF_TOPIC, TF_MESSAGE, TF_QOS))
        return entry

    def _push(self, entry: _Entry, data: bytes, log_time: int, publish_time: int,
              derive: bool = True) -> None:
        if self._error is not None or self._state != "open":
            self._check()
        if publish_time < 0:
            publish_time = log_time
        self._received[entry.name] += 1
        now = time.monotonic()
        self._pending.append(QueuedMessage(entry.name, data, log_time, publish_time, now))
        if entry.tf_source and self.derive_tf and derive:
            try:
                tf = tf_from_odometry(data)
            except MalformedMessage:   # (a raw payload from outside) no /tf from it
                self.note_malformed(entry.name)
                tf = None
            if tf is not None:
                self._received[TF_TOPIC] += 1
                self._pending.append(QueuedMessage(TF_TOPIC, tf, log_time, publish_time, now))
        self._after_enqueue()

    def _enqueue(self, item: Any) -> None:
        self._pending.append(item)
        self._after_enqueue()

    def _after_enqueue(self) -> None:
        """Write now (no thread), or wait while the writer thread is too far behind."""
        pending = self._pending
        if self._thread is None:
            self._drain()
            return
        queued = self._unwritten_since() if self.max_lag else None
        lagging = queued is not None and time.monotonic() - queued > self.max_lag
        if lagging or len(pending) >= self.max_pending:
            self._wake.set()
            with self._progress:
                # woken by the writer as it takes items and ends chunks; the timeout only
                # re-reads the clock (the age limit may pass without anything written)
                self._waiters += 1
                try:
                    while self._error is None and self._behind():
                        self._progress.wait(WAKE_PERIOD)
                finally:
                    self._waiters -= 1
            self._check()

    def _behind(self) -> bool:
        pending = self._pending
        if len(pending) >= self.max_pending // 2:
            return True
        queued = self._unwritten_since() if self.max_lag else None
        return queued is not None and time.monotonic() - queued > self.flush_age

    def _drain(self) -> None:
        """Write out the queue in order (items: the Queued* records above)."""
        pending, writer = self._pending, self._writer
        batch: list[QueuedMessage] = []
        while pending:
            item = pending[0]
            if self._unflushed is None:   # (before the pop: backlog() never misses it)
                self._unflushed = getattr(item, "queued", None)
            pending.popleft()
            if self._waiters:   # the queue is shorter: a waiting caller may go on
                self._signal()
            kind = type(item)
            if kind is QueuedMessage:
                batch.append(item)
                continue
            if batch:
                writer.write_many(m[:4] for m in batch)
                batch = []
            if kind is QueuedInstant:
                writer.write_instant(item.log_time, item.publish_time, item.pairs)
            elif kind is QueuedTopic:
                writer.add_topic(item.name, item.type, item.qos)
            else:
                self._end_chunk()
                item.done.set()
        if batch:
            writer.write_many(m[:4] for m in batch)

    def _end_chunk(self) -> None:
        """Everything written so far into the file (the open chunk finished)."""
        self._writer.flush()
        self._unflushed = None
        self._signal()

    def _signal(self) -> None:
        """Wake a caller waiting for the writer (back-pressure)."""
        with self._progress:
            self._progress.notify_all()

    def _run(self) -> None:
        try:
            while True:
                self._wake.wait(WAKE_PERIOD)
                self._wake.clear()
                self._drain()
                if self._stop:
                    self._drain()
                    return
                since = self._unflushed
                if self.flush_age and since is not None and (
                        time.monotonic() - since >= self.flush_age):
                    self._end_chunk()
                self._signal()
        except BaseException as err:  # noqa: BLE001 - reported to the caller by record()/close()
            self._error = err
            self._signal()
