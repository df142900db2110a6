"""The suspension mechanism rebuilt in MuJoCo, generated from a :class:`Params` (cross-check).

An independent implementation of the same mechanism with a general-purpose engine, used by
``python -m vibro_ros.crosscheck`` and by the benchmarks. ``mujoco`` is a test/dev extra
(requirements-dev.txt), never a runtime dependency: it is imported lazily inside the functions
that need it, so importing this module costs nothing and works without it.

The model (MuJoCo z up = paper y up; x forward; the plane is the ground):

* ``body``: mass m1 on two slide joints (x, z), no rotation (as in the model). Hinge D is
  the site ``D`` at the body's origin.
* ``feet``: one rigid foot assembly with a small mass m_f (MuJoCo needs one; ``params.foot_mass``
  when it is > 0, else ``MujocoSettings.foot_mass_ratio * m1``) on two slide joints (x, z),
  carrying the sites ``A`` and ``B`` and a contact sphere that touches the plane.
* legs: spatial tendons D-A (leg 1) and D-B (leg 2) with stiffness k_i, damping c_i and spring
  length L_i0 + P_i/k_i, so that at the rest geometry each leg pushes with its preload P_i
  (compression positive, as in the model). A leg with k_i = 0 and a preload gets its
  preload from a constant-force actuator on its tendon (bias term only, no control).
* ground: a plane with the friction coefficient ``mu`` (one coefficient: MuJoCo has no
  separate static/kinetic friction), elliptic cone, soft contact (``solref``/``solimp``),
  ``impratio`` and ``noslip_iterations`` against stick creep.
* excitation: F1 = ``params.excitation`` applied each step through ``qfrc_applied`` on the
  body's slide joints, evaluated at the middle of the step.

``n_robots`` independent copies can share one model (for throughput benchmarks): robot ``i``
has bodies ``body{i}`` / ``feet{i}``; the copies do not touch each other (contype/conaffinity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import Mode


def import_mujoco():
    """``import mujoco`` with a message that says how to get it (a dev extra)."""
    try:
        import mujoco  # noqa: PLC0415  (lazy on purpose)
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
    """Numerical settings of the MuJoCo twin (SI).

    timestep [s]: MuJoCo step. integrator: MuJoCo integrator name.
    mu: ground friction coefficient; None = ``params.mu_k``.
    foot_mass_ratio: feet mass as a fraction of m1 when ``params.foot_mass`` is 0.
    foot_radius [m]: radius of the contact sphere of the feet.
    cone, impratio, noslip_iterations, noslip_tolerance, iterations, tolerance: solver options.
    solref, solimp: contact softness (MuJoCo's (timeconst, dampratio) and impedance).
    settle [s]: time the model settles under gravity (no excitation) before t = 0.
    stick_velocity [m/s]: |feet vx| below this counts as STICK when classifying modes.
    """

    timestep: float = 1.0e-4
    integrator: str = "implicitfast"
    mu: float | None = None
    foot_mass_ratio: float = 0.01
    foot_radius: float = 0.01
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 20
    noslip_tolerance: float = 1.0e-10
    iterations: int = 100
    tolerance: float = 1.0e-10
    solref: tuple[float, float] = (0.001, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    settle: float = 0.3
    stick_velocity: float = 1.0e-3

    def foot_mass(self, params: Params) -> float:
        """Feet mass [kg] the MuJoCo model uses for ``params``."""
        return params.foot_mass if params.foot_mass > 0.0 else self.foot_mass_ratio * params.m1

    def friction(self, params: Params) -> float:
        """Ground friction coefficient [-] the MuJoCo model uses for ``params``."""
        return params.mu_k if self.mu is None else float(self.mu)

    def replace(self, **changes) -> "MujocoSettings":
        import dataclasses  # noqa: PLC0415
        return dataclasses.replace(self, **changes)


DEFAULT_SETTINGS = MujocoSettings()


def _f(value: float) -> str:
    return repr(float(value))


def build_mjcf(params: Params, settings: MujocoSettings = DEFAULT_SETTINGS, n_robots: int = 1) -> str:
    """MJCF text of ``n_robots`` copies of the mechanism of ``params`` (see the module doc)."""
    if n_robots < 1:
        raise ValueError(f"n_robots must be >= 1, got {n_robots!r}")
    geo = rest_geometry(params)
    mf = settings.foot_mass(params)
    mu = settings.friction(params)
    r = settings.foot_radius
    # Hinges A, B at the feet origin's height; D at height h above them.
    legs = []
    for i, (k, c, pre, l0) in enumerate(((params.k1, params.c1, geo.p1, geo.l10),
                                         (params.k2, params.c2, geo.p2, geo.l20)), 1):
        if k > 0.0:
            legs.append((i, k, c, l0 + pre / k, 0.0))
        else:
            legs.append((i, 0.0, c, l0, pre))   # constant force element carries the preload
    light = 1e-6 * params.m1  # inertia of translating bodies is irrelevant but must be > 0
    bodies, tendons, actuators = [], [], []
    for n in range(n_robots):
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
      <inertial pos="0 0 0" mass="{_f(params.m1)}" diaginertia="{_f(light)} {_f(light)} {_f(light)}"/>
      <geom type="box" size="0.05 0.03 0.02" contype="0" conaffinity="0" mass="0" rgba=".8 .3 .3 1"/>
      <site name="D{n}" pos="0 0 0" size="0.005"/>
    </body>""")
        for i, k, c, springlength, force in legs:
            hinge = "A" if i == 1 else "B"
            tendons.append(f"""
    <spatial name="leg{i}_{n}" stiffness="{_f(k)}" damping="{_f(c)}" springlength="{_f(springlength)}"
             width="0.003">
      <site site="{hinge}{n}"/>
      <site site="D{n}"/>
    </spatial>""")
            if force != 0.0:
                # Constant axial force (compression positive = lengthening the tendon).
                actuators.append(f"""
    <general name="preload{i}_{n}" tendon="leg{i}_{n}" gaintype="fixed" gainprm="0"
             biastype="affine" biasprm="{_f(force)} 0 0" ctrllimited="false"/>""")
    solref = " ".join(_f(v) for v in settings.solref)
    solimp = " ".join(_f(v) for v in settings.solimp)
    return f"""<mujoco model="vibro_ros_suspension">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(settings.timestep)}" gravity="0 0 {_f(-params.g)}"
          integrator="{settings.integrator}" cone="{settings.cone}" impratio="{_f(settings.impratio)}"
          noslip_iterations="{int(settings.noslip_iterations)}"
          noslip_tolerance="{_f(settings.noslip_tolerance)}"
          iterations="{int(settings.iterations)}" tolerance="{_f(settings.tolerance)}"/>
  <default>
    <geom solref="{solref}" solimp="{solimp}"/>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="1"
          friction="{_f(mu)} 0 0" condim="3"/>{''.join(bodies)}
  </worldbody>
  <tendon>{''.join(tendons)}
  </tendon>
  <actuator>{''.join(actuators)}
  </actuator>
</mujoco>
"""


