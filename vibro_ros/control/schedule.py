"""A target-speed program run in closed loop on the Stepper (no ROS), and the acceptance
judged on any such run (this one, or the ROS bench's from odom)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from vibro_ros.control.loop import SpeedLoop
from vibro_ros.control.twin import answer
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

# The acceptance run (docs/speed_control.md): target steps 0 -> 0.10 -> 0.20 -> 0.05 -> 0 m/s.
PROGRAM_SPEEDS = (0.0, 0.10, 0.20, 0.05, 0.0)
# The same program for the unbalanced exciter of config/unbalanced.yaml: 0.20 m/s is beyond
# what its rotors walk without lift-off (the rotor map's top, ~0.18 m/s), so the top step is
# 0.15 m/s; the other steps are the program's (docs/speed_control.md).
ROTOR_PROGRAM_SPEEDS = (0.0, 0.10, 0.15, 0.05, 0.0)
ROTOR_HOLD = 8.0        # [s] per step of the rotor program: the motor's lag and the speed's
                        # build-up at a rotor speed take seconds before the loop can correct
TOLERANCE = 0.10        # relative band around each target [-]
SETTLE = 3.0            # [s] after a step by which the speed is in the band (map's friction)
SETTLE_OFF = 5.0        # [s] the same with the sim's friction off the map's
SAMPLE_RATE = 100.0     # odometry samples per second, as the sim's publish_rate


def program(speeds: Sequence[float] = PROGRAM_SPEEDS, hold: float = 6.0) -> tuple[tuple[float, float], ...]:
    """Steps ``((t_start [s], target [m/s]), ...)``, one every ``hold`` [s] from t = 0."""
    return tuple((i * hold, float(v)) for i, v in enumerate(speeds))


def target_at(steps: Sequence[tuple[float, float]], t: float) -> float:
    """The program's target [m/s] at time ``t`` [s] (the last step started at or before t)."""
    value = 0.0
    for start, v in steps:
        if t + 1e-12 >= start:
            value = v
    return value


@dataclass(frozen=True)
class ScheduleRun:
    """A closed-loop run, one entry per odometry sample.

    t : (m,) [s];  target : (m,) [m/s];  measured : (m,) [m/s] (the loop's mean speed over
    whole periods, NaN before a whole window);  force, x_amplitude, y_amplitude : (m,) [N]
    of the gait applied;  saturated : (m,) bool;  request : (m,) [m/s] (what the loop asked
    the planner for);  steps : the program;  lifted_off : lift-offs of the feet during the
    run;  failure : the model's failure message, "" if none;  rotor_speed : (m,) [rad/s] the
    rotor speed command (the unbalanced exciter; NaN for the ideal generator);
    rotor_actual : (m,) [rad/s] the first rotor's speed (the motor's lag; NaN likewise);
    twin : per question of a loop with a twin, (time [s], the
    :class:`~vibro_ros.control.twin.TwinRequest` (its target [m/s], the history), the twin's
    rotor speed [rad/s] or None, :class:`~vibro_ros.control.twin.TwinFit`), answered at once."""

    t: np.ndarray
    target: np.ndarray
    measured: np.ndarray
    request: np.ndarray
    force: np.ndarray
    x_amplitude: np.ndarray
    y_amplitude: np.ndarray
    saturated: np.ndarray
    steps: tuple[tuple[float, float], ...]
    lifted_off: int
    failure: str
    rotor_speed: np.ndarray | None = None
    rotor_actual: np.ndarray | None = None
    twin: tuple = ()


