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

- :class:`Recorder`: the :class:`~vibro_ros.control.twin_fit.History` since the robot was
  last at rest (the positions and the rotor commands).
- :func:`fit_twin`: friction scale k (mu_s and mu_k times k) and incline [rad], by least
  squares on the travel, the twin replayed from rest under the commands (vibro_ros.fit's
  replay, one kernel call per command change); where uniform ground does not explain the run,
  one friction zone crossed in it as well (:mod:`vibro_ros.control.twin_fit`).
- :func:`rotor_speeds_for`: the rotor speeds whose steady speeds are given targets (bisection
  on the rotor map's lanes: from rest at a fixed command, the mean over whole periods).

Pure, deterministic, no ROS. A fit replays the run from rest some hundred to three hundred
times (at the fit's 5 ms period, ~10 ms a replay of 16 s here); a fit that starts from the
loop's fit only at the last target change (``prior``) the fewest.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from vibro_ros.control.twin_fit import (PREFIX_RESOLUTION, History, Patch, Replays,
                                        find_patch, patch_of, profile, rms_of, solve, twin_of)
from vibro_ros.model.params import Params

PERIOD = 1e-3            # [s] physics period of the lanes (the rotor speed's bisection)
MAX_EVALUATIONS = 30     # Gauss-Newton steps of the uniform fit
# [m] the profile's best residual RMS beyond which uniform ground will not explain the run
# (no uniform fit then: the zone search follows). The profile's inclines are 1 deg apart:
# 0.5 deg off the true incline along the valley leaves ~2.5 mm on the +5 deg incline; on the
# bench's zones the uniform fit ends at 8-12 mm
FAR_OFF = 6e-3
JOBS = 2                 # threads replaying a fit's candidates (this project's 2 cores)
# The steady speed at a fixed rotor speed: from rest, the mean over whole periods of the last
# STEADY s of SETTLE_IN + STEADY (near the knee the speed builds up over seconds)
SETTLE_IN = 12.0
STEADY = 12.0
BISECTIONS = 14          # the rotor speed to ~1e-4 of its bracket
# [s] rotor commands of 0 this long and the robot is at rest again (the motor's time constant
# is 0.15 s in config/unbalanced.yaml; the feet stick as soon as the force is below stiction):
# a history starts there
REST = 2.0
# [m] a fit whose travel residual RMS is larger does not explain the run: its rotor speed
# is not used. In the bench (docs/speed_control.md) uniform ground fits to 0.00 mm on odom
# and to ~1 mm on the tracked pose (0.5 mm noise); a +20 % friction zone crossed in the run
# leaves 8-12 mm to the uniform twin, the noise to the twin with the zone
RMS_TRUST = 3e-3
# [s] a longer history is not fitted (a fit replays the whole of it: ~1 s of CPU per 24 s)
MAX_HISTORY = 60.0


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
    """A fitted twin: ``params`` (the base with mu_s, mu_k times ``friction_scale``, the
    ground's incline ``incline`` [rad] and the ``patch``, if one was found, as its friction
    zone); ``rms`` [m] the travel's residual; ``evaluations`` replays; ``seconds`` of wall
    time; ``ok`` the solver converged; ``ahead`` the twin on uniform ground with the friction
    under the robot at the run's end (what the rotor speed of the next step is found on);
    ``end`` the run's last sample (count, time [s], travel [m]): a later run that holds it
    continues this one (:func:`fit_twin`'s ``prior``)."""

    params: Params
    friction_scale: float
    incline: float
    rms: float
    evaluations: int
    seconds: float
    ok: bool
    patch: Patch | None = None
    ahead: Params | None = None
    end: tuple[int, float, float] = (0, math.nan, math.nan)

    def continued_by(self, history: History) -> bool:
        """``history`` is this fit's run gone on (the same samples up to its end)."""
        n, t, x = self.end
        return 0 < n <= len(history.t) and history.t[n - 1] == t and history.x[n - 1] == x

    @property
    def explains(self) -> bool:
        """The twin replays the run (travel residual RMS within RMS_TRUST): its rotor speed
        may be used."""
        return self.rms <= RMS_TRUST


def fit_twin(base: Params, history: History, prior: TwinFit | None = None) -> TwinFit:
    """Friction scale and incline of ``base``'s robot that replay ``history`` best (least
    squares on the travel, from the best of a profile over the incline,
    :func:`~vibro_ros.control.twin_fit.profile`); if uniform ground does not explain
    the run, a friction zone crossed in it as well (:func:`~vibro_ros.control.twin_fit.
    find_patch`), kept if it explains the run better. ``prior``: a uniform fit that
    explained this run up to an earlier sample (the loop asks for one at each target change):
    the fit starts from it, and a zone is looked for after it only."""
    t0 = time.perf_counter()
    known = None
    if (prior is not None and prior.patch is None and prior.explains
            and prior.continued_by(history)):
        known = (prior.end[0], (math.log(prior.friction_scale), prior.incline))
    with ThreadPoolExecutor(JOBS) as pool:
        if known is not None:          # how far the prior is off over the whole run now
            prof, theta, runs = None, np.array(known[1]), 1
            rms = rms_of(Replays(base, history).many([theta])[0])
        else:
            prof, runs = profile(base, history, pool)
            theta, rms = prof.start()
        ok = False
        if rms <= FAR_OFF:          # farther off, uniform ground will not explain the run
            sol, rms, k = solve(base, history, theta, MAX_EVALUATIONS, pool)
            theta, ok, runs = sol.x, bool(sol.success), runs + k
        if rms > RMS_TRUST and len(history.t) > 4 * PREFIX_RESOLUTION:
            found, zone_rms, k = find_patch(base, history, prof, pool, known)
            runs += k
            if found is not None and zone_rms < rms:
                theta, rms, ok = found, zone_rms, True
    k, a, patch = math.exp(float(theta[0])), float(theta[1]), patch_of(theta)
    inside = patch is not None and patch.x_min <= float(history.x[-1]) < patch.x_max
    end = (len(history.t), float(history.t[-1]), float(history.x[-1]))
    return TwinFit(twin_of(base, k, a, patch), k, a, rms, runs, time.perf_counter() - t0, ok,
                   patch, twin_of(base, k * (patch.factor if inside else 1.0), a), end)


@dataclass(frozen=True)
class TwinRequest:
    """A loop's question at a step down: the rotor speed for ``target`` [m/s] on the twin of
    ``history``; ``guess`` [rad/s] the loop's own (the bracket is around it). ``target``
    None: a fit only, at another target change, the ``prior`` of the next question."""

    target: float | None
    history: History
    guess: float


def answer(base: Params, request: TwinRequest,
           prior: TwinFit | None = None) -> tuple[float | None, TwinFit]:
    """The rotor speed [rad/s] for the request's target on the twin fitted to its history
    (from ``prior``, the last fit, where the history continues its run), and the fit. None
    for a fit only, if the twin does not explain the run (travel residual above RMS_TRUST:
    a ground it does not model, more than one friction zone) or the bracket 0.9 .. 1.15 x the
    guess does not hold the target."""
    fit = fit_twin(base, request.history, prior)
    if request.target is None or not fit.explains:
        return None, fit
    g, top = abs(request.guess), base.excitation.unbalanced.max_speed
    try:
        omega = float(rotor_speeds_for(fit.ahead, [abs(request.target)], [0.9 * g],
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


__all__ = ["History", "Recorder", "TwinRequest", "answer", "Patch", "TwinFit", "twin_of",
           "fit_twin", "steady_speeds", "rotor_speeds_for", "RMS_TRUST", "PERIOD", "SETTLE_IN",
           "STEADY", "BISECTIONS"]