@dataclass
class MujocoRobots:
    """A compiled MuJoCo model of ``n`` robots and its data, with index arrays to step it.

    Attributes: model, data (MjModel, MjData); n; settings; params; z0 (settled body height of
    each robot [m], the rest reference of ``y``); t (time since the settled rest state [s]).
    """

    params: Params
    settings: MujocoSettings
    n: int
    model: object
    data: object
    body_x: np.ndarray = field(default=None)   # qpos/dof addresses of each robot's joints
    body_z: np.ndarray = field(default=None)
    feet_x: np.ndarray = field(default=None)
    feet_z: np.ndarray = field(default=None)
    body_xd: np.ndarray = field(default=None)
    body_zd: np.ndarray = field(default=None)
    feet_xd: np.ndarray = field(default=None)
    feet_zd: np.ndarray = field(default=None)
    foot_geoms: np.ndarray = field(default=None)
    z0: np.ndarray = field(default=None)
    x0: np.ndarray = field(default=None)
    t: float = 0.0
    excitation: Excitation | None = None

    # ------------------------------------------------------------ quantities
    def y(self) -> np.ndarray:
        """Body height relative to the settled rest state, per robot [m]."""
        return self.data.qpos[self.body_z] - self.z0

    def x(self) -> np.ndarray:
        """Body forward position relative to the start, per robot [m]."""
        return self.data.qpos[self.body_x] - self.x0

    def feet_vx(self) -> np.ndarray:
        return self.data.qvel[self.feet_xd]

    def normal_forces(self) -> np.ndarray:
        """Ground normal force on each robot's feet [N] (0 without contact)."""
        d = self.data
        out = np.zeros(self.n)
        ncon = d.ncon
        if ncon:
            geoms = d.contact.geom[:ncon]
            addr = d.contact.efc_address[:ncon]
            force = d.efc_force[addr]
            lookup = self._geom_robot
            for g_pair, f in zip(geoms, force):
                for g in g_pair:
                    i = lookup.get(int(g))
                    if i is not None:
                        out[i] += f
        return out

    def modes(self, normal: np.ndarray | None = None) -> np.ndarray:
        """Contact mode of each robot (Mode codes): no normal force -> FLIGHT, |feet vx| below
        ``stick_velocity`` -> STICK, else the slip direction."""
        normal = self.normal_forces() if normal is None else normal
        v = self.feet_vx()
        out = np.where(v > 0.0, int(Mode.SLIP_FORWARD), int(Mode.SLIP_BACKWARD))
        out = np.where(np.abs(v) < self.settings.stick_velocity, int(Mode.STICK), out)
        return np.where(normal > 0.0, out, int(Mode.FLIGHT))

    # -------------------------------------------------------------- stepping
    def apply_excitation(self, t_mid: float, extra: tuple[float, float] = (0.0, 0.0)) -> None:
        ex = self.excitation or self.params.excitation
        fx, fy = ex.force(t_mid)
        self.data.qfrc_applied[self.body_xd] = fx + extra[0]
        self.data.qfrc_applied[self.body_zd] = fy + extra[1]

    def step(self, n_steps: int = 1, force: tuple[float, float] = (0.0, 0.0),
             excite: bool = True) -> None:
        """Advance ``n_steps`` MuJoCo steps with the excitation (if ``excite``) plus ``force``
        [N] on every body."""
        mujoco = import_mujoco()
        dt = self.model.opt.timestep
        for _ in range(n_steps):
            if excite:
                self.apply_excitation(self.t + 0.5 * dt, force)
            else:
                self.data.qfrc_applied[self.body_xd] = force[0]
                self.data.qfrc_applied[self.body_zd] = force[1]
            mujoco.mj_step(self.model, self.data)
            self.t += dt

    def settle(self, duration: float | None = None, rounds: int = 3) -> None:
        """Let the contact take the weight without excitation, then zero the velocities and
        start the clock: the rest state (springs at the rest geometry, feet on the plane)."""
        mujoco = import_mujoco()
        duration = self.settings.settle if duration is None else duration
        d, m = self.data, self.model
        steps = max(1, int(round(duration / rounds / m.opt.timestep)))
        for _ in range(rounds):
            self.step(steps, excite=False)
            # Body back at the rest geometry over the feet (the legs carry m1*g exactly).
            d.qpos[self.body_x] = d.qpos[self.feet_x]
            d.qpos[self.body_z] = d.qpos[self.feet_z]
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
        d.qfrc_applied[:] = 0.0
        d.time = 0.0
        self.t = 0.0
        self.z0 = d.qpos[self.body_z].copy()
        self.x0 = d.qpos[self.body_x].copy()
        mujoco.mj_forward(m, d)

    @property
    def _geom_robot(self) -> dict[int, int]:
        return {int(g): i for i, g in enumerate(self.foot_geoms)}

    def penetration(self) -> np.ndarray:
        """How deep each foot sphere sits in the plane [m] (soft contact)."""
        return -self.data.qpos[self.feet_z].copy()


