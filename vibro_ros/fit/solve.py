"""The fit: weighted least squares of the whole fitted part, multi-start, then the statistics.

Method (the reasons are in docs/fitting.md):

1. Simulation error, not one-step prediction: every candidate runs from rest at t = 0 over the
   whole fitted part (:mod:`.objective`). Odometry measures the body only; the feet's position
   and velocity and the legs' deflection are hidden, and a restart from the measured body state
   with guessed feet leaves a transient that does not die out within seconds (measured in
   docs/fitting.md), which would bias every estimate. The forced gait is phase-locked to the
   excitation, so the residual stays a smooth function of the parameters over a long horizon.
2. ``scipy.optimize.least_squares`` (trust-region reflective, bounds from the parameters'
   ranges) with a finite-difference Jacobian whose columns are lanes run side by side.
3. Multi-start: the scenario's values and ``starts - 1`` random points around them; the best
   is kept. The starts run here one after another (their lanes on both cores) or as tasks on
   a Dask scheduler.
4. Two reweighting rounds: each channel's scale becomes its residual RMS at the optimum;
   then a polish with the two-sided Jacobian (:meth:`Problem.jac`, ``robust``), which does
   not stall beside a cliff of the cost.
5. Statistics at the optimum (:mod:`.stats`): intervals, correlation, identifiability; the
   parameters the log cannot identify are put back to the scenario's value and the others
   refitted.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from vibro_ros.exceptions import ConfigError, VibroError
from vibro_ros.fit.log import MotionLog
from vibro_ros.fit.names import FreeParameter, candidate, theta_of, transform
from vibro_ros.fit.objective import Lanes, Residual, initial_sigma, rms_sigma
from vibro_ros.model import Params

FD_STEP = 1e-4          # finite-difference step in the optimizer's coordinates (relative for logs)
# One-sided differences of a column further apart than this (relative to the larger) mean a
# probe crossed a cliff of the cost (Problem.jac); smooth columns agree to about 1 % here.
CLIFF = 0.1
START_SPREAD = math.log(1.5)   # random starts: within a factor 1.5 of the scenario's value
SCREEN_PER_START = 8    # random points screened per extra start
FIRST_HORIZON = 4.0     # [s] the starts are fitted on the log's first seconds, then doubled
MIN_PERIODS = 4         # the fitted part must span this many excitation periods
MIN_SAMPLES_PER_PARAMETER = 20
# Convergence: a step below 1e-6 of the coordinates (relative, for logarithms: far inside any
# interval a log of seconds gives) or a cost change below 1e-8 of the cost.
XTOL, FTOL = 1e-6, 1e-8


@dataclass
class StartResult:
    """One start's outcome: start and end point (optimizer coordinates), cost, status."""

    theta0: np.ndarray
    theta: np.ndarray
    cost: float
    status: int
    message: str
    nfev: int

    @property
    def converged(self) -> bool:
        return self.status > 0 and math.isfinite(self.cost)


