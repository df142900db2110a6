"""Measurements of the MuJoCo twin itself rather than of the robot: its stick creep (a rigid
block and the whole mechanism under a sub-threshold push) and its stepping throughput."""

from __future__ import annotations

import time
from typing import Sequence

from vibro_ros.crosscheck.mjcf import (DEFAULT_SETTINGS, MujocoSettings, import_mujoco,
                                       option_xml, softness_xml, xml_float)
from vibro_ros.crosscheck.mujoco_model import build_model
from vibro_ros.crosscheck.mujoco_run import run_mujoco
from vibro_ros.model.params import Params

# ------------------------------------------------------------------ stick creep
def block_creep(settings: MujocoSettings = DEFAULT_SETTINGS, mass: float = 30.3, mu: float = 0.5,
                g: float = 9.81, fraction: float = 0.5, duration: float = 1.0) -> float:
    """Stick creep of MuJoCo's friction with ``settings`` [m/s]: a rigid block of ``mass``
    [kg] on the same contact sphere, pushed sideways with ``fraction`` of mu*m*g (ideal Coulomb
    friction: 0). Measured over the second half of ``duration`` [s]."""
    mujoco = import_mujoco()
    r = settings.foot_radius
    soft = softness_xml(settings)
    xml = f"""<mujoco>
  {option_xml(settings, g)}
  <worldbody>
    <geom type="plane" size="0 0 1" friction="{xml_float(mu)} 0 0" condim="3" {soft}/>
    <body pos="0 0 {xml_float(r)}">
      <joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{xml_float(mass)}" diaginertia="1e-5 1e-5 1e-5"/>
      <geom type="sphere" size="{xml_float(r)}" friction="{xml_float(mu)} 0 0" condim="3" {soft}/>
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
    run = run_mujoco(params, duration, settings, external_force=(push, 0.0), excite=False)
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


__all__ = ["block_creep", "mechanism_creep", "throughput"]