def build_model(params: Params, settings: MujocoSettings = DEFAULT_SETTINGS, n_robots: int = 1,
                settle: bool = True) -> MujocoRobots:
    """Compile the MuJoCo twin of ``params`` (``n_robots`` copies) and, if ``settle``, bring it
    to the settled rest state at t = 0. ``robots.model`` / ``robots.data`` are the raw
    MjModel / MjData; ``robots.step(n)`` advances with the excitation applied."""
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_string(build_mjcf(params, settings, n_robots))
    data = mujoco.MjData(model)

    def addr(kind, names, dof):
        out = []
        for name in names:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            out.append(model.jnt_dofadr[j] if dof else model.jnt_qposadr[j])
        return np.array(out, dtype=int)

    robots = MujocoRobots(params=params, settings=settings, n=n_robots, model=model, data=data)
    for attr, suffix in (("body_x", "body{}_x"), ("body_z", "body{}_z"),
                         ("feet_x", "feet{}_x"), ("feet_z", "feet{}_z")):
        names = [suffix.format(i) for i in range(n_robots)]
        setattr(robots, attr, addr("q", names, False))
        setattr(robots, attr + "d", addr("v", names, True))
    robots.foot_geoms = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"foot{i}")
                                  for i in range(n_robots)], dtype=int)
    robots.z0 = data.qpos[robots.body_z].copy()
    robots.x0 = data.qpos[robots.body_x].copy()
    mujoco.mj_forward(model, data)
    if settle:
        robots.settle()
    return robots


