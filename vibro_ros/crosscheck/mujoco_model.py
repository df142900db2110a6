"""The compiled MuJoCo twin of one or several robots (:class:`MujocoRobots`) and its builder
(:func:`build_model`); the MJCF text comes from :mod:`.mjcf`. Typical use::

    robots = build_model(params)               # compiled and settled at the rest state, t = 0
    robots.step(5000)                          # 1 s at the default 0.2 ms step
    robots.x(), robots.y(), robots.modes()     # per robot: body position, contact mode
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from vibro_ros.crosscheck.mjcf import (DEFAULT_SETTINGS, FLIGHT, SLIP_BACKWARD, SLIP_FORWARD,
                                       STICK, MujocoSettings, as_list, build_mjcf,
                                       excitation_row, import_mujoco, mujoco_available)
from vibro_ros.crosscheck.gates import Gates
from vibro_ros.crosscheck.rotors import TwinRotors
from vibro_ros.model.params import Excitation, Params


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
        self.pyramidal = model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._ex = np.array([excitation_row(p.excitation) for p in params]).T
        self._rotors = [TwinRotors(p) for p in params]
        self._spun = [k for k, r in enumerate(self._rotors) if r.active]
        self._gates = Gates(model, params, settings, (self.q_bx, self.q_bz, self.q_fx, self.q_fz,
                                                      self.v_bx, self.v_bz, self.v_fx, self.v_fz))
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
            if self.pyramidal:   # normal = sum of the pyramid's edge forces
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
    def gate(self) -> None:
        """Switch each robot's end stops and floor on or off for the next MuJoCo step from the
        state now (actuator control 1 for a leg past a stop, a body below the floor), with the
        model's plastic impact where one switches on, and set the floor's friction bound: mu
        times the floor's normal force now. Called before every ``mj_step`` (the contacts'
        own collision test happens once per step, too). See :mod:`.gates`."""
        self._gates.apply(self.model, self.data)

    def excitation_forces(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Built-in excitation (F1x, F1y) of every robot at time ``t`` [s] [N]."""
        e = self._ex
        fx = e[0] * np.sin(e[1] * t + e[2]) + e[3]
        fy = e[4] * np.sin(e[5] * t + e[6]) + e[7]
        return fx, fy

    def set_excitation(self, excitation: Excitation, robot: int | None = None) -> None:
        """Replace the built-in generator of one robot (or all)."""
        row = excitation_row(excitation)
        cols = slice(None) if robot is None else robot
        self._ex[:, cols] = np.array(row)[:, None] if robot is None else np.array(row)

    def step(self, n_steps: int = 1, external_force: tuple[float, float] = (0.0, 0.0),
             excite: bool = True) -> None:
        """Advance ``n_steps`` MuJoCo steps with the built-in excitation (if ``excite``) plus
        the constant ``external_force`` (fx, fy) [N] on every body."""
        mujoco = import_mujoco()
        m, d = self.model, self.data
        dt = m.opt.timestep
        fx0, fy0 = float(external_force[0]), float(external_force[1])
        for _ in range(n_steps):
            self.gate()
            if excite:
                fx, fy = self.excitation_forces(self.t + 0.5 * dt)
                for k in self._spun:   # unbalanced rotors instead of the generator
                    fx[k], fy[k] = self._rotors[k].step(dt)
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
        for r in self._rotors:
            r.reset()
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
    plist = as_list(params, n_robots)
    model = mujoco.MjModel.from_xml_string(build_mjcf(plist, settings))
    data = mujoco.MjData(model)
    robots = MujocoRobots(plist, settings, model, data)
    if settle:
        robots.settle()
    return robots


__all__ = ["MujocoRobots", "build_model", "DEFAULT_SETTINGS", "mujoco_available"]