class Problem:
    """A fit's objective in the optimizer's coordinates, with the Jacobian's columns as lanes.

    Parameters
    ----------
    log : MotionLog
        The log.
    base : Params
        The scenario (the values of everything not fitted).
    free : sequence of FreeParameter
        The fitted parameters.
    residual : Residual
        Samples compared and channel scales.
    lanes : Lanes
        Runs candidates (simulating up to the end of the fitted part).
    progress : callable, optional
        ``progress(text)`` after each evaluation.
    """

    def __init__(self, log: MotionLog, base: Params, free: Sequence[FreeParameter],
                 residual: Residual, lanes: Lanes, progress: Callable[[str], None] | None = None) -> None:
        self.log, self.base, self.free, self.residual, self.lanes = log, base, list(free), residual, lanes
        self.progress = progress
        self._cache: dict[bytes, np.ndarray] = {}
        self.best = math.inf

    def _params(self, theta: np.ndarray) -> Params | None:
        try:
            return candidate(self.base, self.free, theta)
        except VibroError:
            return None

    def evaluate(self, thetas: Sequence[np.ndarray]) -> list[np.ndarray]:
        """Weighted residuals of many points at once (cached)."""
        keys = [np.asarray(th, dtype=float).tobytes() for th in thetas]
        todo = [(k, th) for k, th in zip(keys, thetas) if k not in self._cache]
        fresh = {k: th for k, th in todo}
        runnable = [(k, p) for k, p in ((k, self._params(th)) for k, th in fresh.items()) if p is not None]
        motions = self.lanes([p for _, p in runnable]) if runnable else []
        n = sum(self.residual.sizes(self.log))
        for k in fresh:
            self._cache[k] = np.full(n, 1e3)
        for (k, _), m in zip(runnable, motions):
            self._cache[k] = self.residual(self.log, m)
        out = [self._cache[k] for k in keys]
        for r in out:
            self.best = min(self.best, 0.5 * float(r @ r))
        if self.progress:
            self.progress(f"{self.lanes.runs} runs, best cost {self.best:.6g}")
        if len(self._cache) > 512:
            self._cache.clear()
        return out

    def fun(self, theta: np.ndarray) -> np.ndarray:
        return self.evaluate([theta])[0]

    def steps(self, theta: np.ndarray, bounds: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Finite-difference steps: forward, backward where the forward point leaves the bounds."""
        h = FD_STEP * np.maximum(1.0, np.abs(theta) * np.array([0.0 if f.log else 1.0 for f in self.free]))
        h = np.where(theta + h > bounds[1], -h, h)
        return h

    def jac(self, theta: np.ndarray, bounds, robust: bool = False) -> np.ndarray:
        """Forward-difference Jacobian; all columns (and the centre) in one call of the lanes.

        ``robust``: each column checked from the other side too (twice the lanes). Where the
        two one-sided differences agree (within CLIFF of the larger) the forward one, as the
        optimizer's own; where they do not, a probe crossed a cliff of the cost (a
        stick-slip event that appears or vanishes, shifting all later motion) and the side
        that did not (the smaller) is taken.
        A forward difference across such a cliff gives a column tens of times too large: the
        optimizer then stalls beside the cliff, away from the minimum, and the intervals
        shrink in that direction (docs/fitting.md, "Intervals")."""
        h = self.steps(theta, bounds)
        eye = np.eye(len(theta))
        if not robust:
            r = self.evaluate([theta] + [theta + h[j] * eye[j] for j in range(len(theta))])
            return np.column_stack([(r[j + 1] - r[0]) / h[j] for j in range(len(theta))])
        lo, hi = bounds
        back = [theta - h[j] * eye[j] for j in range(len(theta))]
        inside = [bool(lo[j] <= b[j] <= hi[j]) for j, b in enumerate(back)]
        r = self.evaluate([theta] + [theta + h[j] * eye[j] for j in range(len(theta))]
                          + [b for b, ok in zip(back, inside) if ok])
        p, k, cols = len(theta), 0, []
        for j in range(p):
            fwd = (r[1 + j] - r[0]) / h[j]
            if not inside[j]:
                cols.append(fwd)
                continue
            bwd = (r[0] - r[1 + p + k]) / h[j]
            k += 1
            nf, nb = np.linalg.norm(fwd), np.linalg.norm(bwd)
            if np.linalg.norm(fwd - bwd) <= CLIFF * max(nf, nb):
                cols.append(fwd)
            else:
                cols.append(fwd if nf <= nb else bwd)
        return np.column_stack(cols)


def bounds_of(free: Sequence[FreeParameter]) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = zip(*(f.theta_bounds() for f in free))
    return np.array(lo), np.array(hi)


def start_points(base: Params, free: Sequence[FreeParameter], starts: int, seed: int) -> list[np.ndarray]:
    """The scenario's point and ``starts - 1`` random ones around it (a factor 1.5 for
    logarithmic coordinates, 10 % of the value or of the range otherwise), inside the bounds."""
    theta0 = theta_of(base, free)
    lo, hi = bounds_of(free)
    rng = np.random.default_rng(seed)
    out = [theta0]
    for _ in range(max(0, starts - 1)):
        th = theta0.copy()
        for j, f in enumerate(free):
            if f.log:
                th[j] += rng.uniform(-START_SPREAD, START_SPREAD)
            else:
                span = (f.high - f.low) if math.isfinite(f.high - f.low) else max(abs(theta0[j]), 1.0)
                th[j] += rng.uniform(-0.1, 0.1) * min(span, max(abs(theta0[j]), 1e-3) if theta0[j] else span)
        out.append(np.clip(th, lo, hi))
    return out


def screened_starts(problem: Problem, base: Params, free: Sequence[FreeParameter], starts: int,
                    seed: int) -> list[np.ndarray]:
    """The scenario's point and the ``starts - 1`` best of SCREEN_PER_START * (starts - 1)
    random points (:func:`start_points`), all evaluated at once: stick-slip thresholds (mu_s)
    give the cost several basins a few hundredths apart, so a start is worth its run only
    where the cost is already low."""
    if starts <= 1:
        return [theta_of(base, free)]
    pool = start_points(base, free, 1 + SCREEN_PER_START * (starts - 1), seed)
    costs = [float(r @ r) for r in problem.evaluate(pool[1:])]
    best = np.argsort(costs)[:starts - 1]
    return [pool[0]] + [pool[1 + int(k)] for k in best]


def run_start(problem: Problem, theta0: np.ndarray, max_nfev: int = 60,
              robust: bool = False) -> StartResult:
    """One least-squares run from ``theta0`` (``robust``: the two-sided Jacobian, Problem.jac)."""
    from scipy.optimize import least_squares
    bounds = bounds_of(problem.free)
    theta0 = np.clip(theta0, *bounds)
    res = least_squares(problem.fun, theta0, jac=lambda th: problem.jac(th, bounds, robust),
                        bounds=bounds,
                        method="trf", x_scale=1.0, xtol=XTOL, ftol=FTOL, gtol=1e-10,
                        max_nfev=max_nfev)
    return StartResult(theta0, res.x, float(res.cost), int(res.status), str(res.message), int(res.nfev))


def remote_start(log: MotionLog, base: Params, free, residual: Residual, period: float,
                 t_end: float, theta0: np.ndarray, jobs: int = 1, max_nfev: int = 60) -> StartResult:
    """One start as a Dask task (its own lanes on the worker)."""
    lanes = Lanes(log, period, jobs, t_end)
    try:
        return run_start(Problem(log, base, free, residual, lanes), theta0, max_nfev)
    finally:
        lanes.close()


def check_log(log: MotionLog, base: Params, free: Sequence[FreeParameter], t_split: float) -> float:
    """``t_split`` [s], the end of the fitted part; ConfigError if the log is too short to
    fit ``free`` or has no channel that measures the travel."""
    if log.travel() is None:
        raise ConfigError(f"{log.source}: no measured travel (odometry or a tracked pose): the "
                          "fit needs one of them")
    count = sum(int((s.t <= t_split + 1e-12).sum()) for s in log.channels().values())
    omega = max(base.excitation.x.omega, base.excitation.y.omega)
    span = MIN_PERIODS * 2 * math.pi / omega if omega > 0 else 1.0
    need = MIN_SAMPLES_PER_PARAMETER * (len(free) + 1)
    if t_split < span or count < need:
        raise ConfigError(f"the log is too short to fit {len(free)} parameter(s): its fitted part "
                          f"has {count} samples over {t_split:.3g} s; at least {need} samples "
                          f"over {span:.3g} s ({MIN_PERIODS} excitation periods) are needed")
    return t_split


@dataclass
class Solution:
    """The optimum before the statistics: point, residual, scales, starts and the effort."""

    theta: np.ndarray
    free: list
    residual: Residual
    problem: Problem
    starts: list = field(default_factory=list)
    status: int = 0
    message: str = ""
    wall: float = 0.0
    earlier_runs: int = 0     # model runs of the shorter horizons (their lanes are closed)

    @property
    def runs(self) -> int:
        """Model runs of the whole solve."""
        return self.earlier_runs + self.problem.lanes.runs

    @property
    def converged(self) -> bool:
        return self.status > 0


def horizons(t_end: float, first: float = FIRST_HORIZON) -> list[float]:
    """The continuation's horizons [s]: ``first``, doubled until the whole fitted part."""
    out = []
    h = first
    while h < t_end * 0.75:
        out.append(h)
        h *= 2
    return out + [t_end]


