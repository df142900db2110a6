"""Synthetic logs for tests, the bench and the docs: the model itself (or the MuJoCo twin) run
from rest and sampled like the sim's sensors.

* :func:`sensor_log`: what a real robot has, the tracked pose and the IMU, made by the sim's
  own sensor models (:mod:`vibro_ros.sensors.devices`: the pose tracker's white noise, the
  IMU's white noise, bias instability, random walk, constant bias and quantization), seeded;
* :func:`model_log`: the sim's odometry (its ground truth) with white Gaussian noise of
  ``noise.position`` [m] on x and y and ``noise.velocity`` [m/s] on vx and vy added here
  (odometry has no sensor model: it is the truth), seeded.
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


def sensor_log(params: Params, duration: float, *, seed: int = 0, period: float = 1e-3,
               sensors=None, commands: Commands | None = None, source: str = "") -> MotionLog:
    """A log of the robot's own sensors: the tracked pose at its rate and the IMU at its rate
    (``sensors``: a SensorParams, default the sim's defaults with the tracked pose on), from
    the model's run; no odometry. Sample k of a sensor is taken at period ceil(k*physics_rate/rate)."""
    from vibro_ros.exceptions import SimulationError
    from vibro_ros.fit.log import Series
    from vibro_ros.model import Stepper
    from vibro_ros.model.geometry import gravity_components, rest_geometry
    from vibro_ros.sensors.devices import Imu, PoseTracker
    from vibro_ros.sensors.params import DEFAULT_SENSORS
    sensors = sensors or DEFAULT_SENSORS
    n = int(round(duration / period))
    st = Stepper(params, period)
    chunk = st.advance(n, (commands or Commands()).forces(period, n))
    if len(chunk) < n:
        raise SimulationError(f"the synthetic log's run failed: {chunk.outcome.message}")

    def at(rate: float) -> np.ndarray:
        k = np.arange(1, int(duration * rate + 1e-9) + 1)
        return np.ceil(k * (1.0 / period) / rate - 1e-9).astype(int) - 1   # record rows

    pose_rows, imu_rows = at(sensors.tracked_pose.rate), at(sensors.imu.rate)
    tracker = PoseTracker(sensors.tracked_pose, seed, rest_geometry(params).h)
    pose = np.array([tracker.sample(_Row(chunk["x"][i], chunk["y"][i]))[:3] for i in pose_rows])
    imu = Imu(sensors.imu, seed, gravity_components(params))
    force, _rate = imu.sample_many(chunk["ax"][imu_rows], chunk["ay"][imu_rows])
    forward, normal = gravity_components(params)
    h = rest_geometry(params).h
    extra = {"pose_x": Series(chunk["t"][pose_rows], pose[:, 0]),
             "pose_y": Series(chunk["t"][pose_rows], pose[:, 2] - h),
             "imu_ax": Series(chunk["t"][imu_rows], force[:, 0] + forward),
             "imu_ay": Series(chunk["t"][imu_rows], force[:, 2] - normal)}
    z = np.zeros(0)
    return MotionLog(z, z, z, z, z, commands or Commands(), extra=extra,
                     source=source or f"synthetic: the model's tracked pose and IMU, {duration:g} s",
                     notes=(f"sensor noise: the sim's sensor models (tracked pose "
                            f"{sensors.tracked_pose.position_noise:g} m at {sensors.tracked_pose.rate:g} Hz; "
                            f"IMU at {sensors.imu.rate:g} Hz with its white noise, bias and "
                            f"quantization), seed {seed}",))


class _Row:
    """The two State fields a pose tracker reads (x, y [m])."""

    __slots__ = ("x", "y")

    def __init__(self, x: float, y: float) -> None:
        self.x, self.y = float(x), float(y)
