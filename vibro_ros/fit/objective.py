"""The fit's objective: the model run under the log's commands, compared with the log.

Each candidate parameter set is one lane: a :class:`~vibro_ros.model.Stepper` started at rest
at t = 0 (the log's start) and advanced over the whole log in one kernel call
(``Stepper.advance`` with the commanded force of every period), the body's motion then read at
the log's sample instants. Lanes run on a pool of threads, one per core: the compiled kernel
releases the GIL, so candidates (the finite-difference columns of a Jacobian, the starts of a
multi-start) run side by side on both cores. (:class:`~vibro_ros.model.BatchStepper` runs the
same kernel, but it holds one force per lane per call, so a log's time-varying commands and
its sample instants would cost a parallel call per sample.)

Residual: for each channel c of ``x, y, vx, vy`` (travel, height, their rates) and each sample
in the fitted part, (model - measured) / sigma_c. The channel scales sigma_c are each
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
from vibro_ros.fit.log import CHANNELS, MotionLog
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
    x, y, vx, vy : ndarray, shape (n,)
        Travel, height offset [m], rates [m/s] at the samples; NaN after a failure.
    error : str
        Why the run failed ('' if it did not).
    """

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    error: str = ""

    def channel(self, name: str) -> np.ndarray:
        return getattr(self, name)


def simulate(params: Params, log: MotionLog, period: float, t_end: float | None = None) -> Motion:
    """Run ``params`` from rest under the log's commands and sample it at the log's instants.

    Parameters
    ----------
    params : Params
        The candidate.
    log : MotionLog
        The log (its sample times and commands).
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
    nan = np.full(len(log), np.nan)
    try:
        st = Stepper(params, period)
        if st.substeps > MAX_SUBSTEPS:
            return Motion(nan, nan, nan, nan, f"needs {st.substeps} sub-steps per period "
                          f"(more than {MAX_SUBSTEPS}): too stiff a candidate")
        chunk = st.advance(n, log.commands.forces(period, n))
    except VibroError as exc:
        return Motion(nan, nan, nan, nan, f"{type(exc).__name__}: {exc}")
    tt = np.concatenate(([0.0], chunk["t"]))
    cols = {}
    for name in CHANNELS:
        col = np.concatenate(([0.0], chunk[name]))
        cols[name] = np.interp(log.t, tt, col, right=np.nan)
    error = "" if chunk.outcome.ok else chunk.outcome.message
    if not np.all(np.isfinite(np.concatenate([cols[c][log.t <= t_end] for c in CHANNELS]))) and not error:
        error = "the model's state is not finite"
    return Motion(cols["x"], cols["y"], cols["vx"], cols["vy"], error)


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
    """How a motion is compared with the log on a set of samples.

    Attributes
    ----------
    mask : ndarray of bool, shape (n,)
        The samples compared (the fitted part).
    sigma : dict of str to float
        Channel scales [m or m/s] (residual RMS of the previous solution).
    """

    mask: np.ndarray
    sigma: dict

    def __call__(self, log: MotionLog, motion: Motion) -> np.ndarray:
        """Weighted residual, shape (len(CHANNELS) * mask.sum(),); FAILED where the run failed."""
        parts = []
        for c in CHANNELS:
            r = (motion.channel(c)[self.mask] - log.channel(c)[self.mask]) / self.sigma[c]
            parts.append(np.where(np.isfinite(r), r, FAILED))
        return np.concatenate(parts)

    def raw(self, log: MotionLog, motion: Motion) -> dict:
        """Unweighted residual per channel (model - measured) on the mask [m, m/s]."""
        return {c: motion.channel(c)[self.mask] - log.channel(c)[self.mask] for c in CHANNELS}


def initial_sigma(log: MotionLog, mask: np.ndarray) -> dict:
    """Starting channel scales: each channel's spread over the fitted part (travel detrended),
    floored so that a flat channel cannot divide by zero."""
    out = {}
    t = log.t[mask]
    for c in CHANNELS:
        v = log.channel(c)[mask]
        if c == "x" and len(v) > 2:
            v = v - np.polyval(np.polyfit(t, v, 1), t)
        out[c] = max(float(np.std(v)), 1e-6)
    return out


def rms_sigma(raw: dict, floor: dict) -> dict:
    """Channel scales from a solution's unweighted residual (RMS), floored at 1e-6 of the
    starting scale so that a noise-free log keeps finite weights."""
    return {c: max(float(np.sqrt(np.mean(r ** 2))), 1e-6 * floor[c]) for c, r in raw.items()}