def run_schedule(params: Params, loop: SpeedLoop, steps: Sequence[tuple[float, float]],
                 duration: float, *, sample_rate: float = SAMPLE_RATE, period: float = 1e-3,
                 position: str = "feet_x", twin_delay: float = 0.0) -> ScheduleRun:
    """Run ``steps`` (see :func:`program`) for ``duration`` [s] on a Stepper of ``params``
    (the "real" robot: its friction may differ from the map's), closing ``loop`` on
    ``position`` ("feet_x": the feet, as the map's mean_speed and the sim's friction_state;
    "x": the body, as odom) sampled at ``sample_rate`` [Hz]. The generator is the loop's gait; a gait change
    takes effect at the next physics period, as a parameter change does in the sim. With a
    rotor map the robot's exciter is ``params``' unbalanced one (its device may differ from
    the map's), its rotors at rest and commanded 0 at the start, then the loop's rotor speed
    commands (the motor's lag is the model's). A loop's question to its twin is answered
    (from the last fit, the loop's fit only at each other target change)
    ``twin_delay`` [s] of sim time later (the fit and bisection take no sim time here; over
    ROS, in the node's worker thread, 1 .. 3 s)."""
    if position not in ("feet_x", "x"):
        raise ValueError(f"position must be 'feet_x' or 'x', got {position!r}")
    per_sample = int(round(1.0 / (sample_rate * period)))
    if per_sample < 1:
        raise ValueError(f"sample_rate {sample_rate!r} Hz is faster than the physics period")
    loop.reset()
    gait = loop.state.plan.gait
    if gait.rotors is not None:
        if params.excitation.model != "unbalanced":
            raise ValueError("a rotor map drives a robot with excitation.model 'unbalanced', "
                             f"this one has {params.excitation.model!r}")
        ex = params.excitation
        start = dataclasses.replace(ex, unbalanced=dataclasses.replace(ex.unbalanced, speed=0.0))
    else:
        start = gait.excitation()
    st = Stepper(params.replace(excitation=start), period)
    n = int(round(duration / (per_sample * period)))
    cols = {k: np.full(n, np.nan) for k in ("t", "target", "measured", "request", "force",
                                            "ax", "ay", "rotor", "actual")}
    sat = np.zeros(n, bool)
    lifts, failure, was_flying = 0, "", False
    twin: list = []
    pending: list = []          # (when [s], target, rotor speed) answers not yet delivered
    prior = None                # the last fit: the next one starts from it
    for i in range(n):
        chunk = st.advance(per_sample)
        if chunk.outcome.kind != "ok":
            failure = chunk.outcome.message
            n = i
            break
        flight = chunk["mode"] == int(Mode.FLIGHT)
        lifts += int(np.count_nonzero(flight & ~np.r_[was_flying, flight[:-1]]))
        was_flying = bool(flight[-1])
        t = st.time
        target = target_at(steps, t)
        plan = loop.update(t, float(chunk[position][-1]), target)
        request = loop.take_twin_request()
        if request is not None:
            omega, prior = answer(loop.twin, request, prior)
            if request.target is not None:
                twin.append((t, request, omega, prior))
                pending.append((t + twin_delay, request.target, omega))
        while pending and pending[0][0] <= t + 1e-9:
            loop.answer_twin(*pending.pop(0)[1:])
        if plan.gait != gait:
            gait = plan.gait
            if gait.rotors is not None:
                st.set_rotor_speed(gait.omega)
            else:
                st.set_excitation(gait.excitation())
        s = loop.state
        if gait.rotors is not None:
            cols["rotor"][i] = gait.omega
            cols["actual"][i] = st.state.rotor_speed[0]
        for k, v in (("t", t), ("target", target), ("request", s.request), ("force", gait.force),
                     ("ax", gait.x_amplitude), ("ay", gait.y_amplitude),
                     ("measured", np.nan if s.measured is None else s.measured)):
            cols[k][i] = v
        sat[i] = plan.saturated
    return ScheduleRun(cols["t"][:n], cols["target"][:n], cols["measured"][:n],
                       cols["request"][:n], cols["force"][:n], cols["ax"][:n], cols["ay"][:n],
                       sat[:n], tuple(steps), lifts, failure, cols["rotor"][:n],
                       cols["actual"][:n], tuple(twin))


def step_of(steps: Sequence[tuple[float, float]], t) -> np.ndarray:
    """The index of the step each time of ``t`` [s] belongs to, as :func:`judge` counts it:
    step k holds (start_k, start_k+1] (a sample at a step's start still shows the motion
    before it); a time before the first step counts to the first."""
    starts = [s for s, _ in steps]
    return np.clip(np.searchsorted(starts, np.asarray(t, float), side="left") - 1, 0, None)


@dataclass(frozen=True)
class StepVerdict:
    """One step of a program judged: target [m/s]; band [m/s] (half width); settled_after
    [s] after the step from which the measured speed stays in the band up to the next step
    (inf if it never does); worst [m/s]: the largest |measured - target| after ``limit``
    (NaN if the step is not longer); limit [s]; meets: settled_after <= limit on a step
    longer than the limit."""

    start: float
    target: float
    band: float
    settled_after: float
    worst: float
    limit: float
    meets: bool


def judge(t: np.ndarray, measured: np.ndarray, steps: Sequence[tuple[float, float]],
          end: float, *, limit: float = SETTLE, tolerance: float = TOLERANCE) -> list[StepVerdict]:
    """Each step of ``steps`` judged on the measured mean speed ``measured`` (m,) at times
    ``t`` (m,) [s], up to ``end`` [s]: in the band ±tolerance*|target| within ``limit`` [s].
    A target of 0 gets the band of the smallest non-zero target (a relative band of 0 is
    none)."""
    t, measured = np.asarray(t, float), np.asarray(measured, float)
    nonzero = [abs(v) for _, v in steps if v != 0.0]
    floor = tolerance * min(nonzero) if nonzero else tolerance
    out = []
    for k, (start, target) in enumerate(steps):
        stop = steps[k + 1][0] if k + 1 < len(steps) else end
        band = max(tolerance * abs(target), floor) if target == 0.0 else tolerance * abs(target)
        sel = (t > start) & (t <= stop)
        ts, err = t[sel], np.abs(measured[sel] - target)
        ok = np.isfinite(err) & (err <= band)
        if len(ts) == 0:
            settled = math.inf
        elif ok.all():
            settled = 0.0
        else:
            last_bad = int(np.nonzero(~ok)[0][-1])
            settled = float(ts[last_bad] - start) if last_bad + 1 < len(ts) else math.inf
        late = err[ts >= start + limit]
        worst = float(np.nanmax(late)) if np.isfinite(late).any() else math.nan
        # a step no longer than the limit cannot show that the speed stays in the band
        out.append(StepVerdict(float(start), float(target), float(band), settled, worst,
                               float(limit), settled <= limit and stop - start > limit))
    return out


__all__ = ["PROGRAM_SPEEDS", "ROTOR_PROGRAM_SPEEDS", "ROTOR_HOLD", "TOLERANCE", "SETTLE", "SETTLE_OFF", "SAMPLE_RATE", "program",
           "target_at", "ScheduleRun", "run_schedule", "StepVerdict", "judge", "step_of"]
