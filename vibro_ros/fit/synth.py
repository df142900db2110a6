"""Synthetic logs for tests, the bench and the docs: the model itself (or the MuJoCo twin) run
from rest and sampled like the sim's odometry, with measurement noise added.

The sensors issue's sensor noise is not in the model yet, so the noise is added here: white
Gaussian noise of ``noise.position`` [m] on x and y and ``noise.velocity`` [m/s] on vx and vy,
from a seeded generator (the same seed gives the same log).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from vibro_ros.fit.log import Commands, MotionLog
from vibro_ros.fit.objective import simulate
from vibro_ros.model import Params


@dataclass(frozen=True)
class Noise:
    """Measurement noise (standard deviations): position [m], velocity [m/s]."""

    position: float = 5e-4
    velocity: float = 5e-3


NO_NOISE = Noise(0.0, 0.0)


def noisy(log: MotionLog, noise: Noise, seed: int) -> MotionLog:
    """``log`` with white Gaussian measurement noise added (seeded)."""
    rng = np.random.default_rng(seed)
    n = len(log)
    return replace(log, x=log.x + noise.position * rng.standard_normal(n),
                   y=log.y + noise.position * rng.standard_normal(n),
                   vx=log.vx + noise.velocity * rng.standard_normal(n),
                   vy=log.vy + noise.velocity * rng.standard_normal(n),
                   notes=log.notes + (f"measurement noise added: {noise.position:g} m on x, y; "
                                      f"{noise.velocity:g} m/s on vx, vy (seed {seed})",))


def model_log(params: Params, duration: float, *, rate: float = 100.0, period: float = 1e-3,
              noise: Noise = Noise(), seed: int = 0, commands: Commands | None = None,
              source: str = "") -> MotionLog:
    """A log made by the model: ``params`` from rest, sampled at ``rate`` [Hz] for ``duration`` [s].

    Raises
    ------
    vibro_ros.exceptions.SimulationError
        If the model cannot run the whole log.
    """
    from vibro_ros.exceptions import SimulationError
    n = int(round(duration * rate))
    t = np.arange(1, n + 1) / rate
    shell = MotionLog(t, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                      commands or Commands())
    m = simulate(params, shell, period)
    if m.error:
        raise SimulationError(f"the synthetic log's run failed: {m.error}")
    log = replace(shell, x=m.x, y=m.y, vx=m.vx, vy=m.vy,
                  source=source or f"synthetic: the model, {duration:g} s at {rate:g} Hz")
    return noisy(log, noise, seed) if noise.position or noise.velocity else log


def mujoco_log(params: Params, duration: float, *, rate: float = 100.0, noise: Noise = Noise(),
               seed: int = 0) -> MotionLog:
    """A log made by the MuJoCo twin (:mod:`vibro_ros.crosscheck`), an engine that is not the
    model: sampled every 1 ms, velocities by central differences of the positions, then
    taken at ``rate`` [Hz]. Needs ``mujoco`` (a dev extra)."""
    from vibro_ros.crosscheck.mujoco_run import run_mujoco
    run = run_mujoco(params, duration + 0.002, sample=1e-3)
    t, x, y = run.t, run.x, run.y
    vx, vy = np.gradient(x, t), np.gradient(y, t)
    step = int(round(1.0 / (rate * 1e-3)))
    idx = np.arange(step, int(round(duration * 1e3)) + 1, step)
    log = MotionLog(t[idx], x[idx], y[idx], vx[idx], vy[idx], Commands(),
                    source=f"synthetic: the MuJoCo twin, {duration:g} s at {rate:g} Hz",
                    notes=("velocities: central differences of MuJoCo's 1 ms positions",))
    return noisy(log, noise, seed) if noise.position or noise.velocity else log
