"""The sim node's in-process recorder: one publish instant of messages in one queue operation,
and the bytes the node publishes recorded as they are (see :mod:`.recorder` for the queue,
the writer thread and the loss bound)."""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.derive import TF_TOPIC, tf_from_odometry
from vibro_ros.recording.recorder import QueuedInstant, Recorder
from vibro_ros.recording.writer import BagOptions


class SimRecorder(Recorder):
    """The recorder of the sim node. ``write_messages(stamp_ns, messages)`` records one
    publish instant, ``messages`` mapping topic (as the sim names it) to the message.

    A node that publishes serialized messages (``publisher.publish(data)`` costs a tenth of
    publishing the message object) can encode once with :meth:`encode` and record the same
    bytes with :meth:`write_encoded`.
    """

    def write_messages(self, stamp_ns: int, messages: dict[str, Any]) -> None:
        """Record every message of one publish instant (the hot path: one queue operation)."""
        if self._error is not None or self._state != "open":
            self._check()
        self.write_encoded(stamp_ns, {topic: self.encode(topic, msg) for topic, msg in messages.items()})

    def encode(self, topic: str, msg: Any) -> bytes:
        """The exact CDR of ``msg`` (declaring ``topic`` on first use), for publishing raw."""
        entry = self._entries.get(topic)
        if entry is None or entry.cls is not type(msg):
            entry = self._entry_for(topic, msg)
        return entry.encode(msg)  # type: ignore[misc]

    def write_encoded(self, stamp_ns: int, encoded: dict[str, bytes]) -> None:
        """Record one publish instant given as CDR bytes per topic (from :meth:`encode`)."""
        if self._error is not None or self._state != "open":
            self._check()
        entries, received, pairs = self._entries, self._received, []
        for topic, data in encoded.items():
            entry = entries.get(topic)
            if entry is None:
                raise RecordingError(f"topic {topic!r} has no type: encode() or add_topic() it first")
            pairs.append((entry.name, data))
            received[entry.name] += 1
            if entry.tf_source and self.derive_tf:
                pairs.append((TF_TOPIC, tf_from_odometry(data)))
                received[TF_TOPIC] += 1
        self._pending.append(QueuedInstant(stamp_ns, stamp_ns, pairs, time.monotonic()))
        self._after_enqueue()


def open_sim_recorder(path: str | os.PathLike[str], node: Any, bag: BagOptions = BagOptions(),
                      **options: Any) -> SimRecorder:
    """Open the in-process recorder for a node (the sim's ``record`` setting).

    Topic names resolve in the node's namespace; each channel gets the QoS the node's
    publisher of that topic offers; /tf is derived from odom unless the node publishes /tf.
    ``bag`` gets ``recorded_by`` (the node) in its custom_data; ``options`` go to
    :class:`Recorder`.
    """
    publishers = list(getattr(node, "publishers", []))
    qos = {p.topic_name: p.qos_profile for p in publishers}
    options.setdefault("derive_tf", TF_TOPIC not in qos)
    custom = {"recorded_by": node.get_fully_qualified_name(), **bag.custom_data}
    bag = dataclasses.replace(bag, custom_data=custom)
    return SimRecorder(path, bag, namespace=node.get_namespace(), qos=qos, **options).open()
