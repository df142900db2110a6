"""The MJCF text of the suspension mechanism built from a :class:`Params`, and the MuJoCo
settings it uses (independent cross-check; no ``mujoco`` needed to generate the text).

``mujoco`` is a test/dev extra (requirements-dev.txt), never a runtime dependency of the model:
:func:`import_mujoco` imports it lazily where it is needed, so importing this package works
without it.

The generated model (MuJoCo z up = paper y up, x forward, the plane z = 0 is the ground):

* ``body{i}``: mass m1 on two slide joints (x, z), no rotation (as in the model); hinge D is
  the site ``D{i}`` at the body's origin, at height h above the hinges A, B.
* ``feet{i}``: the rigid foot assembly on two slide joints (x, z) with a small mass m_f
  (MuJoCo needs one): ``params.foot_mass`` when > 0, else ``MujocoSettings.foot_mass_ratio*m1``.
  It carries the hinge sites ``A{i}``, ``B{i}`` and a contact sphere resting on the plane.
* legs: spatial tendons A-D (leg 1) and B-D (leg 2) with stiffness k_i, damping c_i and spring
  length L_i0 + P_i/k_i, so that at the rest geometry each leg pushes with its preload P_i.
  A leg with k_i = 0 and a preload gets it from a constant-force actuator on its tendon
  (bias term only, no control input). Tendon and actuator force are positive when they
  lengthen the leg, i.e. compression positive, as in the model.
* ground: the plane, friction coefficient ``mu`` (MuJoCo has one coefficient, no separate
  static/kinetic friction), elliptic cone, soft contact (``solref``/``solimp``), ``impratio``;
  the ground's incline tilts gravity in the model's (the ground's) axes; friction zones set
  the feet's coefficient per step from the zone under them (:mod:`.rotors`).
* leg end stops (``stop_stiffness`` > 0): per leg two actuators on its tendon, a unilateral
  spring-damper past ``stop_min_ratio*L_i0`` and ``stop_max_ratio*L_i0`` (:func:`stops_xml`).
* the floor under the body (:func:`floor_xml`): the model's compliant contact law, an actuator
  on the body's vertical joint with force ground_stiffness*depth + ground_damping*rate (never
  pulling) once the body is ``body_clearance`` below rest, and Coulomb friction as a dry
  friction constraint on its horizontal joint bounded by mu times that force. (MuJoCo's own
  contacts cannot carry this law: their normal force also cancels the other forces on the
  body, and their friction is a velocity servo of rate ground_damping/m1, 167 1/s for the
  device, too slow to stop a body that slides onto the floor within an impact.) A box under
  hinge D shows the body's bottom; it touches nothing.
* stops and floor are switched on per MuJoCo step (actuator control 0 or 1, the floor's friction
  bound) from the state at the step's start, with the model's plastic impacts where they switch
  on and where the feet touch down: :meth:`MujocoRobots.gate
  <vibro_ros.crosscheck.mujoco_model.MujocoRobots.gate>`.
* excitation F1 = ``params.excitation`` (plus an optional constant force) enters each step
  through ``qfrc_applied`` on the body's slide joints, evaluated at the step's midpoint; the
  unbalanced exciter's rotors are integrated by the twin itself (:class:`.rotors.TwinRotors`).

Several robots (each with its own Params, or ``n_robots`` copies of one) can share one model
for throughput benchmarks; they do not touch each other (contype/conaffinity).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import Mode

STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT = (int(Mode.STICK), int(Mode.SLIP_FORWARD),
                                              int(Mode.SLIP_BACKWARD), int(Mode.FLIGHT))


def import_mujoco():
    """``import mujoco``, with a message that says how to get it (a dev extra)."""
    try:
        import mujoco  # noqa: PLC0415  (lazy on purpose: not a runtime dependency)
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the MuJoCo cross-check needs the 'mujoco' package, a dev extra: "
                          "pip install -r requirements-dev.txt") from exc
    return mujoco


def mujoco_available() -> bool:
    """True when ``mujoco`` can be imported."""
    try:
        import_mujoco()
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class MujocoSettings:
    """Numerical settings of the MuJoCo twin (SI). The defaults are the cross-check's choice
    (docs/validation.md explains it with measurements).

    timestep [s]: MuJoCo step; integrator: MuJoCo integrator name.
    mu: ground friction coefficient; None = ``params.mu_k``.
    foot_mass_ratio: feet mass as a fraction of m1 where ``params.foot_mass`` is 0.
    foot_radius [m]: radius of the feet's contact sphere.
    cone, impratio, noslip_iterations, noslip_tolerance, iterations, tolerance: solver options.
    solref, solimp: contact softness (MuJoCo's (timeconst [s], dampratio) and impedance).
    settle [s]: time the model settles under gravity (no excitation) before t = 0.
    stick_velocity [m/s]: |feet vx| below this counts as STICK when classifying modes.
    flight_gap [m]: the feet count as in FLIGHT only when they carry no normal force and
        their sphere is more than this above the plane (shorter contact losses are the
        soft contact's micro-bounces; see ``MujocoRobots.modes``).
    """

    timestep: float = 2.0e-4
    integrator: str = "implicitfast"
    mu: float | None = None
    foot_mass_ratio: float = 0.01
    foot_radius: float = 0.01
    cone: str = "elliptic"
    impratio: float = 100.0
    noslip_iterations: int = 20
    noslip_tolerance: float = 1.0e-10
    iterations: int = 100
    tolerance: float = 1.0e-10
    solref: tuple[float, float] = (0.001, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    settle: float = 0.3
    stick_velocity: float = 1.0e-3
    flight_gap: float = 1.0e-4

    def foot_mass(self, params: Params) -> float:
        """Feet mass [kg] the MuJoCo model uses for ``params``."""
        return params.foot_mass if params.foot_mass > 0.0 else self.foot_mass_ratio * params.m1

    def friction(self, params: Params) -> float:
        """Ground friction coefficient [-] the MuJoCo model uses for ``params``."""
        return params.mu_k if self.mu is None else float(self.mu)

    def replace(self, **changes) -> "MujocoSettings":
        """A copy with ``changes`` applied."""
        return dataclasses.replace(self, **changes)

    def describe(self) -> str:
        """One line with every setting (for reports)."""
        return ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in dataclasses.fields(self))


DEFAULT_SETTINGS = MujocoSettings()


def xml_float(value: float) -> str:
    return repr(float(value))


def option_xml(settings: MujocoSettings, g: float, incline: float = 0.0) -> str:
    """The ``<option>`` element: step, gravity ``g`` [m/s^2] along -z (the ground's normal),
    tilted by the ground's ``incline`` [rad] (a forward component -g*sin), integrator, solver."""
    gx, gz = (-g * math.sin(incline), -g * math.cos(incline)) if incline else (0.0, -g)
    return f"""<option timestep="{xml_float(settings.timestep)}" gravity="{xml_float(gx)} 0 {xml_float(gz)}"
          integrator="{settings.integrator}" cone="{settings.cone}" impratio="{xml_float(settings.impratio)}"
          noslip_iterations="{int(settings.noslip_iterations)}"
          noslip_tolerance="{xml_float(settings.noslip_tolerance)}"
          iterations="{int(settings.iterations)}" tolerance="{xml_float(settings.tolerance)}"/>"""


def softness_xml(settings: MujocoSettings) -> str:
    """The contact softness attributes ``solref="..." solimp="..."``."""
    solref = " ".join(xml_float(v) for v in settings.solref)
    solimp = " ".join(xml_float(v) for v in settings.solimp)
    return f'solref="{solref}" solimp="{solimp}"'


BOTTOM_HALF = 0.01   # half height of the body's bottom box [m] (its underside is what touches)
UNLIMITED = 1e12     # [N]: the open side of a one-sided force range


def stops_xml(tendon: str, p: Params, l0: float) -> str:
    """The end stops of one leg: two actuators on its tendon whose force is
    ctrl*(k*(L_stop - L) - c*dL/dt) (k = stop_stiffness, c = stop_damping), clamped by their
    force range to push only: the short stop lengthens the leg (force >= 0), the long one
    shortens it (force <= 0). ctrl is 1 while the leg is past that stop, else 0 (set per step
    by ``MujocoRobots.gate``), so a stop acts only past it and never pulls, as in the model."""
    k, c = p.stop_stiffness, p.stop_damping
    out = []
    for side, ratio, lo, hi in (("short", p.stop_min_ratio, 0.0, UNLIMITED),
                                ("long", p.stop_max_ratio, -UNLIMITED, 0.0)):
        out.append(f"""
    <general name="stop_{side}_{tendon}" tendon="{tendon}" gaintype="affine"
             gainprm="{xml_float(k * ratio * l0)} {xml_float(-k)} {xml_float(-c)}" biastype="none"
             ctrllimited="true" ctrlrange="0 1" forcelimited="true" forcerange="{xml_float(lo)} {xml_float(hi)}"/>""")
    return "".join(out)


def floor_xml(p: Params, n: int) -> str:
    """The floor's normal force on robot ``n``'s body: an actuator on its vertical joint with
    force ctrl*(ground_stiffness*(z_floor - z) - ground_damping*dz/dt), never pulling, where
    z_floor = -body_clearance (the joint reads 0 at rest); ctrl as for the stops."""
    k, c = p.ground_stiffness, p.ground_damping
    return f"""
    <general name="floor{n}" joint="body{n}_z" gaintype="affine"
             gainprm="{xml_float(-k * p.body_clearance)} {xml_float(-k)} {xml_float(-c)}" biastype="none"
             ctrllimited="true" ctrlrange="0 1" forcelimited="true" forcerange="0 {xml_float(UNLIMITED)}"/>"""


def excitation_row(e: Excitation) -> list[float]:
    """(amplitude, omega, phase, offset) of F1x then F1y: one column of ``MujocoRobots._ex``."""
    return [e.x.amplitude, e.x.omega, e.x.phase, e.x.offset,
            e.y.amplitude, e.y.omega, e.y.phase, e.y.offset]


def as_list(params: Params | Sequence[Params], n_robots: int) -> list[Params]:
    if isinstance(params, Params):
        if n_robots < 1:
            raise ValueError(f"n_robots must be >= 1, got {n_robots!r}")
        return [params] * n_robots
    plist = list(params)
    if not plist or not all(isinstance(p, Params) for p in plist):
        raise ValueError("params must be a Params or a non-empty sequence of Params")
    if len({(p.g, p.ground.incline) for p in plist}) != 1:
        raise ValueError("robots sharing one MuJoCo model must share the gravity g and the "
                         "ground's incline")
    return plist


def build_mjcf(params: Params | Sequence[Params], settings: MujocoSettings = DEFAULT_SETTINGS,
               n_robots: int = 1) -> str:
    """MJCF text of the mechanism: ``n_robots`` copies of ``params``, or one robot per entry
    of a sequence of Params (see the module docstring)."""
    plist = as_list(params, n_robots)
    r = settings.foot_radius
    # The floor's friction: as soft as the feet's contact (its bound is set per step).
    floor_friction = (f'solreffriction="{" ".join(xml_float(v) for v in settings.solref)}" '
                      f'solimpfriction="{" ".join(xml_float(v) for v in settings.solimp)}"')
    bodies, tendons, actuators = [], [], []
    for n, p in enumerate(plist):
        geo = rest_geometry(p)
        mf = settings.foot_mass(p)
        mu = settings.friction(p)
        light = 1e-6 * p.m1  # rotational inertia: irrelevant (no rotation) but must be > 0
        yoff = 0.5 * n
        # With friction zones the feet's coefficient is set per step (the zone under them):
        # their geom's priority makes it the contact's.
        priority = ' priority="1"' if p.ground.zones else ""
        bodies.append(f"""
    <body name="feet{n}" pos="0 {xml_float(yoff)} {xml_float(r)}">
      <joint name="feet{n}_x" type="slide" axis="1 0 0"/>
      <joint name="feet{n}_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{xml_float(mf)}" diaginertia="{xml_float(light)} {xml_float(light)} {xml_float(light)}"/>
      <geom name="foot{n}" type="sphere" size="{xml_float(r)}" contype="1" conaffinity="0"
            friction="{xml_float(mu)} 0 0" condim="3" rgba=".3 .3 .8 1"{priority}/>
      <site name="A{n}" pos="{xml_float(-geo.a0x)} 0 0" size="0.005"/>
      <site name="B{n}" pos="{xml_float(-geo.b0x)} 0 0" size="0.005"/>
    </body>
    <body name="body{n}" pos="0 {xml_float(yoff)} {xml_float(r + geo.h)}">
      <joint name="body{n}_x" type="slide" axis="1 0 0" {floor_friction}/>
      <joint name="body{n}_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{xml_float(p.m1)}" diaginertia="{xml_float(light)} {xml_float(light)} {xml_float(light)}"/>
      <geom name="bottom{n}" type="box" size="0.05 0.03 {xml_float(BOTTOM_HALF)}"
            pos="0 0 {xml_float(p.body_clearance - r - geo.h + BOTTOM_HALF)}" contype="0" conaffinity="0"
            mass="0" rgba=".8 .3 .3 1"/>
      <site name="D{n}" pos="0 0 0" size="0.005"/>
    </body>""")
        actuators.append(floor_xml(p, n))
        for i, hinge, k, c, pre, l0 in ((1, "A", p.k1, p.c1, geo.p1, geo.l10),
                                        (2, "B", p.k2, p.c2, geo.p2, geo.l20)):
            springlength = l0 + pre / k if k > 0.0 else l0
            tendons.append(f"""
    <spatial name="leg{i}_{n}" stiffness="{xml_float(k)}" damping="{xml_float(c)}" springlength="{xml_float(springlength)}"
             width="0.003">
      <site site="{hinge}{n}"/>
      <site site="D{n}"/>
    </spatial>""")
            if p.stop_stiffness > 0.0:
                actuators.append(stops_xml(f"leg{i}_{n}", p, l0))
            if k == 0.0 and pre != 0.0:
                # Constant axial force: the preload of a leg that has no stiffness.
                actuators.append(f"""
    <general name="preload{i}_{n}" tendon="leg{i}_{n}" gaintype="fixed" gainprm="0"
             biastype="affine" biasprm="{xml_float(pre)} 0 0" ctrllimited="false"/>""")
    return f"""<mujoco model="vibro_ros_suspension">
  <compiler angle="radian" autolimits="true"/>
  {option_xml(settings, plist[0].g, plist[0].ground.incline)}
  <default>
    <geom {softness_xml(settings)}/>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="1"
          friction="{xml_float(settings.friction(plist[0]))} 0 0" condim="3"/>{''.join(bodies)}
  </worldbody>
  <tendon>{''.join(tendons)}
  </tendon>
  <actuator>{''.join(actuators)}
  </actuator>
</mujoco>
"""


__all__ = ["MujocoSettings", "DEFAULT_SETTINGS", "build_mjcf", "import_mujoco", "mujoco_available"]
