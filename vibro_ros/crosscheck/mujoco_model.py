"""The suspension mechanism rebuilt in MuJoCo from a :class:`Params` (independent cross-check).

An independent implementation of the same mechanism with a general-purpose engine, used by
``python -m vibro_ros.crosscheck`` (docs/validation.md) and by the benchmarks. It lives outside
``vibro_ros.model`` (pure numpy/scipy). ``mujoco`` is a test/dev extra (requirements-dev.txt),
never a runtime dependency of the model: it is imported lazily inside the functions that need
it, so importing this module works without it.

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
  static/kinetic friction), elliptic cone, soft contact (``solref``/``solimp``), ``impratio``.
* excitation F1 = ``params.excitation`` (plus an optional constant force) enters each step
  through ``qfrc_applied`` on the body's slide joints, evaluated at the step's midpoint.

Several robots (each with its own Params, or ``n_robots`` copies of one) can share one model
for throughput benchmarks; they do not touch each other (contype/conaffinity). Typical use::

    robots = build_model(params)               # compiled and settled at the rest state, t = 0
    robots.step(5000)                          # 1 s at the default 0.2 ms step
    robots.x(), robots.y(), robots.modes()     # per robot: body position, contact mode

    run = run_mujoco(params, duration=8.0)     # one robot, sampled every 1 ms (MujocoRun)
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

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


def _f(value: float) -> str:
    return repr(float(value))


def _option_xml(settings: MujocoSettings, g: float) -> str:
    """The ``<option>`` element: step, gravity ``g`` [m/s^2] along -z, integrator, solver."""
    return f"""<option timestep="{_f(settings.timestep)}" gravity="0 0 {_f(-g)}"
          integrator="{settings.integrator}" cone="{settings.cone}" impratio="{_f(settings.impratio)}"
          noslip_iterations="{int(settings.noslip_iterations)}"
          noslip_tolerance="{_f(settings.noslip_tolerance)}"
          iterations="{int(settings.iterations)}" tolerance="{_f(settings.tolerance)}"/>"""


def _softness_xml(settings: MujocoSettings) -> str:
    """The contact softness attributes ``solref="..." solimp="..."``."""
    solref = " ".join(_f(v) for v in settings.solref)
    solimp = " ".join(_f(v) for v in settings.solimp)
    return f'solref="{solref}" solimp="{solimp}"'


def _excitation_row(e: Excitation) -> list[float]:
    """(amplitude, omega, phase, offset) of F1x then F1y: one column of ``MujocoRobots._ex``."""
    return [e.x.amplitude, e.x.omega, e.x.phase, e.x.offset,
            e.y.amplitude, e.y.omega, e.y.phase, e.y.offset]


def _as_list(params: Params | Sequence[Params], n_robots: int) -> list[Params]:
    if isinstance(params, Params):
        if n_robots < 1:
            raise ValueError(f"n_robots must be >= 1, got {n_robots!r}")
        return [params] * n_robots
    plist = list(params)
    if not plist or not all(isinstance(p, Params) for p in plist):
        raise ValueError("params must be a Params or a non-empty sequence of Params")
    if len({p.g for p in plist}) != 1:
        raise ValueError("robots sharing one MuJoCo model must share the gravity g")
    return plist


def build_mjcf(params: Params | Sequence[Params], settings: MujocoSettings = DEFAULT_SETTINGS,
               n_robots: int = 1) -> str:
    """MJCF text of the mechanism: ``n_robots`` copies of ``params``, or one robot per entry
    of a sequence of Params (see the module docstring)."""
    plist = _as_list(params, n_robots)
    r = settings.foot_radius
    bodies, tendons, actuators = [], [], []
    for n, p in enumerate(plist):
        geo = rest_geometry(p)
        mf = settings.foot_mass(p)
        mu = settings.friction(p)
        light = 1e-6 * p.m1  # rotational inertia: irrelevant (no rotation) but must be > 0
        yoff = 0.5 * n
        bodies.append(f"""
    <body name="feet{n}" pos="0 {_f(yoff)} {_f(r)}">
      <joint name="feet{n}_x" type="slide" axis="1 0 0"/>
      <joint name="feet{n}_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_f(mf)}" diaginertia="{_f(light)} {_f(light)} {_f(light)}"/>
      <geom name="foot{n}" type="sphere" size="{_f(r)}" contype="1" conaffinity="0"
            friction="{_f(mu)} 0 0" condim="3" rgba=".3 .3 .8 1"/>
      <site name="A{n}" pos="{_f(-geo.a0x)} 0 0" size="0.005"/>
      <site name="B{n}" pos="{_f(-geo.b0x)} 0 0" size="0.005"/>
    </body>
    <body name="body{n}" pos="0 {_f(yoff)} {_f(r + geo.h)}">
      <joint name="body{n}_x" type="slide" axis="1 0 0"/>
      <joint name="body{n}_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_f(p.m1)}" diaginertia="{_f(light)} {_f(light)} {_f(light)}"/>
      <geom type="box" size="0.05 0.03 0.02" contype="0" conaffinity="0" mass="0" rgba=".8 .3 .3 1"/>
      <site name="D{n}" pos="0 0 0" size="0.005"/>
    </body>""")
        for i, hinge, k, c, pre, l0 in ((1, "A", p.k1, p.c1, geo.p1, geo.l10),
                                        (2, "B", p.k2, p.c2, geo.p2, geo.l20)):
            springlength = l0 + pre / k if k > 0.0 else l0
            tendons.append(f"""
    <spatial name="leg{i}_{n}" stiffness="{_f(k)}" damping="{_f(c)}" springlength="{_f(springlength)}"
             width="0.003">
      <site site="{hinge}{n}"/>
      <site site="D{n}"/>
    </spatial>""")
            if k == 0.0 and pre != 0.0:
                # Constant axial force: the preload of a leg that has no stiffness.
                actuators.append(f"""
    <general name="preload{i}_{n}" tendon="leg{i}_{n}" gaintype="fixed" gainprm="0"
             biastype="affine" biasprm="{_f(pre)} 0 0" ctrllimited="false"/>""")
    return f"""<mujoco model="vibro_ros_suspension">
  <compiler angle="radian" autolimits="true"/>
  {_option_xml(settings, plist[0].g)}
  <default>
    <geom {_softness_xml(settings)}/>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="1"
          friction="{_f(settings.friction(plist[0]))} 0 0" condim="3"/>{''.join(bodies)}
  </worldbody>
  <tendon>{''.join(tendons)}
  </tendon>
  <actuator>{''.join(actuators)}
  </actuator>
