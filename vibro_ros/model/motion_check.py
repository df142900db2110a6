"""The large-motion check: a short run from rest under the scenario's own excitation.

The well-posedness verdict (:func:`vibro_ros.model.analysis.check_well_posed`) linearizes the
legs about the rest state, so it covers small motions only: a set whose rest state is stable
can still be driven by its excitation far from rest, where the hinged legs' geometry softens,
and collapse (e.g. leg 2's rest angle ``phi10 = pi/3`` with the default legs lands the body on the floor within
about 1.5 s). :func:`large_motion_check` runs the Stepper from rest for a few seconds and
says what happened, in the terms the model uses for it:

* ``fails``: the model stopped with an error (its kind, time and message);
* ``collapses``: the body's bottom reached the floor (``y <= -body_clearance``);
* ``sinks``: over the last excitation period the body sits, on average, lower than
  ``SINK_FRACTION * body_clearance`` below its rest height (it settles far from rest);
* ``ok``: none of these; the figures (average speed, height range, time in flight and on the
  leg end stops) are still reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.exceptions import VibroError
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

DEFAULT_DURATION = 4.0   # [s]: collapses of the kind this check is for show within ~2 s
SINK_FRACTION = 0.5      # mean height below -SINK_FRACTION*body_clearance over the last period: sinks


@dataclass(frozen=True)
class MotionCheck:
    """Outcome of :func:`large_motion_check` (SI units, paper axes).

    Attributes
    ----------
    outcome : str
        "ok", "fails", "collapses" or "sinks" (module docstring); ``ok``: outcome == "ok".
    message : str
        One sentence saying what happened.
    time : float
        When the problem started [s] (nan when ok).
    duration : float
        Simulated time [s] (up to the failure).
    average_speed : float
        Body travel / duration [m/s].
    y_min, y_max : float
        Body height range relative to rest [m].
    flight_share, stop_share : float
        Fraction of periods ending with the feet off the ground / with a leg on one of its
        end stops [-].
    """

    outcome: str
    message: str
    time: float
    duration: float
    average_speed: float
    y_min: float
    y_max: float
    flight_share: float
    stop_share: float

    @property
    def ok(self) -> bool:
        """bool: outcome == "ok"."""
        return self.outcome == "ok"


def leg_stop_lengths(params: Params) -> tuple[tuple[float, float], tuple[float, float]]:
    """((L1_min, L1_max), (L2_min, L2_max)) [m]: the end-stop range of each leg
    (``stop_min_ratio`` and ``stop_max_ratio`` times the leg's rest length)."""
    geo = rest_geometry(params)
    return tuple((params.stop_min_ratio * l0, params.stop_max_ratio * l0)
                 for l0 in (geo.l10, geo.l20))


def on_stop(params: Params, lengths: tuple[float, float],
            limits: tuple[tuple[float, float], tuple[float, float]] | None = None) -> bool:
    """True when a leg length [m] of ``lengths`` (L1, L2) is outside its end-stop range
    (always False when ``stop_stiffness`` is 0: no stops)."""
    if params.stop_stiffness <= 0.0:
        return False
    limits = leg_stop_lengths(params) if limits is None else limits
    return any(not lo <= length <= hi for length, (lo, hi) in zip(lengths, limits))


def large_motion_check(params: Params, duration: float = DEFAULT_DURATION,
                       period: float = 1e-3) -> MotionCheck:
    """Run the Stepper from rest under the scenario's own excitation and classify the motion.

    Parameters
    ----------
    params : Params
        The parameter set (``params.excitation`` drives it; no external force).
    duration : float
        Simulated time [s], > 0.
    period : float
        Physics period [s].

    Returns
    -------
    MotionCheck
        ok, fails, collapses or sinks (module docstring), with the figures.

    Raises
    ------
    ValueError
        For a duration that is not a positive number of seconds.
    WellPosednessError
        The Stepper refuses the set before any motion.
    """
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    stepper = Stepper(params, period)
    n = max(1, int(round(duration / period)))
    ex = params.excitation
    omega = max(ex.x.omega if ex.x.amplitude else 0.0, ex.y.omega if ex.y.amplitude else 0.0)
    last = n if omega <= 0.0 else min(n, max(1, int(round(2.0 * math.pi / omega / period))))
    floor = -params.body_clearance
    limits = leg_stop_lengths(params)
    y_min, y_max, flights, stops, tail_sum = 0.0, 0.0, 0, 0, 0.0
    touched = math.nan
    state = stepper.state
    done = 0
    failure = None
    for k in range(1, n + 1):
        try:
            state = stepper.step()
        except VibroError as exc:
            failure = exc
            break
        done = k
        y_min, y_max = min(y_min, state.y), max(y_max, state.y)
        flights += state.mode is Mode.FLIGHT
        stops += on_stop(params, state.leg_lengths, limits)
        if state.y <= floor and math.isnan(touched):
            touched = state.t
        if k > n - last:
            tail_sum += state.y
    t = done * period
    figures = dict(duration=t, average_speed=state.x / t if t > 0.0 else 0.0, y_min=y_min,
                   y_max=y_max, flight_share=flights / max(done, 1), stop_share=stops / max(done, 1))
    if failure is not None:
        before = ("" if math.isnan(touched) else
                  f" (the body's bottom had reached the floor at t = {touched:.3f} s)")
        return MotionCheck("fails", f"the model stopped at t = {t + period:.3f} s{before}: "
                           f"{type(failure).__name__}: {failure}", t + period, **figures)
    if not math.isnan(touched):
        return MotionCheck("collapses", f"the body's bottom reached the floor at t = {touched:.3f} s "
                           f"(body {1000 * -floor:.1f} mm above it at rest)", touched, **figures)
    tail = tail_sum / min(last, done)
    if tail < SINK_FRACTION * floor:
        return MotionCheck("sinks", f"over the last {last * period:.3f} s the body sits "
                           f"{1000 * -tail:.1f} mm below its rest height on average (more than "
                           f"{SINK_FRACTION:.0%} of its {1000 * -floor:.1f} mm clearance)",
                           n * period - last * period, **figures)
    return MotionCheck("ok", f"stays up for {t:g} s from rest: height {1000 * y_min:+.1f} to "
                       f"{1000 * y_max:+.1f} mm, average speed {figures['average_speed']:+.3f} m/s, "
                       f"{figures['flight_share']:.0%} of the time in flight, "
                       f"{figures['stop_share']:.0%} on a leg end stop", math.nan, **figures)


__all__ = ["MotionCheck", "large_motion_check", "leg_stop_lengths", "on_stop",
           "DEFAULT_DURATION", "SINK_FRACTION"]
