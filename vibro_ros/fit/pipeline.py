"""A whole fit of one log: solve, statistics, refit without the unidentifiable parameters,
the held-out prediction -> :class:`~vibro_ros.fit.report.FitReport`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from vibro_ros.fit.log import BIAS_FREE, MotionLog
from vibro_ros.fit.names import FreeParameter, candidate, parse_free, theta_of, transform, value_of, values_of
from vibro_ros.fit.objective import simulate
from vibro_ros.fit.report import FitReport, HeldOut
from vibro_ros.fit.solve import check_log, solve
from vibro_ros.fit.stats import Z95, Estimate, analyse, z_joint
from vibro_ros.model import Params


@dataclass(frozen=True)
class FitOptions:
    """How to fit: held-out fraction, physics period [s], threads, starts, seed, and the most
    objective evaluations per least-squares run (a run stopped there has not converged)."""

    holdout: float = 0.2
    period: float = 1e-3
    jobs: int = 2
    starts: int = 4
    seed: int = 0
    max_evaluations: int = 60


MAX_REFITS = 2
LAG_FLOOR = 8


def null_columns(log: MotionLog, base: Params, free: Sequence[FreeParameter], until: float,
                 t_end: float, period: float, jobs: int) -> dict:
    """{index: reason} of the parameters whose Jacobian column is zero at the start."""
    from vibro_ros.fit.objective import Lanes, Residual, initial_sigma
    from vibro_ros.fit.solve import Problem, bounds_of
    from vibro_ros.fit.stats import NULL_COLUMN
    lanes = Lanes(log, period, jobs, t_end)
    try:
        problem = Problem(log, base, free, Residual(until, initial_sigma(log, until)), lanes)
        J = problem.jac(theta_of(base, free), bounds_of(free)) @ np.linalg.inv(transform(free))
    finally:
        lanes.close()
    norms = np.linalg.norm(J, axis=0)
    top = max(float(norms.max()), 1e-300)
    return {j: "the log does not depend on it (its Jacobian column is zero)"
            for j in range(len(free)) if not np.isfinite(norms[j]) or norms[j] <= NULL_COLUMN * top}


def _stats(solution, free: Sequence[FreeParameter]):
    """Statistics in the parameters' own coordinates phi = A theta (names.transform)."""
    problem = solution.problem
    bounds = (np.array([f.theta_bounds()[0] for f in free]), np.array([f.theta_bounds()[1] for f in free]))
    A = transform(free)
    J = problem.jac(solution.theta, bounds, robust=True) @ np.linalg.inv(A)
    r = problem.fun(solution.theta)
    log = solution.problem.log
    return analyse(J, r, free, A @ solution.theta, solution.residual.sizes(log),
                   lags(log, solution.problem.base)), r


def lags(log: MotionLog, base: Params) -> list[int]:
    """Each channel's Bartlett window [samples]: two excitation periods (a misfit of the gait
    repeats with it), at least LAG_FLOOR."""
    omega = max(base.excitation.x.omega, base.excitation.y.omega)
    if base.excitation.model == "unbalanced":
        omega = max(omega, abs(base.excitation.unbalanced.speed))
    span = 2 * (2 * math.pi / omega if omega > 0 else 1.0)
    out = []
    for s in log.channels().values():
        dt = float(np.median(np.diff(s.t))) if len(s.t) > 1 else 1.0
        out.append(max(LAG_FLOOR, int(math.ceil(span / dt))))
    return out


def held_out(log: MotionLog, fitted: Params, t_split: float, period: float) -> HeldOut:
    """The fitted model over the whole log, scored on the part after ``t_split`` [s]."""
    m = simulate(fitted, log, period)
    channels = log.channels()
    tr_name = "x" if "x" in channels else "pose_x"
    tr = channels[tr_name]
    after = tr.t > t_split + 1e-12
    if after.sum() < 2 or m.error:
        return HeldOut(t_split, int(after.sum()), math.nan, math.nan, math.nan,
                       {c: math.nan for c in channels}, m.error or "no held-out samples")
    idx = np.flatnonzero(after)
    # The held-out part's average speed: travel from the last fitted sample to the end.
    i0, i1 = max(idx[0] - 1, 0), idx[-1]
    dt = tr.t[i1] - tr.t[i0]
    measured = (tr.v[i1] - tr.v[i0]) / dt
    predicted = (m.channel(tr_name)[i1] - m.channel(tr_name)[i0]) / dt
    rel = (predicted - measured) / abs(measured) if measured != 0 else math.nan
    rms = {}
    for c, s in channels.items():
        a = s.t > t_split + 1e-12
        r = m.channel(c)[a] - s.v[a]
        if c in BIAS_FREE and len(r):
            r = r - r.mean()
        rms[c] = float(np.sqrt(np.mean(r ** 2))) if len(r) else math.nan
    return HeldOut(t_split, int(after.sum()), float(measured), float(predicted), float(rel), rms, "")


