"""Reading a rosbag2 MCAP bag into a :class:`~vibro_ros.fit.log.MotionLog`.

The bag is opened with the project's strict reader (:class:`vibro_ros.recording.reader.BagReader`:
a truncated, corrupt or unfinished bag is refused with the reason), and its messages are
decoded from the schemas stored in the bag (``mcap_ros2``), so a real robot's bag with the
same topics reads without ROS installed. Topics (relative to ``namespace``):

* ``odom`` (nav_msgs/msg/Odometry, required): pose x, z and twist linear x, z, the body's
  travel, height and rates (docs/ros_interface.md);
* ``tracked_pose`` (geometry_msgs/msg/PoseWithCovarianceStamped, optional): a lab's tracking
  of the body, x and z (header stamp: when it was measured);
* ``imu`` (sensor_msgs/msg/Imu, optional): the body's specific force; linear_acceleration x and
  z plus gravity (the scenario's, ground incline included) give the body's acceleration;
* ``wrench`` (geometry_msgs/msg/WrenchStamped, optional): the commands received; each is held
  for ``command_timeout`` as the sim holds it (force.x forward, force.z up);
* ``commands`` (std_msgs/msg/Float64MultiArray, optional): the unbalanced exciter's rotor speed
  commands [rad/s], held the same way (then the rotors are commanded to 0).

Odometry is the sim's ground truth, which a real robot does not have: ``use`` picks the
sources of measured motion (default: all present). At least one of odometry and the tracked
pose is needed (the travel).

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
from vibro_ros.fit.log import Commands, MotionLog, Series
from vibro_ros.recording.reader import READ_ERRORS, BagReader

ODOM_TYPE = "nav_msgs/msg/Odometry"
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
POSE_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"
IMU_TYPE = "sensor_msgs/msg/Imu"
ROTOR_TYPE = "std_msgs/msg/Float64MultiArray"
SOURCES = ("odom", "pose", "imu")   # the measured motion a fit may use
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
             origin: float | None = None, pose: str = "tracked_pose", imu: str = "imu",
             rotor: str = "commands", use: tuple = SOURCES,
             gravity: tuple[float, float] = (0.0, 9.81)) -> MotionLog:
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
    pose, imu, rotor : str
        Topics of the tracked pose, the IMU and the rotor speed commands.
    use : tuple of str
        Sources of measured motion to read, of SOURCES ("odom", "pose", "imu").
    gravity : tuple of float
        (forward, normal) gravity [m/s^2] in the ground's axes (geometry.gravity_components).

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
    bad = sorted(set(use) - set(SOURCES))
    if bad or not use:
        raise ConfigError(f"unknown measured-motion source(s) {bad or use}; known: {', '.join(SOURCES)}")
    topic = {k: _topic(n, namespace) for k, n in (("odom", odom), ("pose", pose), ("imu", imu),
                                                  ("wrench", wrench), ("rotor", rotor))}
    want = {"odom": ODOM_TYPE, "pose": POSE_TYPE, "imu": IMU_TYPE, "wrench": WRENCH_TYPE,
            "rotor": ROTOR_TYPE}
    with BagReader(path) as bag:
        topics = bag.topics
        files = list(bag.files)
    for k, name in topic.items():
        if name in topics and topics[name].type != want[k]:
            raise ConfigError(f"bag {path}: topic {name} has type {topics[name].type}, expected {want[k]}")
    present = [k for k in use if topic[k] in topics and topics[topic[k]].message_count]
    if not ({"odom", "pose"} & set(present)):
        have = ", ".join(f"{t.name} ({t.type})" for t in topics.values()) or "no topics"
        wanted = " or ".join(f"{topic[k]} ({want[k]})" for k in ("odom", "pose") if k in use)
        raise ConfigError(f"bag {path} has no {wanted or 'odometry or tracked pose (not in --use)'} "
                          f"to measure the travel; it holds {have}")
    reading = {topic[k]: k for k in present + ["wrench", "rotor"] if topic[k] in topics}
    rows: dict[str, list] = {k: [] for k in SOURCES}
    cmds: list[tuple[float, float, float]] = []
    rotor_cmds: list[tuple[float, tuple]] = []
    forward, normal = gravity
    for name, msg, log_time in _decoded(files, list(reading)):
        kind = reading[name]
        if kind == "odom":
            p, v = msg.pose.pose.position, msg.twist.twist.linear
            rows["odom"].append((_stamp(msg), p.x, p.z, v.x, v.z))
        elif kind == "pose":
            p = msg.pose.pose.position
            rows["pose"].append((_stamp(msg), p.x, p.z))
        elif kind == "imu":
            a = msg.linear_acceleration
            rows["imu"].append((_stamp(msg), a.x + forward, a.z - normal))
        elif kind == "wrench":
            # The sim stamps its record of a command with its receipt time (log time).
            f = msg.wrench.force
            cmds.append((log_time * 1e-9, f.x, f.z))
        else:
            rotor_cmds.append((log_time * 1e-9, tuple(float(v) for v in msg.data)))
    first = min(r[0][0] for r in (sorted(v) for v in rows.values() if v))
    notes = []
    if origin is None:
        main_rows = sorted(rows["odom"] or rows["pose"])
        if first < SIM_TIME_LIMIT:
            origin = 0.0
            notes.append("time origin: the stamps are sim time from the model's start (t = 0 at stamp 0)")
        else:
            dt = float(np.median(np.diff([r[0] for r in main_rows]))) if len(main_rows) > 1 else 0.0
            origin = first - dt
            notes.append(f"time origin: one sample interval ({dt:g} s) before the first measured "
                         "sample, the robot taken to be at rest there")
    else:
        notes.append(f"time origin: stamp {origin:.9g} s (given)")
    if not math.isfinite(origin):
        raise ConfigError(f"the time origin must be finite, got {origin!r}")

    def series(kind: str) -> np.ndarray:
        data = np.array(sorted(rows[kind])) if rows[kind] else np.zeros((0, 5 if kind == "odom" else 3))
        data[:, 0] -= origin
        data = data[data[:, 0] > 0]
        # Repeated stamps (a republished sample) keep their first copy.
        return data[np.concatenate(([True], np.diff(data[:, 0]) > 0))] if len(data) else data

    odom_d, pose_d, imu_d = series("odom"), series("pose"), series("imu")
    if not len(odom_d) and not len(pose_d):
        raise ConfigError(f"bag {path}: no odometry or tracked-pose sample after the time origin")
    extra = {}
    if len(pose_d):
        extra["pose_x"] = Series(pose_d[:, 0], pose_d[:, 1])
        extra["pose_y"] = Series(pose_d[:, 0], pose_d[:, 2] - rest_height)
    if len(imu_d):
        extra["imu_ax"] = Series(imu_d[:, 0], imu_d[:, 1])
        extra["imu_ay"] = Series(imu_d[:, 0], imu_d[:, 2])
    notes.append("measured motion: " + ", ".join(
        f"{k} ({topic[k]}, {n} samples)" for k, n in (("odom", len(odom_d)), ("pose", len(pose_d)),
                                                     ("imu", len(imu_d))) if n)
        + (f"; rest height {rest_height:.6g} m subtracted from z" if len(odom_d) or len(pose_d) else ""))
    if len(imu_d):
        notes.append("IMU: gravity added back to the specific force; its constant bias is taken "
                     "out of the comparison (the mean residual)")
    c = np.array(sorted(cmds)) if cmds else np.zeros((0, 3))
    rotor_cmds.sort(key=lambda r: r[0])
    commands = Commands(c[:, 0] - origin, c[:, 1], c[:, 2], float(command_timeout),
                        np.array([r[0] for r in rotor_cmds]) - origin if rotor_cmds else np.zeros(0),
                        tuple(r[1] for r in rotor_cmds))
    notes.append(f"{len(cmds)} wrench command(s) on {topic['wrench']}" +
                 (f", {len(rotor_cmds)} rotor speed command(s) on {topic['rotor']}" if rotor_cmds else "")
                 + f", each held {command_timeout:g} s")
    z = np.zeros(0)
    return MotionLog(t=odom_d[:, 0] if len(odom_d) else z, x=odom_d[:, 1] if len(odom_d) else z,
                     y=odom_d[:, 2] - rest_height if len(odom_d) else z,
                     vx=odom_d[:, 3] if len(odom_d) else z, vy=odom_d[:, 4] if len(odom_d) else z,
                     commands=commands, source=str(path), notes=tuple(notes), extra=extra)