</mujoco>
"""


class MujocoRobots:
    """A compiled MuJoCo model of ``n`` robots and its data, with what is needed to step it.

    Attributes: ``model``, ``data`` (the raw MjModel / MjData); ``n``; ``params`` (one per
    robot); ``settings``; ``t``: time since the settled rest state [s]; ``z0``, ``x0``: each
    body's position at that rest state [m] (the references of ``y()`` and ``x()``).
    """

    def __init__(self, params: list[Params], settings: MujocoSettings, model, data) -> None:
        mujoco = import_mujoco()
        self.params = params
        self.settings = settings
        self.n = len(params)
        self.model = model
        self.data = data
        self.t = 0.0

        def joint(name):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            return int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])

        idx = {}
        for key in ("body{}_x", "body{}_z", "feet{}_x", "feet{}_z"):
            pairs = [joint(key.format(i)) for i in range(self.n)]
            idx[key] = (np.array([a for a, _ in pairs]), np.array([b for _, b in pairs]))
        self.q_bx, self.v_bx = idx["body{}_x"]
        self.q_bz, self.v_bz = idx["body{}_z"]
        self.q_fx, self.v_fx = idx["feet{}_x"]
        self.q_fz, self.v_fz = idx["feet{}_z"]
        foot_geoms = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"foot{i}")
                      for i in range(self.n)]
        self._robot_of_geom = np.full(model.ngeom, -1, dtype=int)
        self._robot_of_geom[foot_geoms] = np.arange(self.n)
        self._pyramidal = model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._ex = np.array([_excitation_row(p.excitation) for p in params]).T
        self.z0 = data.qpos[self.q_bz].copy()
        self.x0 = data.qpos[self.q_bx].copy()
        mujoco.mj_forward(model, data)

    # ------------------------------------------------------------ quantities
    def x(self) -> np.ndarray:
        """Body forward position relative to the rest state, per robot [m]."""
        return self.data.qpos[self.q_bx] - self.x0

    def y(self) -> np.ndarray:
        """Body height relative to the rest state, per robot [m]."""
        return self.data.qpos[self.q_bz] - self.z0

    def feet_x(self) -> np.ndarray:
        """Feet forward position relative to the rest state, per robot [m]."""
        return self.data.qpos[self.q_fx] - self.x0

    def feet_vx(self) -> np.ndarray:
        """Feet forward velocity, per robot [m/s]."""
        return self.data.qvel[self.v_fx].copy()

    def feet_gap(self) -> np.ndarray:
        """Height of the feet's sphere above the plane, per robot [m] (< 0: it sinks in)."""
        return self.data.qpos[self.q_fz].copy()

    def normal_forces(self) -> np.ndarray:
        """Normal force of the ground on each robot's feet [N] (0 without contact), from the
        contacts the last step solved."""
        d = self.data
        out = np.zeros(self.n)
        ncon = d.ncon
        if ncon:
            geoms = d.contact.geom[:ncon]
            robot = self._robot_of_geom[geoms].max(axis=1)
            addr = d.contact.efc_address[:ncon]
            if self._pyramidal:   # normal = sum of the pyramid's edge forces
                dims = d.contact.dim[:ncon]
                force = np.array([d.efc_force[a:a + 2 * (k - 1)].sum() for a, k in zip(addr, dims)])
            else:
                force = d.efc_force[addr]
            ok = (robot >= 0) & (addr >= 0)
            np.add.at(out, robot[ok], force[ok])
        return out

    def modes(self, normal: np.ndarray | None = None) -> np.ndarray:
        """Contact mode of each robot (Mode codes) after the last step.

        FLIGHT when the feet carry no normal force and hover more than ``flight_gap`` above
        the plane; otherwise STICK when |feet vx| < ``stick_velocity``, else the slip
        direction. (A contact lost by less than ``flight_gap`` is one of the soft contact's
        micro-bounces while sliding; :meth:`dropouts` reports those.)
        """
        normal = self.normal_forces() if normal is None else normal
        v = self.data.qvel[self.v_fx]
        out = np.where(v > 0.0, SLIP_FORWARD, SLIP_BACKWARD)
        out = np.where(np.abs(v) < self.settings.stick_velocity, STICK, out)
        airborne = (normal <= 0.0) & (self.data.qpos[self.q_fz] > self.settings.flight_gap)
        return np.where(airborne, FLIGHT, out)

    def dropouts(self, normal: np.ndarray | None = None) -> np.ndarray:
        """True per robot where the feet carry no normal force but are within ``flight_gap``
        of the plane (a micro-bounce, not a flight)."""
        normal = self.normal_forces() if normal is None else normal
        return (normal <= 0.0) & (self.data.qpos[self.q_fz] <= self.settings.flight_gap)

    # -------------------------------------------------------------- stepping
    def excitation_forces(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Built-in excitation (F1x, F1y) of every robot at time ``t`` [s] [N]."""
        e = self._ex
        fx = e[0] * np.sin(e[1] * t + e[2]) + e[3]
        fy = e[4] * np.sin(e[5] * t + e[6]) + e[7]
        return fx, fy

    def set_excitation(self, excitation: Excitation, robot: int | None = None) -> None:
        """Replace the built-in generator of one robot (or all)."""
        row = _excitation_row(excitation)
        cols = slice(None) if robot is None else robot
        self._ex[:, cols] = np.array(row)[:, None] if robot is None else np.array(row)

    def step(self, n_steps: int = 1, force: tuple[float, float] = (0.0, 0.0),
             excite: bool = True) -> None:
        """Advance ``n_steps`` MuJoCo steps with the built-in excitation (if ``excite``) plus
        the constant ``force`` (fx, fy) [N] on every body."""
        mujoco = import_mujoco()
        m, d = self.model, self.data
        dt = m.opt.timestep
        fx0, fy0 = float(force[0]), float(force[1])
        for _ in range(n_steps):
            if excite:
                fx, fy = self.excitation_forces(self.t + 0.5 * dt)
                d.qfrc_applied[self.v_bx] = fx + fx0
                d.qfrc_applied[self.v_bz] = fy + fy0
            else:
                d.qfrc_applied[self.v_bx] = fx0
                d.qfrc_applied[self.v_bz] = fy0
            mujoco.mj_step(m, d)
            self.t += dt

    def settle(self, duration: float | None = None, rounds: int = 3) -> None:
        """Let the contacts take the weight (no excitation), put each body back at the rest
        geometry over its feet and zero all velocities; repeat ``rounds`` times; then start
        the clock at t = 0. The result is the static rest state: the legs carry m1*g at
        their rest lengths, the feet sit in the plane by the soft contact's penetration."""
        mujoco = import_mujoco()
        duration = self.settings.settle if duration is None else duration
        m, d = self.model, self.data
        steps = max(1, int(round(duration / rounds / m.opt.timestep)))
        for _ in range(rounds):
            self.step(steps, excite=False)
            d.qpos[self.q_bx] = d.qpos[self.q_fx]
            d.qpos[self.q_bz] = d.qpos[self.q_fz]   # both joints read 0 at the rest geometry
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
        d.qfrc_applied[:] = 0.0
        d.time = 0.0
        self.t = 0.0
        self.z0 = d.qpos[self.q_bz].copy()
        self.x0 = d.qpos[self.q_bx].copy()
        mujoco.mj_forward(m, d)

    def penetration(self) -> np.ndarray:
        """How deep each foot sphere sits in the plane [m] (soft contact; at rest after settle)."""
        return -self.data.qpos[self.q_fz].copy()


def build_model(params: Params | Sequence[Params], settings: MujocoSettings = DEFAULT_SETTINGS,
                n_robots: int = 1, settle: bool = True) -> MujocoRobots:
    """Compile the MuJoCo twin: ``n_robots`` copies of ``params``, or one robot per entry of a
    sequence of Params. With ``settle`` it starts at the settled rest state at t = 0.
    ``robots.model`` / ``robots.data`` are the raw MjModel / MjData; ``robots.step(n)``
    advances n MuJoCo steps with each robot's excitation applied."""
    mujoco = import_mujoco()
    plist = _as_list(params, n_robots)
    model = mujoco.MjModel.from_xml_string(build_mjcf(plist, settings))
    data = mujoco.MjData(model)
    robots = MujocoRobots(plist, settings, model, data)
    if settle:
        robots.settle()
    return robots


@dataclass(frozen=True)
class MujocoRun:
    """Samples of one MuJoCo run of a single robot (SI, paper axes), every ``sample`` [s].

    t, x, y: body position relative to the settled rest; feet_x, feet_vx, normal [N];
    mode: Mode codes at the samples. Over the MuJoCo steps after ``t0``: mode_share (STICK,
    SLIP_FORWARD, SLIP_BACKWARD, FLIGHT fractions) and dropout_share (steps without normal
    force within ``flight_gap`` of the plane: micro-bounces, counted in their slip/stick mode).
    penetration [m]: of the feet at rest; wall [s]: time the run took; steps: MuJoCo steps.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    feet_x: np.ndarray
    feet_vx: np.ndarray
    normal: np.ndarray
    mode: np.ndarray
    mode_share: tuple[float, float, float, float]
    dropout_share: float
    penetration: float
    wall: float
    steps: int
    settings: MujocoSettings


def run_mujoco(params: Params, duration: float, settings: MujocoSettings = DEFAULT_SETTINGS,
               sample: float = 1.0e-3, t0: float = 0.0, force: tuple[float, float] = (0.0, 0.0),
               excite: bool = True) -> MujocoRun:
    """Simulate one robot for ``duration`` [s] from the settled rest state and sample it every
    ``sample`` [s] (a whole number of MuJoCo steps); count the modes at every MuJoCo step after
    ``t0`` [s]. ``force``: constant extra force on the body [N]; ``excite``: apply the
    built-in excitation ``params.excitation``."""
    start = time.perf_counter()
    robots = build_model(params, settings)
    mujoco = import_mujoco()
    m, d = robots.model, robots.data
    dt = m.opt.timestep
    per_sample = max(1, int(round(sample / dt)))
    n_samples = int(round(duration / (per_sample * dt)))
    cols = {k: np.empty(n_samples + 1) for k in ("t", "x", "y", "fx", "fv", "n")}
    mode_col = np.empty(n_samples + 1, dtype=int)
    counts = np.zeros(4)
    dropouts = 0
    penetration = float(robots.penetration()[0])
    qbx, qbz, qfx, qfz = (int(a[0]) for a in (robots.q_bx, robots.q_bz, robots.q_fx, robots.q_fz))
    vbx, vbz, vfx = (int(a[0]) for a in (robots.v_bx, robots.v_bz, robots.v_fx))
    x0, z0 = float(robots.x0[0]), float(robots.z0[0])
    ex = params.excitation
    ax, wx, px, ox = ex.x.amplitude, ex.x.omega, ex.x.phase, ex.x.offset
    ay, wy, py, oy = ex.y.amplitude, ex.y.omega, ex.y.phase, ex.y.offset
    fx0, fy0 = float(force[0]), float(force[1])
    v_stick, gap = settings.stick_velocity, settings.flight_gap
    pyramidal = robots._pyramidal
    qfrc, qpos, qvel, efc = d.qfrc_applied, d.qpos, d.qvel, d.efc_force

    def normal_now() -> float:
        # One robot, one foot sphere on the plane: at most one contact.
        if d.ncon == 0:
            return 0.0
        a = int(d.contact.efc_address[0])
        if a < 0:
            return 0.0
        return float(efc[a:a + 4].sum()) if pyramidal else float(efc[a])

    def classify(normal: float) -> int:
        v = qvel[vfx]
        if normal <= 0.0 and qpos[qfz] > gap:
            return FLIGHT
        if abs(v) < v_stick:
            return STICK
        return SLIP_FORWARD if v > 0.0 else SLIP_BACKWARD

    def record(j: int, t: float) -> None:
        normal = normal_now()
        cols["t"][j] = t
        cols["x"][j] = qpos[qbx] - x0
        cols["y"][j] = qpos[qbz] - z0
        cols["fx"][j] = qpos[qfx] - x0
        cols["fv"][j] = qvel[vfx]
        cols["n"][j] = normal
        mode_col[j] = classify(normal)

    record(0, 0.0)
    step = 0
    for j in range(1, n_samples + 1):
        for _ in range(per_sample):
            tm = (step + 0.5) * dt
            if excite:
                qfrc[vbx] = ax * math.sin(wx * tm + px) + ox + fx0
                qfrc[vbz] = ay * math.sin(wy * tm + py) + oy + fy0
            else:
                qfrc[vbx] = fx0
                qfrc[vbz] = fy0
            mujoco.mj_step(m, d)
            step += 1
            if step * dt > t0 + 0.5 * dt:
                normal = normal_now()
                counts[classify(normal)] += 1
                if normal <= 0.0 and qpos[qfz] <= gap:
                    dropouts += 1
        record(j, step * dt)
    robots.t = step * dt
    total = max(counts.sum(), 1.0)
    return MujocoRun(cols["t"], cols["x"], cols["y"], cols["fx"], cols["fv"], cols["n"], mode_col,
                     tuple(float(c) for c in counts / total), dropouts / total, penetration,
                     time.perf_counter() - start, step, settings)


# ------------------------------------------------------------------ stick creep
def block_creep(settings: MujocoSettings = DEFAULT_SETTINGS, mass: float = 30.3, mu: float = 0.5,
                g: float = 9.81, fraction: float = 0.5, duration: float = 1.0) -> float:
    """Stick creep of MuJoCo's friction with ``settings`` [m/s]: a rigid block of ``mass``
    [kg] on the same contact sphere, pushed sideways with ``fraction`` of mu*m*g (ideal Coulomb
    friction: 0). Measured over the second half of ``duration`` [s]."""
    mujoco = import_mujoco()
    r = settings.foot_radius
    soft = _softness_xml(settings)
    xml = f"""<mujoco>
  {_option_xml(settings, g)}
  <worldbody>
    <geom type="plane" size="0 0 1" friction="{_f(mu)} 0 0" condim="3" {soft}/>
    <body pos="0 0 {_f(r)}">
      <joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_f(mass)}" diaginertia="1e-5 1e-5 1e-5"/>
      <geom type="sphere" size="{_f(r)}" friction="{_f(mu)} 0 0" condim="3" {soft}/>
    </body>
  </worldbody>
</mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    n_settle = int(round(0.1 / m.opt.timestep))
    for _ in range(n_settle):
        mujoco.mj_step(m, d)
    d.qfrc_applied[0] = fraction * mu * mass * g
    half = int(round(0.5 * duration / m.opt.timestep))
    for _ in range(half):
        mujoco.mj_step(m, d)
    x0 = d.qpos[0]
    for _ in range(half):
        mujoco.mj_step(m, d)
    return float((d.qpos[0] - x0) / (half * m.opt.timestep))


def mechanism_creep(params: Params, settings: MujocoSettings = DEFAULT_SETTINGS,
                    fraction: float = 0.25, duration: float = 4.0) -> float:
    """Stick creep of the feet of the whole mechanism [m/s]: no excitation, a constant
    forward push on the body of ``fraction`` of mu*(m1 + m_f)*g (sub-threshold: the exact
    model sticks), averaged over the second half of ``duration`` [s] (the lightly damped
    suspension keeps swinging under the step load; the average is over many swings)."""
    mu = settings.friction(params)
    push = fraction * mu * (params.m1 + settings.foot_mass(params)) * params.g
    run = run_mujoco(params, duration, settings, force=(push, 0.0), excite=False)
    half = len(run.t) // 2
    return float((run.feet_x[-1] - run.feet_x[half]) / (run.t[-1] - run.t[half]))