@dataclass(frozen=True)
class MujocoRun:
    """Samples of one MuJoCo run of a single robot, every ``sample`` seconds (SI, paper axes).

    t, x, y (body, relative to the settled rest), feet_x, feet_vx, normal [N], mode (Mode codes,
    classified at every MuJoCo step and sampled), mode_share: fraction of MuJoCo steps in each
    mode after ``t0`` (STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT); penetration [m] at rest.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    feet_x: np.ndarray
    feet_vx: np.ndarray
    normal: np.ndarray
    mode: np.ndarray
    mode_share: tuple[float, float, float, float]
    penetration: float
    settings: MujocoSettings


def run_mujoco(params: Params, duration: float, settings: MujocoSettings = DEFAULT_SETTINGS,
               sample: float = 1.0e-3, t0: float = 0.0,
               force: tuple[float, float] = (0.0, 0.0), excite: bool = True) -> MujocoRun:
    """Simulate one robot for ``duration`` [s] from the settled rest state; sample every
    ``sample`` [s]; count the mode shares over MuJoCo steps after ``t0`` [s]. ``force``: a
    constant extra force on the body [N]; ``excite``: apply ``params.excitation``."""
    robots = build_model(params, settings, 1)
    dt = robots.model.opt.timestep
    per_sample = max(1, int(round(sample / dt)))
    n_samples = int(round(duration / (per_sample * dt)))
    cols = {k: np.empty(n_samples + 1) for k in ("t", "x", "y", "fx", "fv", "n", "m")}
    counts = np.zeros(4)
    penetration = float(robots.penetration()[0])

    def record(j):
        normal = robots.normal_forces()
        cols["t"][j] = robots.t
        cols["x"][j] = robots.x()[0]
        cols["y"][j] = robots.y()[0]
        cols["fx"][j] = robots.data.qpos[robots.feet_x[0]]
        cols["fv"][j] = robots.feet_vx()[0]
        cols["n"][j] = normal[0]
        cols["m"][j] = robots.modes(normal)[0]

    record(0)
    for j in range(1, n_samples + 1):
        for _ in range(per_sample):
            robots.step(1, force, excite)
            if robots.t > t0 + 0.5 * dt:
                counts[robots.modes()[0]] += 1
        record(j)
    share = tuple(float(c) for c in counts / max(counts.sum(), 1.0))
    return MujocoRun(cols["t"], cols["x"], cols["y"], cols["fx"], cols["fv"], cols["n"],
                     cols["m"].astype(int), share, penetration, settings)


def stick_creep(params: Params, settings: MujocoSettings = DEFAULT_SETTINGS, fraction: float = 0.5,
                duration: float = 2.0) -> float:
    """Creep velocity of the feet [m/s] under a constant horizontal push on the body of
    ``fraction`` of the holding limit mu*(m1 + m_f)*g, no excitation (ideal Coulomb: 0)."""
    mu = settings.friction(params)
    push = fraction * mu * (params.m1 + settings.foot_mass(params)) * params.g
    run = run_mujoco(params, duration, settings, sample=1e-3, force=(push, 0.0), excite=False)
    half = len(run.t) // 2   # after the body has taken its static offset
    return float((run.feet_x[-1] - run.feet_x[half]) / (run.t[-1] - run.t[half]))
