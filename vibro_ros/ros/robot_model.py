"""The robot as a kinematic tree: URDF text, joint positions and link transforms (no ROS import).

The mechanism is a closed loop (body - leg 1 - feet - leg 2 - body); a URDF is a tree, so the
loop is cut at hinge B, as a mechanical engineer would draw it:

    base_link (the body, origin at hinge D)
      leg1_hinge  (revolute at D)      -> leg1_link   (leg 1's upper tube, along its local +z)
        leg1_spring (prismatic)        -> leg1_end    (leg 1's lower end, at hinge A)
          feet_hinge (revolute at A)   -> feet        (the foot assembly, parallel to odom)
      leg2_hinge  (revolute at D)      -> leg2_link
        leg2_spring (prismatic)        -> leg2_end    (at hinge B: the cut of the loop)
      imu_joint   (fixed)              -> imu_link    (the IMU, on top of the body)

Every joint is zero at the rest state: a hinge's position is the leg's rotation from its rest
angle about the y axis [rad], a spring's the leg's extension beyond its rest length [m]
(positive = longer). The feet hinge turns by minus leg 1's hinge angle, so the feet stay level
as the model has them. ``transforms`` composes the same origins and axes as the URDF text, so
robot_state_publisher fed with ``joint_states`` and this URDF gives the same tree as the sim.
Axes are ROS's (x forward, z up); the model's paper y is ROS z.

With the unbalanced exciter the body also carries its rotors: continuous joints
``exciter_rotor1`` (and ``exciter_rotor2``) -> links ``rotor1`` (``rotor2``), at hinge D, each
turning in its own sense (rotor 1 from +x towards +z: axis -y; rotor 2 the other way), its
position the rotor's angle (State.rotor_angle), drawn with its eccentric mass, which points
along the exciter's ``direction`` at angle 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from vibro_ros.model.geometry import RestGeometry, rest_geometry
from vibro_ros.model.params import Params
from vibro_ros.model.state import State

ROBOT_NAME = "vibro_robot"
BASE_LINK = "base_link"
JOINT_NAMES = ("leg1_hinge", "leg1_spring", "feet_hinge", "leg2_hinge", "leg2_spring")
ROTOR_JOINTS = ("exciter_rotor1", "exciter_rotor2")   # the unbalanced exciter's, in order
ROTOR_RADIUS = 0.03        # drawing: the rotor disc and its mass's eccentricity [m]
IMU_LINK = "imu_link"      # the IMU's frame (sensor_msgs/Imu header), parallel to the body's
IMU_JOINT = "imu_joint"    # fixed: the body does not turn, so the IMU reads the body's motion
# Drawing sizes [m]: the model has no body or foot dimensions (as the markers' in convert).
BODY_HEIGHT = 0.04
BODY_WIDTH = 0.08
FOOT_THICKNESS = 0.01
FOOT_WIDTH = 0.06
LEG_RADIUS = 0.004
TUBE_FRACTION = 0.6        # each leg's tube and rod are this fraction of its rest length
JOINT_EFFORT = 1.0e6       # URDF wants effort/velocity limits; the model sets none [N, N*m]
JOINT_VELOCITY = 1.0e3     # [m/s, rad/s]
IMU_SIZE = 0.01            # [m] the drawn IMU chip
IMU_OFFSET = (0.0, 0.0, 0.5 * BODY_HEIGHT + 0.5 * IMU_SIZE)   # on top of the body box [m]
COLORS = {"body": (0.2, 0.4, 0.8, 0.9), "leg1": (0.9, 0.5, 0.1, 1.0),
          "leg2": (0.9, 0.8, 0.1, 1.0), "feet": (0.3, 0.3, 0.3, 1.0),
          "imu": (0.1, 0.7, 0.2, 1.0), "rotor": (0.6, 0.1, 0.1, 1.0)}


@dataclass(frozen=True)
class Joint:
    """One URDF joint. ``origin`` (x, z) [m] and ``pitch`` [rad] place the child frame in the
    parent's at position 0; ``kind`` 'revolute' turns about +y, 'continuous' about ``axis``
    (+y or -y), 'prismatic' moves along ``axis`` (a unit vector of the child frame at
    position 0)."""

    name: str
    kind: str
    parent: str
    child: str
    origin: tuple[float, float]
    pitch: float
    axis: tuple[float, float, float]
    limits: tuple[float, float]


@dataclass(frozen=True)
class RobotModel:
    """The tree of one robot: ``joints`` in JOINT_NAMES order, the rest geometry, the body's
    and the feet's masses [kg] (the legs are massless springs in the model) and drawing sizes
    [m]."""

    joints: tuple[Joint, ...]
    geometry: RestGeometry
    mass: float
    feet_mass: float
    body_length: float
    feet_length: float
    feet_offset: float          # x of the feet plate's centre in the feet frame (origin at A) [m]
    rotor_direction: float = 0.0   # the rotors' masses point this way at angle 0 [rad]

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints' names, in ``joints`` order (JOINT_NAMES, then the rotors')."""
        return tuple(j.name for j in self.joints)