def fit(log: MotionLog, base: Params, free: Sequence[FreeParameter], options: FitOptions = FitOptions(),
        *, client=None, progress: Callable[[str], None] | None = None) -> FitReport:
    """Fit ``free`` to ``log`` starting from ``base`` (the scenario).

    The parameters whose Jacobian column is zero at the start are set aside first (the log
    does not depend on them); after each fit the statistics may find more that the log cannot
    identify, which go back to the scenario's value while the others are refitted from where
    they are (at most MAX_REFITS times).

    Raises
    ------
    vibro_ros.exceptions.ConfigError
        The log is too short for the parameters (before any simulation).
    """
    start = time.monotonic()
    free = list(free)
    names = [f.name for f in free]
    t_split = log.split_time(options.holdout)
    until = check_log(log, base, free, t_split)
    kw = dict(t_end=t_split, period=options.period, jobs=options.jobs, seed=options.seed,
              client=client, progress=progress, max_evaluations=options.max_evaluations)
    dropped = {names[j]: reason for j, reason in null_columns(log, base, free, until, t_split,
                                                              options.period, options.jobs).items()}
    current, runs, first, solution, st, r, active = base, len(free) + 1, None, None, None, None, []
    for attempt in range(MAX_REFITS + 1):
        active = [n for n in names if n not in dropped]
        if not active:
            break
        fa = list(parse_free(active, current))
        if first is None:
            solution = solve(log, current, fa, until, starts=options.starts, **kw)
            first = solution
        else:
            solution = solve(log, current, fa, until, starts=1, points=[theta_of(current, fa)], **kw)
        st, r = _stats(solution, fa)
        runs += solution.runs
        solution.problem.lanes.close()
        current = candidate(current, fa, solution.theta)
        newly = {active[j]: reason for j, reason in st["unidentifiable"].items()}
        if not newly or attempt == MAX_REFITS:
            dropped.update(newly)
            break
        dropped.update(newly)
        current = _with_values(current, {n: value_of(base, n) for n in newly}, base)
    # Unidentifiable parameters keep the scenario's value: no made-up number.
    fitted = _with_values(current, {n: value_of(base, n) for n in dropped}, base)
    p = len(free)
    corr = np.full((p, p), np.nan)
    estimates = []
    fa = list(parse_free(active, current)) if active else []
    zj = z_joint(len([n for n in names if n not in dropped]))
    for j, f in enumerate(free):
        start_value = value_of(base, f.name)
        if f.name in dropped:
            estimates.append(Estimate(f.name, start_value, math.nan, math.nan, start_value, False,
                                      dropped[f.name]))
            continue
        k = active.index(f.name)
        sd = math.sqrt(max(st["cov"][k, k], 0.0))
        g = fa[k]
        phi = g.to_theta(value_of(fitted, f.name))
        estimates.append(Estimate(f.name, value_of(fitted, f.name), g.to_value(phi - Z95 * sd),
                                  g.to_value(phi + Z95 * sd), start_value, True, "",
                                  g.to_value(phi - zj * sd), g.to_value(phi + zj * sd)))
        for i, n in enumerate(active):
            if n not in dropped:
                corr[j, names.index(n)] = st["correlation"][k, i]
    raw = (solution.residual if solution else None)
    sim = simulate(fitted, log, options.period, t_split)
    if raw is None:   # nothing was fitted: score the scenario itself
        from vibro_ros.fit.objective import Residual, initial_sigma
        raw = Residual(until, initial_sigma(log, until))
    rms = {c: float(np.sqrt(np.mean(v ** 2))) for c, v in raw.raw(log, sim).items()}
    at_bound, at_limit = [], []
    if solution is not None and active:
        for g, t in zip(fa, theta_of(current, fa)):
            lo, hi = g.theta_bounds()
            if g.ratio_of and t >= hi - 1e-6:
                at_limit.append(g.name)   # mu_k = mu_s: the model's own limit, a valid answer
            elif not lo + 1e-6 < t < hi - 1e-6:
                at_bound.append(g.name)
    converged = bool(solution is not None and solution.converged and not at_bound)
    message = "" if solution is None else (solution.message if solution.converged
                                           else f"not converged: {solution.message}")
    if at_limit:
        message += ("; mu_k reached its limit mu_s (the log shows no difference between static "
                    "and kinetic friction; its interval is one-sided there)")
    if at_bound:
        message = (f"not converged: {', '.join(at_bound)} at the edge of the search box "
                   "(its range, or a factor 10 from the scenario's value)")
    if len(dropped) == len(free):
        converged, message = False, "not converged: the log identifies none of the fitted parameters"
    cost = float(0.5 * r @ r) if r is not None else math.nan
    return FitReport(
        source=log.source, notes=log.notes, free=names, estimates=estimates, correlation=corr,
        cost=cost, rms=rms, sigma=dict(raw.sigma), samples=sum(raw.sizes(log)),
        inflation=float(st["factor"]) if st else math.nan, rho=float(st["rho"]) if st else math.nan,
        singular=[float(s) for s in st["singular"]] if st else [], converged=converged, message=message,
        starts=[] if first is None else [
            {"start": dict(zip([g.name for g in first.free], values_of(first.free, s.theta0))),
             "end": dict(zip([g.name for g in first.free], values_of(first.free, s.theta))),
             "cost": s.cost, "converged": s.converged} for s in first.starts],
        held_out=held_out(log, fitted, t_split, options.period), params=fitted, base=base,
        runs=runs, wall=time.monotonic() - start, period=options.period)


def _with_values(p: Params, values: dict, base: Params) -> Params:
    """``p`` with some fittable names set to exactly these values (mu_k kept <= mu_s)."""
    from vibro_ros.fit.names import UNBALANCED
    from vibro_ros.model.params import SCALAR_RANGES, params_from_flat
    scalars = {k: v for k, v in values.items() if k in SCALAR_RANGES}
    rotors = {UNBALANCED[k]: v for k, v in values.items() if k in UNBALANCED}
    excitation = {k: v for k, v in values.items() if k not in SCALAR_RANGES and k not in UNBALANCED}
    if "mu_s" in scalars or "mu_k" in scalars:
        scalars["mu_k"] = min(scalars.get("mu_k", p.mu_k), scalars.get("mu_s", p.mu_s))
    q = p.replace(**scalars) if scalars else p
    q = params_from_flat(rotors, q) if rotors else q
    return q.with_excitation(**excitation) if excitation else q
