"""A :class:`~vibro_ros.fit.log.MotionLog` written as a bag with the sim's topics, for logs
made outside the sim (the MuJoCo twin, a synthetic log with noise): odom
(nav_msgs/msg/Odometry, as the sim publishes it) and wrench (the commands, at their receipt
times). Uses the project's recorder (:class:`vibro_ros.recording.recorder.Recorder`) and the
ROS message classes, so it needs the ROS Python packages (the sim's environment).
"""

from __future__ import annotations

from pathlib import Path

from vibro_ros.fit.log import MotionLog


def write_bag(log: MotionLog, path: str | Path, *, rest_height: float, stamp_offset: int = 0) -> None:
    """Write ``log`` to the bag directory ``path`` (which must not exist).

    Parameters
    ----------
    log : MotionLog
        The log (model time is written as the stamps, t = 0 at stamp 0, as the sim's bags).
    path : str or Path
        Bag directory to create.
    rest_height : float
        Added to y for odometry z [m] (the scenario's hinge height at rest).
    stamp_offset : int
        Added to every stamp [ns] (e.g. a wall-clock start, as a real robot's bag has).
    """
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry

    from vibro_ros.recording.recorder import Recorder

    odom = Odometry()
    odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
    odom.pose.pose.orientation.w = 1.0
    wrench = WrenchStamped()
    wrench.header.frame_id = "base_link"
    c = log.commands
    events = sorted([(stamp_offset + int(round(t * 1e9)), 0, i) for i, t in enumerate(log.t)]
                    + [(stamp_offset + int(round(t * 1e9)), 1, i) for i, t in enumerate(c.t)])
    with Recorder(path, background=False) as rec:
        for ns, kind, i in events:
            if kind == 0:
                odom.header.stamp.sec, odom.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                odom.pose.pose.position.x = float(log.x[i])
                odom.pose.pose.position.z = float(log.y[i] + rest_height)
                odom.twist.twist.linear.x = float(log.vx[i])
                odom.twist.twist.linear.z = float(log.vy[i])
                rec.record("odom", odom, ns)
            else:
                wrench.header.stamp.sec, wrench.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                wrench.wrench.force.x, wrench.wrench.force.z = float(c.fx[i]), float(c.fy[i])
                rec.record("wrench", wrench, ns)