@dataclass(frozen=True)
class Frames:
    """Frame names of one robot: ``prefix`` + the odom frame, the body frame (the URDF's root
    link) and the other links."""

    prefix: str = ""
    odom_id: str = "odom"
    base_id: str = BASE_LINK

    @property
    def odom(self) -> str:
        return self.prefix + self.odom_id

    @property
    def base(self) -> str:
        return self.prefix + self.base_id

    def link(self, name: str) -> str:
        """The frame of URDF link ``name`` (BASE_LINK is the body frame)."""
        return self.base if name == BASE_LINK else self.prefix + name


def _leg_pitch(vx: float, vz: float) -> float:
    """Rotation about +y [rad] that turns +z into the direction (vx, vz)."""
    return math.atan2(vx, vz)


def robot_model(params: Params) -> RobotModel:
    """The kinematic tree of the robot ``params`` describes."""
    g = rest_geometry(params)
    pitch1 = _leg_pitch(g.a0x, g.h)     # leg 1 points A -> D, leg 2 B -> D
    pitch2 = _leg_pitch(g.b0x, g.h)
    span = abs(g.a0x - g.b0x)
    joints = (
        Joint("leg1_hinge", "revolute", BASE_LINK, "leg1_link", (0.0, 0.0), pitch1, (0, 1, 0),
              (-math.pi, math.pi)),
        Joint("leg1_spring", "prismatic", "leg1_link", "leg1_end", (0.0, -g.l10), 0.0, (0, 0, -1),
              (-g.l10, g.l10)),
        Joint("feet_hinge", "revolute", "leg1_end", "feet", (0.0, 0.0), -pitch1, (0, 1, 0),
              (-math.pi, math.pi)),
        Joint("leg2_hinge", "revolute", BASE_LINK, "leg2_link", (0.0, 0.0), pitch2, (0, 1, 0),
              (-math.pi, math.pi)),
        Joint("leg2_spring", "prismatic", "leg2_link", "leg2_end", (0.0, -g.l20), 0.0, (0, 0, -1),
              (-g.l20, g.l20)),
    )
    ex = params.excitation
    if ex.model == "unbalanced":
        joints += tuple(Joint(ROTOR_JOINTS[i], "continuous", BASE_LINK, f"rotor{i + 1}", (0.0, 0.0),
                              0.0, (0, -1 if i == 0 else 1, 0), (-math.inf, math.inf))
                        for i in range(ex.unbalanced.rotors))
    return RobotModel(joints=joints, geometry=g, mass=params.m1, feet_mass=params.foot_mass,
                      body_length=max(span, 0.05) + 0.04, feet_length=span + 0.02,
                      feet_offset=0.5 * (g.a0x - g.b0x),
                      rotor_direction=ex.unbalanced.direction)


def total_mass(model: RobotModel) -> float:
    """Mass of the robot [kg]: the body's and the feet's (what the URDF's inertials add up to)."""
    return model.mass + model.feet_mass


def joint_positions(model: RobotModel, state: State) -> tuple[float, ...]:
    """Joint positions (``model.joint_names`` order) of ``state`` [rad, m]."""
    g = model.geometry
    u = state.x - state.feet_x           # D relative to the feet, forward and up [m]
    y = state.y - state.feet_z
    (ax, az), (bx, bz) = (g.a0x + u, g.h + y), (g.b0x + u, g.h + y)
    turn1 = _leg_pitch(ax, az) - model.joints[0].pitch
    turn2 = _leg_pitch(bx, bz) - model.joints[3].pitch
    legs = (turn1, math.hypot(ax, az) - g.l10, -turn1, turn2, math.hypot(bx, bz) - g.l20)
    return legs + tuple(state.rotor_angle[:len(model.joints) - len(legs)])


