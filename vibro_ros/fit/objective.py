"""The fit's objective: the model run under the log's commands, compared with the log.

Each candidate parameter set is one lane: a :class:`~vibro_ros.model.Stepper` started at rest
at t = 0 (the log's start) and advanced over the whole log in one kernel call
(``Stepper.advance`` with the commanded force of every period), the body's motion then read at
the log's sample instants. Lanes run on a pool of threads, one per core: the compiled kernel
releases the GIL, so candidates (the finite-difference columns of a Jacobian, the starts of a
multi-start) run side by side on both cores. (:class:`~vibro_ros.model.BatchStepper` runs the
same kernel, but it holds one force per lane per call, so a log's time-varying commands and
its sample instants would cost a parallel call per sample.)

Residual: for each channel c the log holds (odometry's travel, height and rates; the tracked
pose's travel and height; the IMU's accelerations, their mean taken out for the sensor's
bias) and each of its samples in the fitted part, (model - measured) / sigma_c. The channel scales sigma_c are each
channel's residual RMS at the previous solution (feasible weighted least squares), so that
the weighted residual has unit variance per channel and no channel's units dominate.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from vibro_ros.exceptions import VibroError
from vibro_ros.fit.log import BIAS_FREE, MODEL_COLUMN, MotionLog
from vibro_ros.model import Params, Stepper

FAILED = 1.0e3   # weighted residual of a candidate the model cannot run (per sample)
# A candidate needing more RK4 sub-steps per period is not run (counted as failed): far
# from any robot the log came from, and it would take that many times a lane's time.
MAX_SUBSTEPS = 16


@dataclass(frozen=True)
class Motion:
    """The model's body motion at a log's sample instants (one lane).

    Attributes
    ----------
    values : dict of str to ndarray
        Per channel of the log (MODEL_COLUMN's names): the model's column at that channel's
        sample times (SI); NaN after a failure.
    error : str
        Why the run failed ('' if it did not).
    """

    values: dict
    error: str = ""

    def channel(self, name: str) -> np.ndarray:
        return self.values[name]

    def __getattr__(self, name: str) -> np.ndarray:
        values = self.__dict__.get("values", {})
        if name in values:
            return values[name]
        raise AttributeError(name)


def _run(params: Params, log: MotionLog, period: float, n: int):
    """The Stepper's record over n periods under the log's wrench and rotor commands."""
    st = Stepper(params, period)
    if st.substeps > MAX_SUBSTEPS:
        raise _TooStiff(f"needs {st.substeps} sub-steps per period (more than {MAX_SUBSTEPS}): "
                        "too stiff a candidate")
    forces = log.commands.forces(period, n)
    schedule = log.commands.rotor_schedule(period, n)
    if len(schedule) == 1:
        return st.advance(n, forces)
    parts, outcome = [], None
    for j, (k0, speeds) in enumerate(schedule):
        k1 = schedule[j + 1][0] if j + 1 < len(schedule) else n
        if speeds is not None:
            st.set_rotor_speed(speeds if len(speeds) > 1 else speeds[0])
        chunk = st.advance(k1 - k0, forces[k0:k1])
        parts.append(chunk.data)
        outcome = chunk.outcome
        if not outcome.ok:
            break
    from vibro_ros.model.stepper import Chunk
    return Chunk(np.concatenate(parts) if parts else np.zeros((0, 0)), outcome)


class _TooStiff(VibroError):
    pass


def simulate(params: Params, log: MotionLog, period: float, t_end: float | None = None) -> Motion:
    """Run ``params`` from rest under the log's commands and sample it at the log's instants.

    Parameters
    ----------
    params : Params
        The candidate.
    log : MotionLog
        The log (its channels' sample times and its commands).
    period : float
        Physics period [s].
    t_end : float, optional
        Simulate up to this time [s] only (default: the log's last sample); later samples NaN.

    Returns
    -------
    Motion
        The samples (linear interpolation between period ends, exact where a sample falls on one).
    """
    t_end = log.duration if t_end is None else t_end
    n = int(math.ceil(t_end / period - 1e-9))
    channels = log.channels()
    try:
        chunk = _run(params, log, period, n)
    except VibroError as exc:
        return Motion({c: np.full(len(s.t), np.nan) for c, s in channels.items()},
                      exc.args[0] if isinstance(exc, _TooStiff) else f"{type(exc).__name__}: {exc}")
    tt = np.concatenate(([0.0], chunk["t"]))
    values = {}
    error = "" if chunk.outcome.ok else chunk.outcome.message
    for c, s in channels.items():
        col = MODEL_COLUMN[c]
        # At t = 0 the model is at rest: zero offsets and rates; the IMU reads no acceleration.
        # a sample a rounding error after the last period's end (t_end / period a hair above
        # a whole number) is that end's value
        at = np.where((s.t > tt[-1]) & (s.t <= tt[-1] + 1e-6 * period), tt[-1], s.t)
        values[c] = np.interp(at, tt, np.concatenate(([0.0], chunk[col])), right=np.nan)
        if not error and not np.all(np.isfinite(values[c][s.t <= t_end])):
            error = "the model's state is not finite"
    return Motion(values, error)


class Lanes:
    """Runs candidates side by side on ``jobs`` threads (the kernel releases the GIL).

    Parameters
    ----------
    log : MotionLog
        The log.
    period : float
        Physics period [s].
    jobs : int
        Threads (1: in the calling thread).
    t_end : float, optional
        Simulated time [s] (default the whole log).
    """

    def __init__(self, log: MotionLog, period: float, jobs: int = 2, t_end: float | None = None) -> None:
        self.log, self.period, self.jobs, self.t_end = log, period, max(1, int(jobs)), t_end
        self.runs = 0                       # lanes simulated so far
        self._pool = ThreadPoolExecutor(self.jobs) if self.jobs > 1 else None

    def __call__(self, candidates: Sequence[Params]) -> list[Motion]:
        self.runs += len(candidates)
        if self._pool is None or len(candidates) == 1:
            return [simulate(p, self.log, self.period, self.t_end) for p in candidates]
        return list(self._pool.map(lambda p: simulate(p, self.log, self.period, self.t_end), candidates))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


@dataclass(frozen=True)
class Residual:
    """How a motion is compared with the log: every channel's samples up to ``until``.

    Attributes
    ----------
    until : float
        The fitted part ends here [s].
    sigma : dict of str to float
        Channel scales (residual RMS of the previous solution; units of the channel).
    """

    until: float
    sigma: dict

    def masks(self, log: MotionLog) -> dict:
        return {c: s.t <= self.until + 1e-12 for c, s in log.channels().items()}

    def sizes(self, log: MotionLog) -> list[int]:
        """Samples per channel (the residual's blocks, in order)."""
        return [int(m.sum()) for m in self.masks(log).values()]

    def raw(self, log: MotionLog, motion: Motion) -> dict:
        """Unweighted residual per channel (model - measured) on the fitted part; a bias-free
        channel's mean taken out."""
        out = {}
        for c, m in self.masks(log).items():
            r = motion.channel(c)[m] - log.channels()[c].v[m]
            if c in BIAS_FREE and len(r) and np.all(np.isfinite(r)):
                r = r - r.mean()
            out[c] = r
        return out

    def __call__(self, log: MotionLog, motion: Motion) -> np.ndarray:
        """Weighted residual, the channels' blocks one after another; FAILED where the run failed."""
        parts = [r / self.sigma[c] for c, r in self.raw(log, motion).items()]
        return np.concatenate([np.where(np.isfinite(r), r, FAILED) for r in parts])


def initial_sigma(log: MotionLog, until: float) -> dict:
    """Starting channel scales: each channel's spread over the fitted part (travel detrended),
    floored so that a flat channel cannot divide by zero."""
    out = {}
    for c, s in log.channels().items():
        m = s.t <= until + 1e-12
        v, t = s.v[m], s.t[m]
        if c in ("x", "pose_x") and len(v) > 2:
            v = v - np.polyval(np.polyfit(t, v, 1), t)
        out[c] = max(float(np.std(v)), 1e-6)
    return out


def rms_sigma(raw: dict, floor: dict) -> dict:
    """Channel scales from a solution's unweighted residual (RMS), floored at 1e-6 of the
    starting scale so that a noise-free log keeps finite weights."""
    return {c: max(float(np.sqrt(np.mean(r ** 2))), 1e-6 * floor[c]) for c, r in raw.items()}
