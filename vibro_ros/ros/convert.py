"""Pure translation between the model's records and ROS messages (no node state).

Axes: the model's paper axes are x forward, y up; ROS uses x forward, z up (REP-103), so
paper y is ROS z and ROS y (sideways) is always 0. Units are SI. Every stamp is sim time in
integer nanoseconds. Each builder takes an optional ``out`` message to fill in place (the
node reuses its messages at 100 Hz) and returns it; a new message is made when ``out`` is
None. The sim node, the in-process recorder and the sample-bag script all share these.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, TransformStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8
from visualization_msgs.msg import Marker, MarkerArray

from vibro_ros.model.geometry import RestGeometry
from vibro_ros.model.ground import Ground
from vibro_ros.model.state import State
from vibro_ros.ros import inbound

ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
FEET_JOINT = "feet_slide"
MARKER_NAMESPACE = "vibro"
# Marker ids (stable, so a viewer replaces them in place).
BODY_ID, LEG1_ID, LEG2_ID, FEET_ID, GROUND_ID = range(5)
# Visual sizes [m]: the model has no body or foot dimensions, these only draw it.
BODY_HEIGHT = 0.04
FOOT_THICKNESS = 0.01
LEG_WIDTH = 0.008
GROUND_LENGTH = 40.0        # re-centred every GROUND_TILE metres as the robot travels
GROUND_TILE = 10.0
GROUND_THICKNESS = 0.002
# Wrench components the planar model cannot apply (force.y, torque.*) are accepted up to this
# magnitude [N, N*m] (rounding noise from upstream transforms) and rejected above it.
NON_PLANAR_TOLERANCE = 1e-6
# Kinds of refused commands; a refusal reason starts with its kind and a colon.
REJECT_NON_FINITE, REJECT_TOO_LARGE, REJECT_NON_PLANAR = "non-finite", "too large", "non-planar"
REJECT_OVERSIZE, REJECT_MALFORMED = inbound.OVERSIZE, inbound.MALFORMED
# Rotor speed commands (ros/rotor_input.py): a count that fits no rotor layout, no rotors.
REJECT_COUNT, REJECT_NO_ROTORS = "wrong count", "no rotors"
REJECT_KINDS = (REJECT_NON_FINITE, REJECT_TOO_LARGE, REJECT_NON_PLANAR, REJECT_OVERSIZE,
                REJECT_MALFORMED, REJECT_COUNT, REJECT_NO_ROTORS)
# Largest serialized wrench command taken [bytes of CDR]: 64 B of numbers and stamp plus a
# frame id of up to ~950 characters. Longer ones (a flood of 64 kB frame ids) are refused
# from their size alone, before anything is built from them in Python.
MAX_COMMAND_BYTES = 1024


def namespace_prefix(namespace: str) -> str:
    """The default frame prefix of a node namespace: ``/robot1`` -> ``robot1/``, ``/`` -> ''."""
    name = namespace.strip("/")
    return f"{name}/" if name else ""


def frame_names(namespace: str) -> tuple[str, str]:
    """(odom, base_link) frame ids for a node namespace: ``/robot1`` -> ``robot1/odom``."""
    prefix = namespace_prefix(namespace)
    return f"{prefix}{ODOM_FRAME}", f"{prefix}{BASE_FRAME}"


def to_stamp(stamp_ns: int, out: Time | None = None) -> Time:
    """builtin_interfaces/Time for ``stamp_ns`` [ns] (non-negative)."""
    out = Time() if out is None else out
    out.sec, out.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return out


def stamp_to_ns(stamp: Time) -> int:
    """Nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def clock(stamp_ns: int, out: Clock | None = None) -> Clock:
    """rosgraph_msgs/Clock at ``stamp_ns`` [ns]."""
    out = Clock() if out is None else out
    to_stamp(stamp_ns, out.clock)
    return out


def odometry(state: State, stamp_ns: int, geometry: RestGeometry, out: Odometry | None = None,
             frame_id: str = ODOM_FRAME, child_frame_id: str = BASE_FRAME) -> Odometry:
    """nav_msgs/Odometry of the body (hinge D, the body's mass centre).

    Pose in ``frame_id``: x = travel [m] since the last reset, z = height of D above the
    ground [m] (``geometry.h`` at rest), orientation identity (the body does not rotate).
    Twist in ``child_frame_id`` (parallel to odom): linear x = vx, z = vy [m/s]. Ground truth,
    so the covariances stay zero.
    """
    if out is None:
        out = Odometry()
        out.pose.pose.orientation.w = 1.0
    out.header.frame_id = frame_id
    out.child_frame_id = child_frame_id
    to_stamp(stamp_ns, out.header.stamp)
    position = out.pose.pose.position
    position.x = state.x
    position.z = geometry.h + state.y
    linear = out.twist.twist.linear
    linear.x = state.vx
    linear.z = state.vy
    return out