def joint_velocities(model: RobotModel, state: State) -> tuple[float, ...]:
    """Joint velocities (``model.joint_names`` order) of ``state`` [rad/s, m/s]: the legs'
    hinge and spring rates from the body's motion over the feet, the rotors' speeds."""
    g = model.geometry
    u, y = state.x - state.feet_x, state.y - state.feet_z
    du, dy = state.vx - state.feet_vx, state.vy - state.feet_vz
    rates = []
    for rx, rz in ((g.a0x + u, g.h + y), (g.b0x + u, g.h + y)):
        sq = rx * rx + rz * rz
        rates.append(((rz * du - rx * dy) / sq, (rx * du + rz * dy) / math.sqrt(sq)))
    (turn1, ext1), (turn2, ext2) = rates
    legs = (turn1, ext1, -turn1, turn2, ext2)
    return legs + tuple(state.rotor_speed[:len(model.joints) - len(legs)])


def transforms(model: RobotModel, positions: tuple[float, ...]
               ) -> list[tuple[str, str, tuple[float, float, float], tuple[float, float, float, float]]]:
    """(parent, child, translation (x, y, z) [m], rotation quaternion (x, y, z, w)) of each
    joint at ``positions``: origin, then the joint's motion, as robot_state_publisher does;
    the fixed IMU joint last."""
    out = []
    for joint, q in zip(model.joints, positions):
        x, z = joint.origin
        pitch = joint.pitch
        if joint.kind == "revolute":
            pitch += q
        elif joint.kind == "continuous":
            pitch += joint.axis[1] * q
        else:  # the axis is in the child frame at position 0, i.e. rotated by the origin's pitch
            ax, _, az = joint.axis
            c, s = math.cos(joint.pitch), math.sin(joint.pitch)
            x += q * (c * ax + s * az)
            z += q * (-s * ax + c * az)
        out.append((joint.parent, joint.child, (x, 0.0, z),
                    (0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2))))
    out.append((BASE_LINK, IMU_LINK, IMU_OFFSET, (0.0, 0.0, 0.0, 1.0)))
    return out


def _visual(geometry: str, xyz: tuple[float, float, float], color: str) -> str:
    x, y, z = xyz
    return (f'    <visual><origin xyz="{x!r} {y!r} {z!r}" rpy="0 0 0"/>'
            f'<geometry>{geometry}</geometry><material name="{color}"/></visual>\n')


def _inertial(mass: float, xyz: tuple[float, float, float],
              size: tuple[float, float, float]) -> str:
    """An inertial: ``mass`` [kg] spread as a solid box of ``size`` [m] centred at ``xyz``."""
    (x, y, z), (lx, ly, lz), m = xyz, size, mass
    return (f'    <inertial><mass value="{m!r}"/><origin xyz="{x!r} {y!r} {z!r}" rpy="0 0 0"/>'
            f'<inertia ixx="{m * (ly * ly + lz * lz) / 12!r}" iyy="{m * (lx * lx + lz * lz) / 12!r}" '
            f'izz="{m * (lx * lx + ly * ly) / 12!r}" ixy="0" ixz="0" iyz="0"/></inertial>\n')


def _box(x: float, y: float, z: float) -> str:
    return f'<box size="{x!r} {y!r} {z!r}"/>'


def _cylinder(length: float) -> str:
    return f'<cylinder radius="{LEG_RADIUS!r}" length="{length!r}"/>'