def solve(log: MotionLog, base: Params, free: Sequence[FreeParameter], until: float, *,
          t_end: float, period: float = 1e-3, jobs: int = 2, starts: int = 4, seed: int = 0,
          client=None, progress: Callable[[str], None] | None = None, rounds: int = 1,
          points: Sequence[np.ndarray] | None = None, max_evaluations: int = 60,
          continuation: bool = True) -> Solution:
    """Multi-start weighted least squares, continued over growing horizons, then ``rounds``
    reweighting rounds (``points``: the starts, default :func:`screened_starts`).

    Continuation: a small error in a parameter shifts every later stick-slip event a little,
    and over a long log those shifts add up into a cost with several basins (measured in
    docs/fitting.md); over the first few seconds the basins are wide. So the starts are
    fitted on the first FIRST_HORIZON seconds, each distinct end point is refitted on twice
    the horizon, and so on up to the whole fitted part, where the lowest cost wins.

    Returns
    -------
    Solution
        The best point (``status`` > 0: converged; scipy's status and message otherwise).
    """
    start_time = time.monotonic()
    sigma0 = initial_sigma(log, until)
    steps = horizons(t_end) if continuation else [t_end]
    results: list[StartResult] = []
    runs = 0
    stages: list[tuple] = []
    for h in steps:
        residual = Residual(min(h, until), sigma0)
        lanes = Lanes(log, period, jobs, h)
        stages.append((h, residual, lanes, Problem(log, base, free, residual, lanes, progress)))
    h0, residual0, _, problem0 = stages[0]
    if points is None:
        points = screened_starts(problem0, base, free, starts, seed)
    if client is not None:
        futures = [client.submit(remote_start, log, base, list(free), residual0, period, h0, th, 1,
                                 max_evaluations, pure=False) for th in points]
        results = client.gather(futures)
    else:
        for j, th in enumerate(points):
            if progress:
                progress(f"start {j + 1}/{len(points)} over {h0:g} s")
            results.append(run_start(problem0, th, max_evaluations))
    # Every distinct end point is continued to the whole part: the first horizon's best need
    # not be the whole log's (a basin can split as the horizon grows).
    ends: list[StartResult] = []
    for r in sorted(results, key=lambda r: r.cost if math.isfinite(r.cost) else math.inf):
        if math.isfinite(r.cost) and not any(np.max(np.abs(r.theta - e.theta)) < 1e-3 for e in ends):
            ends.append(r)
    finals = []
    for e in ends or results[:1]:
        theta, status, message, cost = e.theta, e.status, e.message, e.cost
        for h, _, _, problem in stages[1:]:
            if progress:
                progress(f"horizon {h:g} s")
            again = run_start(problem, theta, max_evaluations)
            theta, status, message, cost = again.theta, again.status, again.message, again.cost
        finals.append((cost, theta, status, message))
    if len(stages) > 1:
        # And the first start fitted on the whole part directly: where the short horizon's
        # basins mislead, the long one's may not (both happen in the campaign).
        if progress:
            progress(f"direct fit over {stages[-1][0]:g} s")
        d = run_start(stages[-1][3], points[0], max_evaluations)
        finals.append((d.cost, d.theta, d.status, d.message))
    cost, theta, status, message = min(finals, key=lambda f: f[0] if math.isfinite(f[0]) else math.inf)
    h, residual, lanes, problem = stages[-1]
    runs = sum(st[2].runs for st in stages[:-1])
    for st in stages[:-1]:
        st[2].close()
    for _ in range(rounds):
        raw = residual.raw(log, lanes([candidate(base, free, theta)])[0])
        residual = Residual(until, rms_sigma(raw, sigma0))
        problem = Problem(log, base, free, residual, lanes, progress)
        again = run_start(problem, theta, max_evaluations)
        theta, status, message = again.theta, again.status, again.message
    # Polish with the two-sided Jacobian: a forward difference across a cliff of the cost
    # stops the optimizer beside it, above the minimum and, in the stiffest direction, many
    # standard deviations from it (the campaign's sensor logs, docs/fitting.md); the
    # two-sided one does not.
    if progress:
        progress("polishing with two-sided differences")
    again = run_start(problem, theta, max_evaluations, robust=True)
    if again.cost <= 0.5 * float(problem.fun(theta) @ problem.fun(theta)):
        theta, status, message = again.theta, again.status, again.message
    return Solution(theta, list(free), residual, problem, results, status, message,
                    time.monotonic() - start_time, runs)