# ------------------------------------------------------------------ throughput
def throughput(params: Params | Sequence[Params], n_robots: int = 1, sim_time: float = 1.0,
               settings: MujocoSettings = DEFAULT_SETTINGS) -> dict[str, float]:
    """Time MuJoCo stepping ``n_robots`` robots (or one per Params of a sequence) in one model
    for ``sim_time`` simulated seconds, excitation applied each step, from the settled rest.

    Returns {"robots", "mujoco_steps", "timestep", "wall_s", "robot_seconds_per_s" (simulated
    robot-seconds per wall second), "robot_steps_per_s" (MuJoCo robot-steps per wall second),
    "robot_ms_per_s" (simulated robot-milliseconds per wall second, comparable with 1 ms
    physics periods)}. Compilation and settling are not timed.
    """
    robots = build_model(params, settings, n_robots)
    steps = int(round(sim_time / robots.model.opt.timestep))
    start = time.perf_counter()
    robots.step(steps)
    wall = time.perf_counter() - start
    n = robots.n
    simulated = steps * robots.model.opt.timestep
    return {"robots": float(n), "mujoco_steps": float(steps), "timestep": robots.model.opt.timestep,
            "wall_s": wall, "robot_seconds_per_s": n * simulated / wall,
            "robot_steps_per_s": n * steps / wall, "robot_ms_per_s": 1000.0 * n * simulated / wall}


__all__ = ["MujocoSettings", "DEFAULT_SETTINGS", "MujocoRobots", "MujocoRun", "build_mjcf",
           "build_model", "run_mujoco", "block_creep", "mechanism_creep", "throughput",
           "import_mujoco", "mujoco_available"]