def urdf(model: RobotModel, frames: Frames = Frames()) -> str:
    """URDF XML of the robot, as robot_description. Link names are ``frames``' (e.g.
    ``robot1/base_link``: the sim's /tf frames, so a viewer needs no prefix setting); joint
    names carry no prefix: they are the names in the robot's own ``joint_states``.

    Visuals: the body a box on D, each leg a tube from D and a rod from its lower hinge (they
    overlap and slide as the leg's length changes), the feet a plate under hinges A and B.
    Every link with mass has an inertial (inertia of its drawn box), so the URDF's mass is the
    robot's (:func:`total_mass`): the body m1 [kg], the feet foot_mass [kg] (massless feet,
    foot_mass = 0, have none); the legs are massless springs.
    """
    g = model.geometry
    links = {
        BASE_LINK: _visual(_box(model.body_length, BODY_WIDTH, BODY_HEIGHT), (0, 0, 0), "body"),
        "leg1_link": _visual(_cylinder(TUBE_FRACTION * g.l10), (0, 0, -0.5 * TUBE_FRACTION * g.l10),
                             "leg1"),
        "leg1_end": _visual(_cylinder(TUBE_FRACTION * g.l10), (0, 0, 0.5 * TUBE_FRACTION * g.l10),
                            "leg1"),
        "feet": _visual(_box(model.feet_length, FOOT_WIDTH, FOOT_THICKNESS),
                        (model.feet_offset, 0, -0.5 * FOOT_THICKNESS), "feet"),
        "leg2_link": _visual(_cylinder(TUBE_FRACTION * g.l20), (0, 0, -0.5 * TUBE_FRACTION * g.l20),
                             "leg2"),
        "leg2_end": _visual(_cylinder(TUBE_FRACTION * g.l20), (0, 0, 0.5 * TUBE_FRACTION * g.l20),
                            "leg2"),
        IMU_LINK: _visual(_box(IMU_SIZE, IMU_SIZE, IMU_SIZE), (0, 0, 0), "imu"),
    }
    links[BASE_LINK] += _inertial(model.mass, (0.0, 0.0, 0.0),
                                  (model.body_length, BODY_WIDTH, BODY_HEIGHT))
    beta = model.rotor_direction
    for j in model.joints[len(JOINT_NAMES):]:
        # The disc in the x-z plane (a cylinder along y) and its mass at angle `direction`.
        mass_at = (ROTOR_RADIUS * math.cos(beta), 0.0, ROTOR_RADIUS * math.sin(beta))
        links[j.child] = (
            f'    <visual><origin xyz="0 0 0" rpy="{math.pi / 2!r} 0 0"/><geometry><cylinder '
            f'radius="{1.3 * ROTOR_RADIUS!r}" length="0.005"/></geometry><material name="rotor"/>'
            '</visual>\n'
            + _visual(f'<sphere radius="{0.3 * ROTOR_RADIUS!r}"/>', mass_at, "rotor"))
    if model.feet_mass > 0.0:
        links["feet"] += _inertial(model.feet_mass, (model.feet_offset, 0.0, -0.5 * FOOT_THICKNESS),
                                   (model.feet_length, FOOT_WIDTH, FOOT_THICKNESS))
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(ROBOT_NAME)}>\n']
    for name, (r, gr, b, a) in COLORS.items():
        if name == "rotor" and len(model.joints) == len(JOINT_NAMES):
            continue   # no rotors, no rotor material (the URDF as without the exciter)
        parts.append(f'  <material name="{name}"><color rgba="{r} {gr} {b} {a}"/></material>\n')
    for name, body in links.items():
        parts.append(f'  <link name={quoteattr(frames.link(name))}>\n{body}  </link>\n')
    for j in model.joints:
        x, z = j.origin
        lower, upper = j.limits
        parts.append(
            f'  <joint name={quoteattr(j.name)} type="{j.kind}">'
            f'<parent link={quoteattr(frames.link(j.parent))}/><child link={quoteattr(frames.link(j.child))}/>'
            f'<origin xyz="{x!r} 0 {z!r}" rpy="0 {j.pitch!r} 0"/>'
            f'<axis xyz="{j.axis[0]} {j.axis[1]} {j.axis[2]}"/>'
            + ("" if j.kind == "continuous" else
               f'<limit lower="{lower!r}" upper="{upper!r}" effort="{JOINT_EFFORT!r}" '
               f'velocity="{JOINT_VELOCITY!r}"/>') + '</joint>\n')
    x, y, z = IMU_OFFSET
    parts.append(
        f'  <joint name={quoteattr(IMU_JOINT)} type="fixed">'
        f'<parent link={quoteattr(frames.link(BASE_LINK))}/><child link={quoteattr(frames.link(IMU_LINK))}/>'
        f'<origin xyz="{x!r} {y!r} {z!r}" rpy="0 0 0"/></joint>\n')
    parts.append("</robot>\n")
    return "".join(parts)
