"""The twin's fit to what the loop measured: the run since rest (:class:`History`), the twin's
model (the map's robot with its friction scaled, its ground inclined and at most one friction
zone, :class:`Patch`), its least squares on the travel (:func:`solve`) and the search for a
zone crossed in the run (:func:`find_patch`).

Why a search and not one least-squares fit of the zone's edges: the travel's residual over an
edge's position is a staircase (the feet cross it in some phase of their stick-slip cycle or
another), with shallow local minima about a centimetre apart; a Gauss-Newton fit from a few
centimetres off stalls in one and lets the friction take up the rest (on the bench's zone, an
entry 16 mm off and the rotor speed out of the band). So each edge is located first (where
the residual of the twin without it departs from the noise), then scanned on a millimetre
grid, and only then are all five parameters fitted together.

Pure, deterministic, no ROS. Replays run side by side on a thread pool when one is given
(the compiled kernel releases the GIL); the numbers are the same without one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from vibro_ros.fit.log import Commands, MotionLog, Series
from vibro_ros.fit.objective import simulate
from vibro_ros.model.ground import FrictionZone, Ground
from vibro_ros.model.params import Params

# [s] physics period of the replays: over the bench's 16 s zone history the travel is within
# 0.06 mm of the 1 ms replay's (8 times below the tracked pose's noise), in 40 % of its time
# (the kernel's sub-steps keep its step; the commands act on the 5 ms grid)
FIT_PERIOD = 5e-3
SIGMA = 5e-4             # [m] the travel's residual scale (the tracked pose's noise)
DIFF_STEP = 1e-3         # relative finite-difference step of the Jacobian (scale, incline)
# the same for a zone's edges (1 cm at 1 m): steps across the staircase's centimetre, not
# into one of its steps
EDGE_STEP = 1e-2
INCLINE_BOUND = math.radians(30.0)   # [rad] the fit's incline range (either sign)
SCALE_BOUNDS = (0.2, 5.0)            # the fit's friction scale (and zone factor) range
# [m] a prefix the uniform twin explains: residual RMS within this (the tracked pose fits
# to ~1 mm, its noise 0.5 mm, odom to 0)
EXPLAINED = 1.5e-3
PREFIX_RESOLUTION = 50   # [samples] the explained prefix's bisection (0.5 s at 100 Hz)
PREFIX_EVALUATIONS = 4   # Gauss-Newton steps per prefix fit (warm-started)
# [m] the uniform twin's friction and incline come from the longest explained prefix that
# ends this far before the longest one (which holds the zone's first centimetres already)
CLEAN_BACK = 0.1
# the edges' scans: offsets [m] from the located edge (located late by 5 .. 11 mm on the
# bench's zones: the residual departs slowly at first), and the zone factor's Gauss-Newton
# steps per entry candidate (one from the located entry's factor found a false exit on the
# bench's tracked pose)
SCAN = np.arange(-0.03, 0.0125, 0.0025)
FACTOR_STEPS = 2
FACTOR_STEP = 0.01       # the factor's finite-difference step in log
PATCH_EVALUATIONS = 8    # Gauss-Newton steps of the final five-parameter fit
# the inclines [rad] of the uniform fit's profile (its start), and its step in log k
PROFILE = np.radians(np.arange(-12.0, 12.5, 1.0))
PROFILE_STEP = 0.01
# [samples] data past the located entry that the entry's scan fits (the exit should not be in
# it: a zone shorter than ~0.15 m at 0.15 m/s is not resolved)
ENTRY_WINDOW = 100


@dataclass(frozen=True)
class History:
    """What the loop saw since the robot was last at rest: ``t`` (n,) [s] since then, ``x``
    (n,) [m] travel since then, and the rotor speed commands [rad/s] ``speeds`` in force from
    each of ``since`` (m,) [s] on (0 before the first)."""

    t: np.ndarray
    x: np.ndarray
    since: np.ndarray
    speeds: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0

    def head(self, n: int) -> "History":
        """The first ``n`` samples and the commands given before the last of them."""
        keep = np.asarray(self.since) < self.t[n - 1]
        return History(self.t[:n], self.x[:n], np.asarray(self.since)[keep],
                       np.asarray(self.speeds)[keep])

    def log(self) -> MotionLog:
        """The history as a fit's log: the travel as a tracked pose's x, the rotor commands
        held until the next (no watchdog in between), 0 from the rest at t = 0 on (so the
        replay does not run the scenario's own start command first)."""
        empty = np.zeros(0)
        commands = Commands(rotor_t=np.concatenate(([0.0], np.asarray(self.since, float))),
                            rotor_speeds=((0.0,), *((float(w),) for w in self.speeds)),
                            timeout=self.duration + 1.0)
        return MotionLog(empty, empty, empty, empty, empty, commands, "the speed loop",
                         extra={"pose_x": Series(np.asarray(self.t, float),
                                                 np.asarray(self.x, float))})


@dataclass(frozen=True)
class Patch:
    """A friction zone the twin found in its run: the feet's positions [x_min, x_max) [m] in
    the twin's frame (its start at rest, body and feet at x = 0: the travel's frame), its
    mu_s and mu_k ``factor`` times the ground's around it."""

    x_min: float
    x_max: float
    factor: float


def twin_of(base: Params, friction_scale: float, incline: float,
            patch: Patch | None = None) -> Params:
    """``base`` with mu_s, mu_k times ``friction_scale`` on ground inclined by ``incline``
    [rad], uniform or with ``patch`` as its one friction zone (the fit's model)."""
    twin = base.replace(mu_s=base.mu_s * friction_scale, mu_k=base.mu_k * friction_scale,
                        ground=Ground(float(incline)))
    if patch is None:
        return twin
    zone = FrictionZone(patch.x_min, patch.x_max, twin.mu_s * patch.factor,
                        twin.mu_k * patch.factor)
    return twin.replace(ground=Ground(float(incline), (zone,)))


def patch_of(theta) -> Patch | None:
    """The zone of a parameter vector (log k, incline[, x_min, x_max, log factor])."""
    return Patch(float(theta[2]), float(theta[3]), math.exp(float(theta[4]))) \
        if len(theta) > 2 else None


class Replays:
    """The travel residual (model - measured) / SIGMA of parameter vectors over a history,
    counted; many at once on ``pool``'s threads."""

    def __init__(self, base: Params, history: History, pool=None) -> None:
        self.base, self.pool, self.count = base, pool, 0
        self.log = history.log()
        self.measured = np.asarray(history.x, float)
        self.failed = np.full(len(self.measured), 1e3)

    def one(self, theta) -> np.ndarray:
        try:
            params = twin_of(self.base, math.exp(theta[0]), theta[1], patch_of(theta))
        except ValueError:              # a zone's edges crossed, or its friction out of range
            return self.failed
        model = simulate(params, self.log, FIT_PERIOD).values["pose_x"]
        return (model - self.measured) / SIGMA if np.all(np.isfinite(model)) else self.failed

    def many(self, thetas) -> list[np.ndarray]:
        self.count += len(thetas)
        mapper = self.pool.map if self.pool is not None and len(thetas) > 1 else map
        return list(mapper(self.one, thetas))


def rms_of(residual: np.ndarray) -> float:
    """[m] the RMS of a weighted residual."""
    return SIGMA * float(np.sqrt(np.mean(residual ** 2))) if len(residual) else math.nan


def solve(base: Params, history: History, theta0, steps: int, pool=None):
    """Least squares of the travel over ``history`` from ``theta0`` = (log k, incline) or
    (log k, incline, x_min, x_max, log factor), at most ``steps`` Gauss-Newton steps:
    (solution, residual RMS [m], replays). The Jacobian's columns (forward differences) are
    replayed side by side."""
    replays = Replays(base, history, pool)
    last: dict = {}

    def residual(theta: np.ndarray) -> np.ndarray:
        key = theta.tobytes()           # the solver asks for f, then J at the same point
        if key not in last:
            last.clear()
            last[key] = replays.many([theta])[0]
        return last[key].copy()        # the solver's to keep

    lo = [math.log(SCALE_BOUNDS[0]), -INCLINE_BOUND]
    hi = [math.log(SCALE_BOUNDS[1]), INCLINE_BOUND]
    scale = [0.05, 0.02]
    if len(theta0) > 2:
        lo += [-np.inf, -np.inf, math.log(SCALE_BOUNDS[0])]
        hi += [np.inf, np.inf, math.log(SCALE_BOUNDS[1])]
        scale += [0.05, 0.05, 0.05]
    rel = np.array([DIFF_STEP, DIFF_STEP, EDGE_STEP, EDGE_STEP, DIFF_STEP][:len(theta0)])

    def jacobian(theta: np.ndarray) -> np.ndarray:
        f0 = residual(theta)
        h = rel * np.maximum(1.0, np.abs(theta))
        h = np.where(theta + h <= np.array(hi), h, -h)   # step inside the bounds
        columns = replays.many([theta + h[j] * np.eye(len(theta))[j] for j in range(len(theta))])
        return np.column_stack([(c - f0) / h[j] for j, c in enumerate(columns)])

    sol = least_squares(residual, np.asarray(theta0, float), jac=jacobian,
                        x_scale=np.array(scale), max_nfev=steps, bounds=(lo, hi))
    return sol, rms_of(sol.fun), replays.count


def _chain(replays: "Replays", inclines) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
    """Along ``inclines`` [rad], the friction scale by one Gauss-Newton step on log k from
    the previous incline's: (log k, incline, residual there, its derivative in log k) per
    incline."""
    out, k = [], 0.0
    for a in inclines:
        f0, f1 = replays.one((k, a)), replays.one((k + PROFILE_STEP, a))
        g = (f1 - f0) / PROFILE_STEP
        if g @ g > 0.0:
            k = min(max(k - float(g @ f0) / float(g @ g), math.log(SCALE_BOUNDS[0])),
                    math.log(SCALE_BOUNDS[1]))
        out.append((k, float(a), replays.one((k, a)), g))
    replays.count += 3 * len(out)
    return out


@dataclass(frozen=True)
class Profile:
    """The uniform twin over the inclines of PROFILE: per incline the friction scale (one
    Gauss-Newton step from the neighbour's), the travel residual there and its derivative in
    log k. A replay's first n samples are those of the history's first n (the model does not
    look ahead), so the profile serves every prefix as well (:meth:`start`)."""

    rows: tuple

    def start(self, n: int | None = None) -> tuple[tuple[float, float], float]:
        """The best row for the first ``n`` samples (all: None), its log k moved by one
        linearized Gauss-Newton step on them: ((log k, incline), residual RMS [m])."""
        best = (math.inf, (0.0, 0.0))
        for k, a, f, g in self.rows:
            f, g = f[:n], g[:n]
            step = -float(g @ f) / float(g @ g) if g @ g > 0.0 else 0.0
            rss = float(np.sum((f + step * g) ** 2))
            if rss < best[0]:
                best = (rss, (k + step, a))
        size = len(self.rows[0][2][:n])
        return best[1], SIGMA * math.sqrt(best[0] / size)


def profile(base: Params, history: History, pool=None) -> tuple[Profile, int]:
    """The uniform twin's :class:`Profile` (two chains outward from level ground, side by
    side) and the replays it took. Friction and incline trade off along a valley with more
    than one minimum (on the +5 deg incline: one at 2.7 deg and friction x1.16, 2.97 mm RMS,
    beside the true one); a fit from level ground alone may end in the wrong one."""
    replays = Replays(base, history)
    up, down = PROFILE[PROFILE >= 0.0], PROFILE[PROFILE < 0.0][::-1]
    if pool is not None:
        jobs = [pool.submit(_chain, replays, side) for side in (up, down)]
        rows = [row for job in jobs for row in job.result()]
    else:
        rows = _chain(replays, up) + _chain(replays, down)
    return Profile(tuple(rows)), replays.count


def departure(t: np.ndarray, r: np.ndarray) -> int:
    """The index where a residual ``r`` [any unit] over ``t`` [s], zero before, departs: the
    least-squares knot of 0 before and a(t - t_j) + b(t - t_j)^2 after."""
    best, at = math.inf, 0
    for j in range(len(t) - 10):
        u = np.maximum(t - t[j], 0.0)
        a = np.column_stack([u, u * u])
        c, *_ = np.linalg.lstsq(a, r, rcond=None)
        err = float(np.sum((a @ c - r) ** 2))
        if err < best:
            best, at = err, j
    return at


def clean_prefix(base: Params, history: History, prof: Profile | None = None, pool=None,
                 known: tuple[int, tuple[float, float]] | None = None):
    """The longest prefix the uniform twin explains (residual RMS within EXPLAINED, by
    bisection to PREFIX_RESOLUTION samples; each fit from the last explained one's, the first
    from the history's :class:`Profile`, or above ``known`` = (samples, (log k, incline)), a
    prefix explained already), and the uniform fit of the longest one ending CLEAN_BACK
    before it: (samples explained, (log k, incline), replays)."""
    x = np.asarray(history.x, float)
    lo, hi, start, runs = 0, len(x), np.zeros(2), 0
    explained = []
    if known is not None:
        lo, start = known[0], np.asarray(known[1], float)
        explained.append((lo, start))
    while hi - lo > PREFIX_RESOLUTION:
        mid = (lo + hi) // 2
        head = history.head(mid)
        if not explained:                 # no warm start yet
            start, _ = prof.start(mid)
        sol, rms, k = solve(base, head, start, PREFIX_EVALUATIONS, pool)
        runs += k
        if rms <= EXPLAINED:
            lo, start = mid, sol.x
            explained.append((mid, sol.x))
        else:
            hi = mid
    clean = [th for m, th in explained if x[m - 1] <= x[lo] - CLEAN_BACK]
    return lo, (clean[-1] if clean else start), runs


def _scan_entry(replays: Replays, k_a, x_in: float, log_factor: float, x_far: float):
    """The entry's scan: per candidate x_min of x_in + SCAN, the zone factor by
    FACTOR_STEPS Gauss-Newton steps (the exit at ``x_far``; the factor and the edge trade
    off): the best (x_min, log factor)."""
    cands = [x_in + d for d in SCAN]
    factors = np.full(len(cands), log_factor)
    for _ in range(FACTOR_STEPS):
        f0 = replays.many([(*k_a, c, x_far, f) for c, f in zip(cands, factors)])
        f1 = replays.many([(*k_a, c, x_far, f + FACTOR_STEP) for c, f in zip(cands, factors)])
        for i, (a, b) in enumerate(zip(f0, f1)):
            g = (b - a) / FACTOR_STEP
            if g @ g > 0.0:
                factors[i] -= float(g @ a) / float(g @ g)
    rss = [r @ r for r in replays.many([(*k_a, c, x_far, f) for c, f in zip(cands, factors)])]
    i = int(np.argmin(rss))
    return cands[i], float(factors[i])


def find_patch(base: Params, history: History, prof: Profile | None = None, pool=None,
               known: tuple[int, tuple[float, float]] | None = None):
    """One friction zone crossed in the run, if uniform ground does not explain it: the
    entry located where the residual of the clean prefix's twin departs and scanned, the
    exit (if the robot left the zone: the residual of the twin without one departs again)
    likewise, then all five fitted together; ``prof`` and ``known`` as for
    :func:`clean_prefix`. (solution vector or None, residual RMS [m], replays)."""
    t, x = np.asarray(history.t, float), np.asarray(history.x, float)
    n = len(t)
    lo, k_a, runs = clean_prefix(base, history, prof, pool, known)
    if lo == 0 or n - lo < 2 * PREFIX_RESOLUTION:
        return None, math.nan, runs
    whole = Replays(base, history, pool)
    r = whole.many([k_a])[0]
    first = int(np.searchsorted(x, x[lo] - CLEAN_BACK))
    end = min(n, lo + ENTRY_WINDOW)
    j = first + departure(t[first:end], r[first:end])
    factor = math.log(1.2 if r[end - 1] < 0.0 else 0.8)     # slower: more friction
    far = x[-1] + 1.0
    window = Replays(base, history.head(end), pool)
    x_min, factor = _scan_entry(window, k_a, x[j], factor, far)
    # the exit: where the residual of the twin with the zone to the end departs again
    r = whole.many([(*k_a, x_min, far, factor)])[0]
    r = r - np.mean(r[end - 10:end])          # the window's fit leaves its end near 0
    x_max = far
    if rms_of(r[end:]) > EXPLAINED:
        j = end + departure(t[end:], r[end:])
        cands = [(*k_a, x_min, x[j] + d, factor) for d in SCAN]
        x_max = cands[int(np.argmin([v @ v for v in whole.many(cands)]))][3]
    sol, rms, k = solve(base, history, (*k_a, x_min, x_max, factor), PATCH_EVALUATIONS, pool)
    return sol.x, rms, runs + whole.count + window.count + k


__all__ = ["History", "Patch", "Profile", "twin_of", "patch_of", "solve", "profile", "clean_prefix",
           "find_patch",
           "departure", "FIT_PERIOD", "SIGMA", "EXPLAINED"]