def transform(state: State, stamp_ns: int, geometry: RestGeometry,
              out: TransformStamped | None = None, frame_id: str = ODOM_FRAME,
              child_frame_id: str = BASE_FRAME) -> TransformStamped:
    """odom -> base_link (the pose of :func:`odometry`) for /tf."""
    if out is None:
        out = TransformStamped()
        out.transform.rotation.w = 1.0
    out.header.frame_id = frame_id
    out.child_frame_id = child_frame_id
    to_stamp(stamp_ns, out.header.stamp)
    out.transform.translation.x = state.x
    out.transform.translation.z = geometry.h + state.y
    return out


def contact(state: State, stamp_ns: int, out: WrenchStamped | None = None,
            frame_id: str = ODOM_FRAME) -> WrenchStamped:
    """Ground reaction on the feet [N]: force.x = friction (forward positive), force.z =
    normal force; all zero in FLIGHT. Axes of ``frame_id`` (world-parallel), acting at the
    feet (whose position is ``friction_state``'s)."""
    out = WrenchStamped() if out is None else out
    out.header.frame_id = frame_id
    to_stamp(stamp_ns, out.header.stamp)
    out.wrench.force.x = state.friction_force
    out.wrench.force.z = state.normal_force
    return out


def friction_state(state: State, stamp_ns: int, out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState with the one prismatic joint ``feet_slide``: position = feet
    position along the ground [m], velocity = slip velocity [m/s] (0 in STICK), effort =
    friction force on the feet [N]."""
    if out is None:
        out = JointState(name=[FEET_JOINT], position=[0.0], velocity=[0.0], effort=[0.0])
    to_stamp(stamp_ns, out.header.stamp)
    out.position[0] = state.feet_x
    out.velocity[0] = state.feet_vx
    out.effort[0] = state.friction_force
    return out


def contact_mode(state: State, out: UInt8 | None = None) -> UInt8:
    """std_msgs/UInt8: 0 STICK, 1 SLIP_FORWARD, 2 SLIP_BACKWARD, 3 FLIGHT."""
    out = UInt8() if out is None else out
    out.data = int(state.mode)
    return out


def _marker(marker_id: int, kind: int, rgba: tuple[float, float, float, float]) -> Marker:
    m = Marker(ns=MARKER_NAMESPACE, id=marker_id, type=kind, action=Marker.ADD)
    m.pose.orientation.w = 1.0
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def _new_markers(geometry: RestGeometry) -> MarkerArray:
    span = abs(geometry.a0x - geometry.b0x)
    body = _marker(BODY_ID, Marker.CUBE, (0.2, 0.4, 0.8, 0.9))
    body.scale.x, body.scale.y, body.scale.z = max(span, 0.05) + 0.04, 0.08, BODY_HEIGHT
    legs = []
    for marker_id, rgba in ((LEG1_ID, (0.9, 0.5, 0.1, 1.0)), (LEG2_ID, (0.9, 0.8, 0.1, 1.0))):
        leg = _marker(marker_id, Marker.LINE_STRIP, rgba)
        leg.scale.x = LEG_WIDTH
        leg.points = [Point(), Point()]
        legs.append(leg)
    feet = _marker(FEET_ID, Marker.CUBE, (0.3, 0.3, 0.3, 1.0))
    feet.scale.x, feet.scale.y, feet.scale.z = span + 0.02, 0.06, FOOT_THICKNESS
    ground = _marker(GROUND_ID, Marker.CUBE, (0.45, 0.55, 0.45, 0.6))
    ground.scale.x, ground.scale.y, ground.scale.z = GROUND_LENGTH, 1.0, GROUND_THICKNESS
    ground.pose.position.z = -GROUND_THICKNESS / 2
    return MarkerArray(markers=[body, *legs, feet, ground])


def markers(state: State, stamp_ns: int, geometry: RestGeometry,
            out: MarkerArray | None = None, frame_id: str = ODOM_FRAME) -> MarkerArray:
    """visualization_msgs/MarkerArray in ``frame_id``: the body (a box centred on hinge D),
    legs 1 (A-D) and 2 (B-D) as lines, the feet (a plate joining hinges A and B) and the
    ground. Positions follow the model exactly; the sizes are only for drawing."""
    if out is None:
        out = _new_markers(geometry)
    body, leg1, leg2, feet, ground = out.markers[:5]   # (then the ground's, if any: static)
    d_x, d_z = state.x, geometry.h + state.y
    a_x, b_x = state.feet_x - geometry.a0x, state.feet_x - geometry.b0x
    foot_z = state.feet_z
    body.pose.position.x, body.pose.position.z = d_x, d_z
    for leg, hinge_x in ((leg1, a_x), (leg2, b_x)):
        p, q = leg.points
        p.x, p.z = hinge_x, foot_z
        q.x, q.z = d_x, d_z
    feet.pose.position.x = 0.5 * (a_x + b_x)
    feet.pose.position.z = foot_z - FOOT_THICKNESS / 2
    ground.pose.position.x = GROUND_TILE * math.floor(d_x / GROUND_TILE + 0.5)
    for m in out.markers:
        m.header.frame_id = frame_id
        to_stamp(stamp_ns, m.header.stamp)
    return out


GROUND_MARKERS_ID = 100    # the ground's zones, then its gravity arrow


def ground_markers(ground: Ground) -> list[Marker]:
    """The ground's friction zones (flat boxes on it, bluer the lower their mu_k) and, on an
    incline, gravity as an arrow in the ground's frame (leaning back uphill) with the slope's
    angle; none on level ground without zones. Frame and stamp are set with the robot's."""
    out = []
    for i, z in enumerate(ground.zones):
        grip = min(z.mu_k, 1.0)
        m = _marker(GROUND_MARKERS_ID + i, Marker.CUBE, (1.0 - grip, 0.3, grip, 0.7))
        m.scale.x, m.scale.y, m.scale.z = z.x_max - z.x_min, 1.0, 0.002
        m.pose.position.x, m.pose.position.z = 0.5 * (z.x_min + z.x_max), 0.001
        m.text = f"mu_s {z.mu_s:g}, mu_k {z.mu_k:g}"
        out.append(m)
    if ground.incline:
        arrow = _marker(GROUND_MARKERS_ID + len(ground.zones), Marker.ARROW, (0.9, 0.9, 0.9, 1.0))
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.01, 0.02, 0.03
        top = Point(x=0.0, z=0.5)
        arrow.points = [top, Point(x=-0.2 * math.sin(ground.incline),
                                   z=0.5 - 0.2 * math.cos(ground.incline))]
        arrow.text = f"gravity: incline {math.degrees(ground.incline):.3g} deg"
        out.append(arrow)
    return out


def force_to_wrench(force: tuple[float, float], stamp_ns: int, out: WrenchStamped | None = None,
                    frame_id: str = BASE_FRAME) -> WrenchStamped:
    """A wrench command for the sim: paper (fx, fy) [N] -> force.x, force.z."""
    out = WrenchStamped() if out is None else out
    out.header.frame_id = frame_id
    to_stamp(stamp_ns, out.header.stamp)
    out.wrench.force.x = float(force[0])
    out.wrench.force.z = float(force[1])
    return out


def wrench_from_cdr(data: bytes) -> tuple[WrenchStamped | None, str]:
    """A serialized geometry_msgs/WrenchStamped (CDR) as ``(msg, "")``, or ``(None, reason)``
    when it is longer than MAX_COMMAND_BYTES (reason kind REJECT_OVERSIZE) or no
    WrenchStamped at all (REJECT_MALFORMED: truncated, not CDR); never raises
    (:func:`vibro_ros.ros.inbound.decode`)."""
    return inbound.decode(data, WrenchStamped, MAX_COMMAND_BYTES,
                          "a wrench command")


def wrench_to_force(msg: WrenchStamped, max_force: float) -> tuple[tuple[float, float] | None, str]:
    """Validate a wrench command; return ``((fx, fy), "")`` in paper axes [N] or ``(None, reason)``,
    the reason starting with its kind (REJECT_NON_FINITE, ...) and a colon.

    Refused: any non-finite component; a planar force (force.x, force.z) of magnitude above
    ``max_force`` [N]; force.y or any torque component above NON_PLANAR_TOLERANCE (the model
    is planar and the body does not rotate, so these cannot be applied). The frame id is not
    checked: the body never rotates, so base_link and odom axes coincide.
    """
    f, t = msg.wrench.force, msg.wrench.torque
    components = (("force.x", f.x), ("force.y", f.y), ("force.z", f.z),
                  ("torque.x", t.x), ("torque.y", t.y), ("torque.z", t.z))
    bad = [f"{name} = {value}" for name, value in components if not math.isfinite(value)]
    if bad:
        return None, f"{REJECT_NON_FINITE}: {', '.join(bad)}"
    magnitude = math.hypot(f.x, f.z)
    if magnitude > max_force:
        return None, (f"{REJECT_TOO_LARGE}: force magnitude {magnitude!r} N exceeds "
                      f"max_force {max_force!r} N")
    for name, value in components:
        if name not in ("force.x", "force.z") and abs(value) > NON_PLANAR_TOLERANCE:
            return None, (f"{REJECT_NON_PLANAR}: {name} = {value:.6g}, but the model is planar "
                          "(use force.x forward and force.z up only)")
    return (f.x, f.z), ""
