"""One sampled MuJoCo run of a single robot (:func:`run_mujoco` -> :class:`MujocoRun`), the
cross-check's measurement of the twin: positions every ``sample``, contact modes at every
MuJoCo step. Typical use::

    run = run_mujoco(params, duration=8.0)     # one robot, sampled every 1 ms
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from vibro_ros.crosscheck.mjcf import (DEFAULT_SETTINGS, FLIGHT, SLIP_BACKWARD, SLIP_FORWARD,
                                       STICK, MujocoSettings, import_mujoco)
from vibro_ros.crosscheck.mujoco_model import build_model
from vibro_ros.crosscheck.rotors import TwinRotors, zone_friction
from vibro_ros.model.motion_check import leg_stop_lengths
from vibro_ros.model.params import Params


@dataclass(frozen=True)
class MujocoRun:
    """Samples of one MuJoCo run of a single robot (SI, paper axes), every ``sample`` [s].

    t, x, y: body position relative to the settled rest; feet_x, feet_vx, normal [N];
    mode: Mode codes at the samples. Over the MuJoCo steps after ``t0``: mode_share (STICK,
    SLIP_FORWARD, SLIP_BACKWARD, FLIGHT fractions) and dropout_share (steps without normal
    force within ``flight_gap`` of the plane: micro-bounces, counted in their slip/stick mode).
    stop_share, floor_share: share of those steps with a leg past one of its end stops / with
    the body's bottom at or below the floor (y <= -body_clearance), the same tests as for
    vibro_ros's runs. penetration [m]: of the feet at rest; wall [s]: time the run took;
    steps: MuJoCo steps.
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
    stop_share: float
    floor_share: float
    penetration: float
    wall: float
    steps: int
    settings: MujocoSettings


def run_mujoco(params: Params, duration: float, settings: MujocoSettings = DEFAULT_SETTINGS,
               sample: float = 1.0e-3, t0: float = 0.0,
               external_force: tuple[float, float] = (0.0, 0.0),
               excite: bool = True, command=None, command_period: float = 1e-3) -> MujocoRun:
    """Simulate one robot for ``duration`` [s] from the settled rest state and sample it every
    ``sample`` [s] (a whole number of MuJoCo steps); count the modes at every MuJoCo step after
    ``t0`` [s]. ``external_force``: constant (fx, fy) on the body [N]; ``excite``: apply the
    built-in excitation ``params.excitation``; ``command``: an object whose ``force(t)`` [N]
    is added, held over each ``command_period`` [s] from its start as the Stepper holds it."""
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
    dropouts = stops = floors = 0
    floor = -params.body_clearance
    limits = leg_stop_lengths(params) if params.stop_stiffness > 0.0 else ()
    tendons = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"leg{i}_0") for i in (1, 2)]
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "foot0")
    held_key, held = None, (0.0, 0.0)
    penetration = float(robots.penetration()[0])
    qbx, qbz, qfx, qfz = (int(a[0]) for a in (robots.q_bx, robots.q_bz, robots.q_fx, robots.q_fz))
    vbx, vbz, vfx = (int(a[0]) for a in (robots.v_bx, robots.v_bz, robots.v_fx))
    x0, z0 = float(robots.x0[0]), float(robots.z0[0])
    ex = params.excitation
    ax, wx, px, ox = ex.x.amplitude, ex.x.omega, ex.x.phase, ex.x.offset
    ay, wy, py, oy = ex.y.amplitude, ex.y.omega, ex.y.phase, ex.y.offset
    fx0, fy0 = float(external_force[0]), float(external_force[1])
    v_stick, gap = settings.stick_velocity, settings.flight_gap
    pyramidal = robots.pyramidal
    qfrc, qpos, qvel, efc = d.qfrc_applied, d.qpos, d.qvel, d.efc_force
    gate = robots.gate
    rotors = TwinRotors(params)
    zones = bool(params.ground.zones)
    kinetic = settings.mu is None or settings.mu == params.mu_k
    geom_friction, gates = m.geom_friction, robots._gates

    def normal_now() -> float:
        # One robot: at most one contact of its foot sphere (the others are the body's bottom).
        n = d.ncon
        if n == 0:
            return 0.0
        geoms = d.contact.geom[:n]
        hits = np.flatnonzero((geoms[:, 0] == foot) | (geoms[:, 1] == foot))
        if not hits.size:
            return 0.0
        a = int(d.contact.efc_address[hits[0]])
        if a < 0:
            return 0.0
        return float(efc[a:a + 4].sum()) if pyramidal else float(efc[a])

    def beyond_stop() -> bool:
        return any(not lo <= d.ten_length[j] <= hi for j, (lo, hi) in zip(tendons, limits))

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
            if command is not None:
                key = int(step * dt / command_period + 1e-9)
                if key != held_key:
                    held_key, held = key, command.force(key * command_period)
                fx0, fy0 = float(external_force[0]) + held[0], float(external_force[1]) + held[1]
            if excite and rotors.active:
                rx, ry = rotors.step(dt)
                qfrc[vbx] = rx + fx0
                qfrc[vbz] = ry + fy0
            elif excite:
                qfrc[vbx] = ax * math.sin(wx * tm + px) + ox + fx0
                qfrc[vbz] = ay * math.sin(wy * tm + py) + oy + fy0
            else:
                qfrc[vbx] = fx0
                qfrc[vbz] = fy0
            if zones:   # the coefficient of the ground under the feet, at the step's start
                mu = zone_friction(params, qpos[qfx] - x0, kinetic)
                geom_friction[foot, 0] = mu
                gates.mu[0] = mu
            gate()
            mujoco.mj_step(m, d)
            step += 1
            if step * dt > t0 + 0.5 * dt:
                normal = normal_now()
                counts[classify(normal)] += 1
                if normal <= 0.0 and qpos[qfz] <= gap:
                    dropouts += 1
                stops += bool(limits) and beyond_stop()
                floors += qpos[qbz] - z0 <= floor
        record(j, step * dt)
    robots.t = step * dt
    total = max(counts.sum(), 1.0)
    return MujocoRun(cols["t"], cols["x"], cols["y"], cols["fx"], cols["fv"], cols["n"], mode_col,
                     tuple(float(c) for c in counts / total), dropouts / total, stops / total,
                     floors / total, penetration,
                     time.perf_counter() - start, step, settings)


__all__ = ["MujocoRun", "run_mujoco"]
