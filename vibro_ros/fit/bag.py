"""Reading a rosbag2 MCAP bag into a :class:`~vibro_ros.fit.log.MotionLog`.

The bag is opened with the project's strict reader (:class:`vibro_ros.recording.reader.BagReader`:
a truncated, corrupt or unfinished bag is refused with the reason), and its messages are
decoded from the schemas stored in the bag (``mcap_ros2``), so a real robot's bag with the
same topics reads without ROS installed. Topics (relative to ``namespace``):

* ``odom`` (nav_msgs/msg/Odometry, required): pose x, z and twist linear x, z, the body's
  travel, height and rates (docs/ros_interface.md);
* ``wrench`` (geometry_msgs/msg/WrenchStamped, optional): the commands received; each is held
  for ``command_timeout`` as the sim holds it (force.x forward, force.z up).

Times: the odometry header stamps. If the first one is within 1 s of zero the stamps are
taken as the sim's time since the model's start; otherwise (a real robot's wall-clock stamps)
t = 0 is put one sample interval before the first odometry sample, the robot taken to be at
rest there. ``origin`` overrides both.
"""

from __future__ import annotations

import heapq
import math
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.fit.log import Commands, MotionLog
from vibro_ros.recording.reader import READ_ERRORS, BagReader

ODOM_TYPE = "nav_msgs/msg/Odometry"
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
SIM_TIME_LIMIT = 1.0   # [s] a first stamp below this is sim time from the model's start


def _topic(name: str, namespace: str) -> str:
    if name.startswith("/"):
        return name
    return f"{namespace.rstrip('/')}/{name}" if namespace.strip("/") else f"/{name}"


def _decoded(files: list[Path], topics: list[str]) -> Iterator[tuple[str, Any, int]]:
    """(topic, decoded message, log time [ns]) of ``topics`` across the bag's files, in log-time order."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    def one(file: Path):
        with open(file, "rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            try:
                for _schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics):
                    yield channel.topic, decoded, message.log_time
            except READ_ERRORS as err:
                raise RecordingError(f"corrupt MCAP file: {file} ({type(err).__name__}: {err})") from err

    yield from heapq.merge(*(one(f) for f in files), key=lambda item: item[2])


def _stamp(msg: Any) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def read_log(path: str | Path, *, rest_height: float, namespace: str = "",
             odom: str = "odom", wrench: str = "wrench", command_timeout: float = 0.5,
             origin: float | None = None) -> MotionLog:
    """Read a bag's odometry and wrench commands.

    Parameters
    ----------
    path : str or Path
        The bag directory (or one .mcap file).
    rest_height : float
        Odometry z of the robot at rest [m] (the hinge height ``h`` of the scenario's rest
        geometry for the sim's odometry); the log's y is z minus it.
    namespace : str
        Namespace of the relative topic names (e.g. ``/robot1``).
    odom, wrench : str
        Topic names (relative to the namespace unless they start with ``/``).
    command_timeout : float
        How long a wrench command is held [s] (the scenario's ``command_timeout``).
    origin : float, optional
        Stamp [s] of the model's start (t = 0); default as in the module notes.

    Returns
    -------
    MotionLog
        The log (model time).

    Raises
    ------
    RecordingError
        The bag cannot be read.
    ConfigError
        The bag lacks the odometry topic, holds it with another type, or has no samples
        after the origin.
    """
    odom_topic, wrench_topic = _topic(odom, namespace), _topic(wrench, namespace)
    with BagReader(path) as bag:
        topics = bag.topics
        files = list(bag.files)
    if odom_topic not in topics:
        have = ", ".join(f"{t.name} ({t.type})" for t in topics.values()) or "no topics"
        raise ConfigError(f"bag {path} has no odometry topic {odom_topic} ({ODOM_TYPE}); it "
                          f"holds {have}")
    for name, want in ((odom_topic, ODOM_TYPE), (wrench_topic, WRENCH_TYPE)):
        if name in topics and topics[name].type != want:
            raise ConfigError(f"bag {path}: topic {name} has type {topics[name].type}, expected {want}")
    wanted = [odom_topic] + ([wrench_topic] if wrench_topic in topics else [])
    rows: list[tuple[float, float, float, float, float]] = []
    cmds: list[tuple[float, float, float]] = []
    for topic, msg, log_time in _decoded(files, wanted):
        if topic == odom_topic:
            p, v = msg.pose.pose.position, msg.twist.twist.linear
            rows.append((_stamp(msg), p.x, p.z, v.x, v.z))
        else:
            # The sim stamps its record of a command with its receipt time (log time).
            f = msg.wrench.force
            cmds.append((log_time * 1e-9, f.x, f.z))
    if not rows:
        raise ConfigError(f"bag {path}: topic {odom_topic} holds no messages")
    data = np.array(sorted(rows))
    notes = []
    if origin is None:
        if data[0, 0] < SIM_TIME_LIMIT:
            origin = 0.0
            notes.append("time origin: the stamps are sim time from the model's start (t = 0 at stamp 0)")
        else:
            dt = float(np.median(np.diff(data[:, 0]))) if len(data) > 1 else 0.0
            origin = float(data[0, 0]) - dt
            notes.append(f"time origin: one sample interval ({dt:g} s) before the first odometry "
                         "stamp, the robot taken to be at rest there")
    else:
        notes.append(f"time origin: stamp {origin:.9g} s (given)")
    if not math.isfinite(origin):
        raise ConfigError(f"the time origin must be finite, got {origin!r}")
    t = data[:, 0] - origin
    keep = t > 0
    if not keep.any():
        raise ConfigError(f"bag {path}: no odometry sample after the time origin")
    # Repeated stamps (a republished sample) keep their first copy.
    t_kept = t[keep]
    unique = np.concatenate(([True], np.diff(t_kept) > 0))
    d = data[keep][unique]
    notes.append(f"rest height {rest_height:.6g} m subtracted from odometry z")
    c = np.array(sorted(cmds)) if cmds else np.zeros((0, 3))
    commands = Commands(c[:, 0] - origin, c[:, 1], c[:, 2], float(command_timeout))
    if cmds:
        notes.append(f"{len(cmds)} wrench commands on {wrench_topic}, each held {command_timeout:g} s")
    else:
        notes.append(f"no wrench commands ({wrench_topic} {'empty' if wrench_topic in topics else 'absent'}): "
                     "the built-in excitation of the scenario alone")
    return MotionLog(t=d[:, 0] - origin, x=d[:, 1], y=d[:, 2] - rest_height,
                     vx=d[:, 3], vy=d[:, 4], commands=commands, source=str(path), notes=tuple(notes))
