"""The twin the rotor loop plans a step down on: the map's robot with its friction scaled and
its ground inclined, fitted to the positions the loop measured under its own rotor commands,
and the rotor speed whose steady walking speed is a target on that twin.

Why: just above stiction the steady speed rises 0.2 .. 0.4 m/s per rad/s of rotor speed
(docs/speed_control.md, "the device's fold"), so a step down to a slow target needs its rotor
speed to ~0.1 % of the force, far better than the correction the loop learned at a faster
speed carries (friction and an incline shift the knee by different forces at different
speeds). A fit of the run so far gives it: the start from rest and each step's transient
depend on the friction and the incline, and the twin then predicts the slow step's rotor
speed.

- :class:`History`: the positions since the robot was last at rest, and the rotor commands.
- :func:`fit_twin`: friction scale k (mu_s and mu_k times k) and incline [rad], by least
  squares on the travel, the twin replayed from rest under the commands (vibro_ros.fit's
  replay, one kernel call per command change).
- :func:`rotor_speeds_for`: the rotor speeds whose steady speeds are given targets (bisection
  on the rotor map's lanes: from rest at a fixed command, the mean over whole periods).

Pure, deterministic, no ROS; a fit of a 24 s history takes about a second of one core.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from vibro_ros.fit.log import Commands, MotionLog, Series
from vibro_ros.fit.objective import simulate
from vibro_ros.model.ground import Ground
from vibro_ros.model.params import Params

PERIOD = 1e-3            # [s] physics period of the replay and of the lanes
SIGMA = 5e-4             # [m] the travel's residual scale (the tracked pose's noise)
MAX_EVALUATIONS = 30     # replays per fit (2 parameters: ~15 Gauss-Newton steps)
DIFF_STEP = 1e-3         # relative finite-difference step of the Jacobian
# The steady speed at a fixed rotor speed: from rest, the mean over whole periods of the last
# STEADY s of SETTLE_IN + STEADY (near the knee the speed builds up over seconds)
SETTLE_IN = 12.0
STEADY = 12.0
BISECTIONS = 14          # the rotor speed to ~1e-4 of its bracket
INCLINE_BOUND = math.radians(30.0)   # [rad] the fit's incline range (either sign)
SCALE_BOUNDS = (0.2, 5.0)            # the fit's friction scale range
# [s] rotor commands of 0 this long and the robot is at rest again (the motor's time constant
# is 0.15 s in config/unbalanced.yaml; the feet stick as soon as the force is below stiction):
# a history starts there
REST = 2.0
# [m] a fit whose travel residual RMS is larger does not explain the run: its rotor speed
# is not used. In the bench (docs/speed_control.md) uniform ground fits to 0.00 mm on odom
# and to ~1 mm on the tracked pose (0.5 mm noise); a +20 % friction zone crossed in the run
# leaves 8-12 mm
RMS_TRUST = 3e-3
# [s] a longer history is not fitted (a fit replays the whole of it: ~1 s of CPU per 24 s)
MAX_HISTORY = 60.0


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


class Recorder:
    """Keeps the :class:`History` since the robot was last at rest (rotor commands 0 for REST
    s), up to MAX_HISTORY s; :meth:`history` is None before a rest or after that."""

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self._t: list[float] = []
        self._x: list[float] = []
        self._since: list[float] = []
        self._speeds: list[float] = []
        self._origin: tuple[float, float] | None = None
        self._rest_since: float | None = None

    def add(self, t: float, x: float, speed: float, since: float | None = None) -> None:
        """A position sample (time ``t`` [s], travel ``x`` [m]) and the rotor speed command
        [rad/s] in force from ``since`` [s] on (default ``t``)."""
        if speed == 0.0:
            self._rest_since = t if self._rest_since is None else self._rest_since
            if t - self._rest_since >= REST:          # at rest: the history starts here
                self.clear()
                self._rest_since = t - REST
                self._origin = (t, x)
                return
        else:
            self._rest_since = None
        if self._origin is None:
            return
        t0, x0 = self._origin
        if t - t0 > MAX_HISTORY or t <= t0 + (self._t[-1] if self._t else 0.0):
            self._origin = None                         # too long, or the clock went back
            return
        self._t.append(t - t0)
        self._x.append(x - x0)
        if not self._speeds or speed != self._speeds[-1]:
            at = (t if since is None else since) - t0
            self._since.append(max(at, self._since[-1]) if self._since else at)
            self._speeds.append(speed)

    def history(self) -> History | None:
        if self._origin is None or not self._t or not any(self._speeds):
            return None
        return History(np.array(self._t), np.array(self._x), np.array(self._since),
                       np.array(self._speeds))


@dataclass(frozen=True)
class TwinFit:
    """A fitted twin: ``params`` (the base with mu_s, mu_k times ``friction_scale`` and the
    ground's incline ``incline`` [rad]); ``rms`` [m] the travel's residual; ``evaluations``
    replays; ``seconds`` of wall time; ``ok`` the solver converged."""

    params: Params
    friction_scale: float
    incline: float
    rms: float
    evaluations: int
    seconds: float
    ok: bool

    @property
    def explains(self) -> bool:
        """The twin replays the run (travel residual RMS within RMS_TRUST): its rotor speed
        may be used."""
        return self.rms <= RMS_TRUST


def twin_of(base: Params, friction_scale: float, incline: float) -> Params:
    """``base`` with mu_s, mu_k times ``friction_scale`` on uniform ground inclined by
    ``incline`` [rad] (the fit's model: no friction zones)."""
    return base.replace(mu_s=base.mu_s * friction_scale, mu_k=base.mu_k * friction_scale,
                        ground=Ground(float(incline)))


def fit_twin(base: Params, history: History) -> TwinFit:
    """Friction scale and incline of ``base``'s robot that replay ``history`` best (least
    squares on the travel, from k = 1 on level ground)."""
    t0 = time.perf_counter()
    log = history.log()
    measured = np.asarray(history.x, float)

    def residual(theta: np.ndarray) -> np.ndarray:
        try:
            params = twin_of(base, math.exp(theta[0]), theta[1])
        except ValueError:
            return np.full(len(measured), 1e3)
        model = simulate(params, log, PERIOD).values["pose_x"]
        if not np.all(np.isfinite(model)):
            return np.full(len(measured), 1e3)
        return (model - measured) / SIGMA

    sol = least_squares(residual, np.array([0.0, 0.0]), diff_step=DIFF_STEP,
                        x_scale=np.array([0.05, 0.02]), max_nfev=MAX_EVALUATIONS,
                        bounds=([math.log(SCALE_BOUNDS[0]), -INCLINE_BOUND],
                                [math.log(SCALE_BOUNDS[1]), INCLINE_BOUND]))
    k, a = math.exp(float(sol.x[0])), float(sol.x[1])
    rms = SIGMA * float(np.sqrt(np.mean(sol.fun ** 2))) if len(sol.fun) else math.nan
    return TwinFit(twin_of(base, k, a), k, a, rms, int(sol.nfev),
                   time.perf_counter() - t0, bool(sol.success))


@dataclass(frozen=True)
class TwinRequest:
    """A loop's question at a step down: the rotor speed for ``target`` [m/s] on the twin of
    ``history``; ``guess`` [rad/s] the loop's own (the bracket is around it)."""

    target: float
    history: History
    guess: float


def answer(base: Params, request: TwinRequest) -> tuple[float | None, TwinFit]:
    """The rotor speed [rad/s] for the request's target on the twin fitted to its history,
    and the fit. None if the twin does not explain the run (travel residual above
    RMS_TRUST: a ground it does not model, a friction zone) or the bracket 0.9 .. 1.15 x the
    guess does not hold the target."""
    fit = fit_twin(base, request.history)
    if not fit.explains:
        return None, fit
    g, top = abs(request.guess), base.excitation.unbalanced.max_speed
    try:
        omega = float(rotor_speeds_for(fit.params, [abs(request.target)], [0.9 * g],
                                       [min(1.15 * g, top)])[0])
    except ValueError:
        omega = None
    return omega, fit


def steady_speeds(params: Params, omegas: np.ndarray) -> np.ndarray:
    """Mean speed [m/s] at each fixed rotor speed command of ``omegas`` [rad/s]: the rotor
    map's lanes (from rest, over whole periods after SETTLE_IN s of SETTLE_IN + STEADY)."""
    from vibro_ros.control.speed_map import SpeedMap
    omegas = np.asarray(omegas, float)
    lanes = SpeedMap.compute_rotors(params, omegas, SETTLE_IN + STEADY, SETTLE_IN, period=PERIOD)
    out = np.empty(len(omegas))
    out[np.argsort(omegas, kind="stable")] = lanes.mean_speed   # the map's lanes are sorted
    return out


def rotor_speeds_for(params: Params, speeds, lo, hi) -> np.ndarray:
    """The rotor speeds [rad/s] in [lo, hi] whose steady speeds are ``speeds`` [m/s], all
    bisected together (the steady speed rises with the rotor speed over the map's monotone
    part).

    Raises
    ------
    ValueError
        A speed that its bracket's ends do not enclose.
    """
    speeds, lo, hi = (np.atleast_1d(np.array(v, float)) for v in (speeds, lo, hi))
    ends = steady_speeds(params, np.concatenate([lo, hi]))
    outside = ~((ends[:len(lo)] < speeds) & (speeds < ends[len(lo):]))
    if outside.any():
        j = int(np.argmax(outside))
        raise ValueError(f"{speeds[j]} m/s is not bracketed by rotor speeds "
                         f"{lo[j]}..{hi[j]} rad/s (steady {ends[j]}..{ends[len(lo) + j]} m/s)")
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        below = steady_speeds(params, mid) < speeds
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


__all__ = ["History", "Recorder", "TwinRequest", "answer", "TwinFit", "twin_of", "fit_twin", "steady_speeds", "rotor_speeds_for",
           "RMS_TRUST", "PERIOD", "SETTLE_IN", "STEADY", "BISECTIONS"]
