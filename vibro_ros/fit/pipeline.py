"""A whole fit of one log: solve, statistics, refit without the unidentifiable parameters,
the held-out prediction -> :class:`~vibro_ros.fit.report.FitReport`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from vibro_ros.fit.log import CHANNELS, MotionLog
from vibro_ros.fit.names import FreeParameter, candidate, value_of
from vibro_ros.fit.objective import Lanes, simulate
from vibro_ros.fit.report import FitReport, HeldOut
from vibro_ros.fit.solve import check_log, solve
from vibro_ros.fit.stats import Estimate, analyse
from vibro_ros.model import Params


@dataclass(frozen=True)
class FitOptions:
    """How to fit: held-out fraction, physics period [s], threads, starts, seed."""

    holdout: float = 0.2
    period: float = 1e-3
    jobs: int = 2
    starts: int = 4
    seed: int = 0


def _stats(solution, log: MotionLog, base: Params, free: Sequence[FreeParameter]):
    problem = solution.problem
    bounds = (np.array([f.theta_bounds()[0] for f in free]), np.array([f.theta_bounds()[1] for f in free]))
    J = problem.jac(solution.theta, bounds)
    r = problem.fun(solution.theta)
    return analyse(J, r, free, solution.theta, len(CHANNELS)), r


def held_out(log: MotionLog, fitted: Params, t_split: float, period: float) -> HeldOut:
    """The fitted model over the whole log, scored on the part after ``t_split`` [s]."""
    m = simulate(fitted, log, period)
    after = log.t > t_split + 1e-12
    if after.sum() < 2 or m.error:
        return HeldOut(t_split, int(after.sum()), math.nan, math.nan, math.nan,
                       {c: math.nan for c in CHANNELS}, m.error or "no held-out samples")
    idx = np.flatnonzero(after)
    # The held-out part's average speed: travel from the last fitted sample to the end.
    i0 = max(idx[0] - 1, 0)
    i1 = idx[-1]
    dt = log.t[i1] - log.t[i0]
    measured = (log.x[i1] - log.x[i0]) / dt
    predicted = (m.x[i1] - m.x[i0]) / dt
    rel = (predicted - measured) / abs(measured) if measured != 0 else math.nan
    rms = {c: float(np.sqrt(np.mean((m.channel(c)[after] - log.channel(c)[after]) ** 2))) for c in CHANNELS}
    return HeldOut(t_split, int(after.sum()), float(measured), float(predicted), float(rel), rms, "")


def fit(log: MotionLog, base: Params, free: Sequence[FreeParameter], options: FitOptions = FitOptions(),
        *, client=None, progress: Callable[[str], None] | None = None) -> FitReport:
    """Fit ``free`` to ``log`` starting from ``base`` (the scenario).

    Raises
    ------
    vibro_ros.exceptions.ConfigError
        The log is too short for the parameters (before any simulation).
    """
    start = time.monotonic()
    free = list(free)
    t_split = log.split_time(options.holdout)
    mask = check_log(log, base, free, t_split)
    kw = dict(t_end=t_split, period=options.period, jobs=options.jobs, seed=options.seed,
              client=client, progress=progress)
    solution = solve(log, base, free, mask, starts=options.starts, **kw)
    st, r = _stats(solution, log, base, free)
    dropped = dict(st["unidentifiable"])
    runs = solution.problem.lanes.runs
    first = solution
    if dropped and len(dropped) < len(free):
        # Refit without them, from where the others are, the dropped ones at the scenario's value.
        keep = [j for j in range(len(free)) if j not in dropped]
        free2 = [free[j] for j in keep]
        solution.problem.lanes.close()
        solution = solve(log, base, free2, mask, starts=1, points=[solution.theta[keep]], **kw)
        st2, r = _stats(solution, log, base, free2)
        runs += solution.problem.lanes.runs
        for j2, reason in st2["unidentifiable"].items():
            dropped.setdefault(keep[j2], reason)
        p = len(free)
        cov, corr = np.full((p, p), np.nan), np.full((p, p), np.nan)
        cov[np.ix_(keep, keep)], corr[np.ix_(keep, keep)] = st2["cov"], st2["correlation"]
        theta = first.theta.copy()
        theta[keep] = solution.theta
        st = {**st2, "cov": cov, "correlation": corr, "column_norms": st["column_norms"]}
    else:
        theta = solution.theta
        runs = solution.problem.lanes.runs
    solution.problem.lanes.close()
    # Unidentifiable parameters keep the scenario's value: no made-up number.
    values = [value_of(base, f.name) if j in dropped else f.to_value(theta[j]) for j, f in enumerate(free)]
    fitted = candidate(base, free, np.array([f.to_theta(v) for f, v in zip(free, values)]))
    estimates = []
    for j, f in enumerate(free):
        if j in dropped:
            estimates.append(Estimate(f.name, values[j], math.nan, math.nan, value_of(base, f.name),
                                      False, dropped[j]))
            continue
        sd = math.sqrt(max(st["cov"][j, j], 0.0))
        estimates.append(Estimate(f.name, value_of(fitted, f.name), f.to_value(theta[j] - 1.959963984540054 * sd),
                                  f.to_value(theta[j] + 1.959963984540054 * sd), value_of(base, f.name), True))
    raw = solution.residual.raw(log, simulate(fitted, log, options.period, t_split))
    rms = {c: float(np.sqrt(np.mean(v ** 2))) for c, v in raw.items()}
    at_bound = [f.name for j, f in enumerate(free) if j not in dropped and
                not (f.theta_bounds()[0] + 1e-9 < theta[j] < f.theta_bounds()[1] - 1e-9)]
    converged = solution.converged and not at_bound
    message = solution.message if solution.converged else f"not converged: {solution.message}"
    if at_bound:
        message = f"not converged: {', '.join(at_bound)} at the end of its range"
    return FitReport(
        source=log.source, notes=log.notes, free=[f.name for f in free], estimates=estimates,
        correlation=st["correlation"], cost=float(0.5 * r @ r), rms=rms, sigma=dict(solution.residual.sigma),
        samples=int(mask.sum()), inflation=float(st["factor"]), rho=float(st["rho"]),
        singular=[float(s) for s in st["singular"]], converged=bool(converged), message=message,
        starts=[{"start": [f.to_value(t) for f, t in zip(free, s.theta0)], "cost": s.cost,
                 "converged": s.converged} for s in first.starts],
        held_out=held_out(log, fitted, t_split, options.period), params=fitted, base=base,
        runs=runs, wall=time.monotonic() - start, period=options.period)
