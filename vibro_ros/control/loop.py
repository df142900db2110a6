"""The feedback loop: the measured mean speed over whole excitation periods, and a PI loop on
the speed requested from the planner, so that the robot tracks a target speed when the real
robot (its friction, say) differs from the map's.

Pure and deterministic: no clock of its own. The caller passes the time of each odometry
sample (the sim time under use_sim_time) and the position.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from vibro_ros.control.estimator import JUMP_SPEED, SpeedEstimator, whole_periods
from vibro_ros.control.gait import Gait, wrap_angle as _wrap
from vibro_ros.control.planner import STALL, Plan, Planner
from vibro_ros.control.step_down import BRAKE, BRAKE_MAX, BRAKE_UNTIL, StepDown
from vibro_ros.control.twin import TwinRequest
from vibro_ros.model.params import Params

KI = 0.6            # integral gain [1/s]: request correction per second per m/s of error
# Proportional gain [-]: 0 by default: the map's feed-forward is the proportional action, and
# the measured speed lags the gait by a window and carries the slow mode's ripple, which a
# proportional term only feeds back into the force.
KP = 0.0
WINDOW = 0.5        # speed window [s] when the map knows no slow period
# Force changes smaller than this [N] are not applied: each applied change is one parameter
# call on the sim (logged there); 0.5 N is well below a force step of the map's grid.
DEADBAND = 0.5
# A ramp of the shaper changes the force at most once per this fraction of an excitation
# period: on the Stepper such a staircase settles the sway as a smooth ramp does, a step per
# period does not; each change is a parameter call to the sim.
RAMP_STEP = 0.25
# The rotor loop's gains (the unbalanced exciter), on the relative force error: a PI whose
# integral time kp/ki (~0.4 s) and proportional part speed up the robot's own slow settling
# at a new rotor speed near the knee above stiction (seconds at a fixed command).
# Chosen on the Stepper over friction 0.8x/1.0x/1.2x, a zone and a +5 deg incline with the
# rotor program (docs/speed_control.md); the neighbours (kp 0.2..0.4, ki 0.5..0.9) meet fewer.
ROTOR_KP = 0.3
ROTOR_KI = 0.7
# [s] a rotor loop's wait after a target change before it integrates (settle None).
ROTOR_SETTLE = 1.0


@dataclass(frozen=True)
class LoopState:
    """What the loop did at its last update: target and measured speed [m/s] (measured None
    until a whole window is there), the speed requested from the planner [m/s], the
    integral term [m/s], and the plan."""

    target: float
    measured: float | None
    request: float
    integral: float
    plan: Plan


class SpeedLoop:
    """PI on the speed request: request = target + kp*error + integral, the planner's gait
    for the request applied.

    - The plan changes at most once per excitation period (the sim gets one parameter change
      per period at most); the integral grows by ``ki * error * dt`` at those instants, but
      only once the speed window holds no motion from before the last target change plus
      ``settle`` [s] (the gait's own transient), so the integral does not learn a transient.
    - Anti-windup: no integration in the direction that pushes a saturated plan further, and
      the request is held inside the reachable range.
    - A new target of the same sign scales the integral with it (a friction error changes the
      needed request in proportion to the speed); zero or a change of sign resets it.
    - Only the amplitude changes while the robot moves in one direction; when a plan changes
      omega, its phases are shifted so the x generator's argument is continuous.
    - With the unbalanced exciter (a rotor map) the plan is a rotor speed command: the speed
      window is whole periods of the commanded rotor speed (recomputed at each update), the
      loop updates once per :attr:`Planner.period`, no deadband applies (rotor commands are
      a steady stream, not one call per change) and no phase is shifted (the rotor's angle
      runs on by itself; the motor's lag smooths a change further). The loop is a PI on the
      relative force error e = (F(target) - F(measured)) / F(target), F the map's force for a
      speed (a stuck robot counts as the knee's toe): force = F(target) * (1 + c + kp*e),
      c += ki*e*dt. Friction off the map, a zone or an incline move the knee of the speed
      over the rotor speed (stiction's threshold) by a force in proportion to it: if the
      robot is the map with its forces scaled, e is exactly the scale error, so the loop gain
      is one however steep the knee (a correction of the speed request through the knee
      would see gains from 0 to ~10). c carries over to a new target of the same sign;
      ``request`` is the map's speed at the applied force; ``integral`` its excess over the
      target.

    Parameters
    ----------
    planner : Planner
    kp : float or None
        Proportional gain [-] (None: KP; a rotor map: ROTOR_KP, on the relative force error).
    ki : float or None
        Integral gain [1/s] (None: KI; a rotor map: ROTOR_KI).
    settle : float or None
        Extra wait after a target change before integrating [s]; None: one speed window
        (a rotor map: ROTOR_SETTLE).
    window : float or None
        Speed window [s], rounded to whole periods of the drive family's frequency; None or 0:
        the map's slow_period (the lower natural mode rings in the walking speed; a window
        of about its period averages it out), else WINDOW.
    twin : Params or None
        A rotor loop's twin (the map's robot, :mod:`vibro_ros.control.twin`): at a step down
        to a slower target of the same sign the loop asks for the twin's rotor speed
        (:meth:`take_twin_request`; the driver answers with :meth:`answer_twin`), brakes
        (BRAKE) until the speed nears the target, then holds the twin's rotor speed as its
        correction (:class:`~vibro_ros.control.step_down.StepDown`). None: no twin, the
        correction carried as above.
    """

    def __init__(self, planner: Planner, *, kp: float | None = None, ki: float | None = None,
                 settle: float | None = None, window: float | None = None,
                 twin: Params | None = None) -> None:
        rotors = planner.rotors is not None
        kp = (ROTOR_KP if rotors else KP) if kp is None else kp
        ki = (ROTOR_KI if rotors else KI) if ki is None else ki
        if window is None or window == 0.0:
            slow = planner.speed_map.slow_period
            window = slow if math.isfinite(slow) else WINDOW
        for name, v in (("kp", kp), ("ki", ki), ("window", window)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        self.planner = planner
        self.kp, self.ki = float(kp), float(ki)
        period = planner.period
        self.period = period
        self.span = float(window)
        # moving: whole excitation periods; stopped: one period of the slow mode, the free
        # sway of the body on its stuck feet (no excitation period then)
        self.window = whole_periods(period, window)
        slow = planner.speed_map.slow_period
        self.stop_window = slow if math.isfinite(slow) else self.window
        # a rotor gait's window is whole periods of its own speed: up to 1.5 spans
        longest = 1.5 * self.span if planner.rotors is not None else 0.0
        self.estimator = SpeedEstimator(max(self.window, self.stop_window, longest))
        if settle is None:
            settle = ROTOR_SETTLE if planner.rotors is not None else self.window
        self.settle = float(settle)
        self.shaper_delay = slow if math.isfinite(slow) else 0.0
        self.twin = twin if planner.rotors is not None else None
        self.step = StepDown()
        self.reset()

    def reset(self) -> None:
        """Forget everything (stopped, no integral, no samples)."""
        self.estimator.clear()
        self._target = 0.0
        self._integral = 0.0
        self._correction = 0.0    # a rotor loop's relative force correction [-]
        self._changed = -math.inf
        self._last_update = -math.inf
        self._plan = self.planner.plan(0.0)
        self._raw_omega = self._plan.gait.omega
        self._shift = 0.0
        # (since [s], plan): the plans of the last slow period, for the shaper
        self._history: list[tuple[float, Plan]] = [(-math.inf, self._plan)]
        self._applied = self._plan
        self._applied_at = -math.inf
        self._state = LoopState(0.0, None, 0.0, 0.0, self._plan)
        self.step.recorder.clear()
        self.step.end()

    @property
    def state(self) -> LoopState:
        return self._state

    @property
    def braking(self) -> bool:
        """A step down's brake is on (see ``twin``)."""
        return self.step.braking

    def take_twin_request(self) -> TwinRequest | None:
        """The pending question for the twin (once; None if there is none; target None: a
        fit only, the prior of the next question, not to be answered)."""
        return self.step.take_request()

    def answer_twin(self, target: float, omega: float | None) -> None:
        """The twin's rotor speed [rad/s] for ``target`` [m/s]; ignored unless the loop is
        still on that target's step. None (the twin has none): the step goes on as without
        a twin (no brake, the carried correction, the integral from now)."""
        if self.step.target is None or target != self.step.target:
            return
        now, measured = self.estimator.last_time, self._state.measured
        if omega is None:
            self.step.end()
            self._changed = now
        else:
            self.step.answer(now, Gait.of_rotors(self.planner.rotors, omega).force, measured)
            if not self.step.braking:
                self._hold(now)
        self._replan_rotors(measured)

    def _start_step(self, t: float, old: float, target: float) -> None:
        """A target change: a step down with the twin starts braking and asks the twin."""
        self.step.end()
        if self.twin is None:
            return
        if not (old * target > 0.0 and abs(target) < abs(old)):
            self.step.ask_prior()
            return
        lo, hi = self.planner.reachable
        fam = self.planner.family(target)
        if fam is not None and lo <= target <= hi:
            guess = fam.unit.scaled(fam.force_for(target) * (1.0 + self._correction)).omega
            self.step.start(t, target, guess)

    def _hold(self, t: float) -> None:
        """The brake is over: the twin's rotor speed (if in) becomes the correction; the
        integral waits ``settle`` from here."""
        self.step.braking = False
        if self.step.force is not None:
            fam = self.planner.family(self._target)
            self._correction = self.step.force / fam.force_for(self._target) - 1.0
        self._changed = t

    def update(self, t: float, x: float, target: float, now: float | None = None) -> Plan:
        """One odometry sample (time ``t`` [s], position ``x`` [m]) and the current target
        speed [m/s] -> the plan to apply (the same object while nothing changes). ``now``
        [s, the same clock]: when the plan goes out (default ``t``; a measurement's latency
        makes it later), so that the twin's history holds each command when it acted."""
        if not math.isfinite(target):
            raise ValueError(f"target must be a finite speed in m/s, got {target!r}")
        if t < self.estimator.last_time:
            self.reset()                                  # the clock went back
        self.estimator.add(t, x)
        measured = self.estimator.speed(self._window_of(self._applied.gait
                                                        if self._plan.gait.rotors is not None
                                                        else self._plan.gait))
        if target != self._target:
            old = self._target
            same_way = old * target > 0.0
            self._integral = self._integral * target / old if same_way else 0.0
            self._correction = self._correction if same_way else 0.0
            self._target = float(target)
            self._changed = t
            self._last_update = t
            self._start_step(t, old, self._target)
            self._replan(t, measured, 0.0)
        elif t - self._last_update >= self.period - 1e-9:
            # a gap in the samples (lost messages) integrates at most two periods' worth
            dt = min(t - self._last_update, 2.0 * self.period)
            self._last_update = t
            error = 0.0
            if self.step.brake_over(t, measured):
                self._hold(t)
            if target != 0.0 and measured is not None and not self.step.braking:
                error = target - measured
                if t - self.window >= self._changed + self.settle:
                    push = error * (1.0 if target > 0 else -1.0)
                    blocked = self._plan.saturated and push > 0.0
                    if not blocked and self.planner.rotors is not None:
                        self._correction += self.ki * dt * self._force_error(target, measured)
                    elif not blocked:
                        self._integral += self.ki * error * dt
            self._replan(t, measured, error if measured is not None else 0.0)
        else:
            self._state = LoopState(self._target, measured, self._state.request,
                                    self._integral, self._plan)
        applied = self._shaped(t)
        self._state = dataclasses.replace(self._state, plan=applied)
        if self.twin is not None:
            self.step.recorder.add(t, x, applied.gait.omega, t if now is None else max(now, t))
        return applied

    def _window_of(self, gait: Gait) -> float:
        """The speed window [s] while ``gait`` runs (see the class docstring)."""
        if gait.is_stop:
            return self.stop_window
        if gait.rotors is None:
            return self.window
        return min(whole_periods(gait.period, self.span), self.estimator.window)

    def _shaped(self, t: float) -> Plan:
        """The plan to apply at ``t``: the planned force shaped against the slow mode, a
        linear ramp over one slow period (the planned force averaged over the last slow
        period: a boxcar of that length has no content at the mode's frequency and its
        harmonics; unlike a two-impulse ZV shaper it also does not rely on the mode's exact
        frequency, which stick-slip shifts, and it leaves much less sway on the slow gaits
        where the body's sway hardly decays, leg 1 being undamped), within one family (its
        stop gait included: a start ramps up too); a stop, a change of family or a map
        without a slow period get the plan at once."""
        if not self._history or self._history[-1][1] is not self._plan:
            self._history.append((t, self._plan))
        start = t - self.shaper_delay
        while len(self._history) > 1 and self._history[1][0] <= start:
            self._history.pop(0)
        raw = self._plan
        key = raw.gait.drive
        same = all(p.gait.drive == key for _, p in self._history)
        # a step down with the twin ramps into its brake but holds at once: the hold starts
        # when the speed nears the target (on the Stepper a ramped hold overshoots the band)
        if (raw.gait.is_stop or len(self._history) == 1 or not same or self.shaper_delay <= 0.0
                or (self.step.target is not None and not self.step.braking)):
            applied = raw
        else:
            # the history's first entry is the plan in force at the window's start
            begin = max(start, self._history[0][0])
            force = self._history[0][1].gait.force
            if t > begin:
                ends = [since for since, _ in self._history[1:]] + [t]
                force = sum(plan.gait.force * (end - max(since, begin))
                            for (since, plan), end in zip(self._history, ends)) / (t - begin)
            if abs(force - raw.gait.force) < 1e-9:
                applied = raw
            else:
                fam = self.planner.family(self._target)
                speed = fam.speed_at(force) if fam is not None else raw.speed
                applied = Plan(raw.gait.scaled(force), speed, raw.saturated, raw.reason)
        cur = self._applied
        # a change of force within the family (not a stop, a start or a change of family)
        within = (not applied.gait.is_stop and not cur.gait.is_stop
                  and applied.gait.drive == cur.gait.drive)
        small = (within and applied.gait.rotors is None
                 and abs(applied.gait.force - cur.gait.force) < DEADBAND
                 and applied.saturated == cur.saturated)
        ramping = within and t - self._applied_at < RAMP_STEP * self.period - 1e-9
        if applied != cur and not small and not ramping:
            self._applied = applied
            self._applied_at = t
        return self._applied

    def _force_error(self, target: float, measured: float) -> float:
        """(F(target) - F(measured)) / F(target) [-] on the map (see the class docstring)."""
        fam = self.planner.family(target)
        sign = 1 if target > 0 else -1
        base = fam.force_for(target)
        # a stuck robot (0) counts as the knee's toe: the map's force where walking starts
        got = fam.force_for(sign * max(sign * measured, STALL))
        return (base - got) / base if base > 0.0 else 0.0

    def _replan_rotors(self, measured: float | None) -> None:
        """A rotor loop's plan: the map's force for the target times 1 + the correction."""
        target = self._target
        lo, hi = self.planner.reachable
        fam = self.planner.family(target)
        if target == 0.0 or fam is None or not lo <= target <= hi:
            self._correction = 0.0
            self._plan = self.planner.plan(target)
            self._state = LoopState(target, measured, target, 0.0, self._plan)
            return
        base = fam.force_for(target)
        top = float(fam.force[-1])
        held = base * (1.0 + self._correction)
        self._correction = min(max(held, 0.0), top) / base - 1.0 if base > 0.0 else 0.0
        p = self.kp * self._force_error(target, measured) if measured is not None else 0.0
        wanted = base * (1.0 + self._correction + p)
        if self.step.braking:
            wanted = self.step.brake_force(held)
        force = min(max(wanted, 0.0), top)
        speed = fam.speed_at(force)
        reason = ""
        if wanted > top:
            reason = (f"the loop's force correction {100 * (wanted / base - 1):+.1f} % is held "
                      f"at the top of the map's monotone part (rotor speed "
                      f"{fam.unit.scaled(top).omega:.2f} rad/s): {self.planner.range_text()}")
        gait = fam.unit.scaled(force) if force > 0.0 else fam.unit.stopped()
        plan = Plan(gait, speed, bool(reason), reason)
        if plan != self._plan:
            self._plan = plan
        self._state = LoopState(target, measured, speed, speed - target, self._plan)

    def _replan(self, t: float, measured: float | None, error: float) -> None:
        if self.planner.rotors is not None:
            self._replan_rotors(measured)
            return
        target = self._target
        lo, hi = self.planner.reachable
        clamped = ""
        if target == 0.0 or not lo <= target <= hi:
            # stop, or a target out of reach: the planner's own answer (saturated, with its
            # reason); no correction to learn
            request = target
            self._integral = 0.0
        else:
            wanted = target + self.kp * error + self._integral
            # never the other direction, never beyond the reachable range
            request = min(max(wanted, 0.0), hi) if target > 0 else max(min(wanted, 0.0), lo)
            if request != wanted:
                clamped = (f"the loop's request {wanted:.3f} m/s (target {target:.3f} m/s + "
                           f"correction) is held at {request:.3f} m/s: {self.planner.range_text()}")
            if request == 0.0:
                request = math.copysign(1e-9, target)
            self._integral = min(max(self._integral, lo - target), hi - target)
        plan = self.planner.plan(request)
        if clamped and not plan.saturated:
            plan = Plan(plan.gait, plan.speed, True, clamped)
        gait = plan.gait
        if gait.rotors is None and gait.omega != self._raw_omega:
            # a new frequency: shift its phases so that the x generator's argument
            # omega*t + phase runs on continuously from the gait applied so far
            prev = self._plan.gait
            self._shift = _wrap(prev.omega * t + prev.x_phase - gait.omega * t - gait.x_phase)
            self._raw_omega = gait.omega
        if self._shift != 0.0:
            gait = Gait(gait.x_amplitude, gait.y_amplitude, gait.omega,
                        _wrap(gait.x_phase + self._shift), _wrap(gait.y_phase + self._shift))
            plan = Plan(gait, plan.speed, plan.saturated, plan.reason)
        if plan != self._plan:
            self._plan = plan
        self._state = LoopState(target, measured, request, self._integral, self._plan)


__all__ = ["SpeedEstimator", "SpeedLoop", "LoopState", "whole_periods", "KI", "KP", "WINDOW", "DEADBAND", "JUMP_SPEED",
           "RAMP_STEP", "ROTOR_KP", "ROTOR_KI", "ROTOR_SETTLE", "BRAKE", "BRAKE_UNTIL", "BRAKE_MAX"]
