"""Real-time stepper: fixed physics periods, RK4 inside each smooth mode, exact mode switches.

Each ``step()`` advances one period (default 1 ms). Within it the current mode is integrated
with the classical 4th-order Runge-Kutta method; when a switching function goes from >= 0 to < 0 the
switch instant is bracketed by the Illinois (modified regula falsi) method on RK4 sub-steps
from the period's start until the bracket is shorter than ``EVENT_TOLERANCE``, the state is
taken at the bracket's far side, and integration restarts in the new mode. Work per period
is bounded by ``MAX_EVENTS_PER_STEP`` (more switches in one period stop the run with a
SimulationError rather than break the friction law). No regularization: in STICK the feet velocity is 0.
"""

from __future__ import annotations

from typing import Callable, Sequence

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model.analysis import check_period, check_well_posed
from vibro_ros.model.dynamics import (FLIGHT, STATE_SIZE, STICK, SWITCH_NAMES, FlightShape,
                                      SuspensionDynamics)
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import EnergyLedger, Mode, State

EVENT_TOLERANCE = 1e-10      # switch instants are bracketed to this width [s] (spec: <= 1e-9)
MAX_EVENTS_PER_STEP = 16     # mode switches allowed in one period; one more raises SimulationError
ROOT_ITERATIONS = 100        # Illinois iterations per switch (converges in ~10)


def rk4(fun: Callable, t: float, s: Sequence[float], h: float,
        k1: Sequence[float] | None = None) -> list[float]:
    """One classical Runge-Kutta step of ``ds/dt = fun(t, s)`` of size ``h`` [s];
    ``k1`` = fun(t, s) when the caller already has it."""
    if k1 is None:
        k1 = fun(t, s)
    half = 0.5 * h
    k2 = fun(t + half, [a + half * b for a, b in zip(s, k1)])
    k3 = fun(t + half, [a + half * b for a, b in zip(s, k2)])
    k4 = fun(t + h, [a + h * b for a, b in zip(s, k3)])
    sixth = h / 6.0
    return [a + sixth * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(s, k1, k2, k3, k4)]


def find_switch(g: Callable[[float], float], g_lo: float, g_hi: float, h: float,
                tolerance: float = EVENT_TOLERANCE) -> float:
    """Smallest-bracket root of ``g`` on (0, h] with ``g(0) = g_lo >= 0 > g(h) = g_hi``.

    Returns the bracket's right end (where ``g < 0``), so that the state there is just past
    the switch. Illinois method: superlinear, never leaves the bracket.
    """
    lo, hi = 0.0, h
    side = 0
    for _ in range(ROOT_ITERATIONS):
        if hi - lo <= tolerance:
            break
        mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        # Keep the trial point strictly inside so the bracket always shrinks.
        width = hi - lo
        mid = min(max(mid, lo + 0.01 * tolerance), hi - 0.01 * tolerance)
        if width < 4.0 * tolerance:
            mid = 0.5 * (lo + hi)
        gm = g(mid)
        if gm >= 0.0:
            lo, g_lo = mid, gm
            if side == 1:
                g_hi *= 0.5
            side = 1
        else:
            hi, g_hi = mid, gm
            if side == -1:
                g_lo *= 0.5
            side = -1
    return hi


class Stepper:
    """Advances the suspension model in fixed periods (the real-time driver of the model).

    Parameters
    ----------
    params : the parameter set; refused with WellPosednessError if the rest state is not
        stable unless ``params.allow_unstable``.
    period : physics period [s] (default 1 ms).
    """

    def __init__(self, params: Params, period: float = 1e-3) -> None:
        if not (isinstance(period, (int, float)) and 0.0 < period <= 0.1):
            raise ValueError(f"period must be in (0, 0.1] s, got {period!r}")
        for report in (check_well_posed(params), check_period(params, period)):
            if not report.ok and not params.allow_unstable:
                raise WellPosednessError(report.message)
        self.params = params
        self.period = float(period)
        self.dynamics = SuspensionDynamics(params)
        self._hinge_height = self.dynamics.geometry.h
        self.reset()

    # ----------------------------------------------------------------- control
    def reset(self, *, x: float = 0.0, y: float = 0.0, vx: float = 0.0, vy: float = 0.0) -> State:
        """Back to rest (or to a body offset [m] / velocity [m/s] with the feet at rest)."""
        self._steps = 0
        self._t = 0.0
        self._s = [x, y, vx, vy] + [0.0] * (STATE_SIZE - 4)
        self._shape: FlightShape | None = None
        self._jump_loss = 0.0
        self._fext = (0.0, 0.0)
        self._g = None
        self._f_end, self._f_end_force = None, None
        self._mode = self.dynamics.contact_mode(0.0, self._s, 0.0, 0.0)
        if self._mode is FLIGHT:
            raise SimulationError(f"the initial state (x={x}, y={y}, vx={vx}, vy={vy}) has no "
                                  "ground contact")
        self._state = self._record(0)
        return self._state

    def set_excitation(self, excitation: Excitation) -> None:
        """Replace the built-in generator from the next step on (the model stays as it is)."""
        if not isinstance(excitation, Excitation):
            raise TypeError(f"excitation must be an Excitation, got {excitation!r}")
        self.params = self.params.replace(excitation=excitation)
        self.dynamics.excitation = excitation
        self._f_end = None  # it holds the old generator's force

    @property
    def state(self) -> State:
        """The state after the last step (or the reset)."""
        return self._state

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def time(self) -> float:
        """Simulated time [s]: an integer number of periods since the reset."""
        return self._t

    def step(self, force_ext: tuple[float, float] = (0.0, 0.0), *, record: bool = True) -> State | None:
        """Advance one period with the external force ``force_ext`` = (fx, fy) [N] on the body
        (paper axes), held constant over the period. Returns the new State (None when
        ``record`` is False, for batch runs that read ``state`` only at the end)."""
        fx, fy = float(force_ext[0]), float(force_ext[1])
        dyn = self.dynamics
        t = self._t
        t_end = (self._steps + 1) * self.period
        s = self._s
        mode = self._mode
        shape = self._shape
        g0 = self._g
        # First-same-as-last: the forces at the end of the last period are this period's first
        # RK4 stage when the commanded force is unchanged (same arithmetic, same bits).
        f_start = self._f_end if self._f_end_force == (fx, fy) else None
        f_end = None
        events = 0
        jump_loss = 0.0  # committed with the state at the end, so an error leaves both as they were
        while True:
            h = t_end - t
            if h <= 0.0:
                break
            fun = _bind(dyn.derivative, mode, fx, fy, shape)
            k1 = None if f_start is None else dyn.rates(s, mode, f_start)
            s_new = rk4(fun, t, s, h, k1)
            f_end = dyn.forces(t_end, s_new, mode, fx, fy, shape)
            if events >= MAX_EVENTS_PER_STEP:
                # Finishing the period without switches would break the friction law, and
                # looping on would never end: stop, saying where (the state stays as it was).
                raise SimulationError(
                    f"chattering: {events} mode switches within one period at t = {t:.9f} s "
                    f"(now {mode.name}); the massless-feet idealization grazes lift-off here: "
                    "set foot_mass > 0 or lower the excitation")
            if g0 is None:
                g0 = dyn.switching(t, s, mode, fx, fy, shape)
            g1 = dyn.switching_from(s_new, mode, f_end)
            crossed = [i for i, (a, b) in enumerate(zip(g0, g1)) if a >= 0.0 > b]
            if not crossed:
                s, t, g0 = s_new, t_end, g1
                break
            f_start = f_end = None
            best_h, best_i = h, crossed[0]
            for i in crossed:
                def g_i(theta: float, i=i) -> float:
                    return dyn.switching(t + theta, rk4(fun, t, s, theta), mode, fx, fy, shape)[i]
                theta = find_switch(g_i, g0[i], g1[i], h)
                if theta < best_h:
                    best_h, best_i = theta, i
            s_event = rk4(fun, t, s, best_h)
            t = t + best_h
            event = SWITCH_NAMES[mode][best_i]
            mode, s, new_shape, loss = dyn.transition(t, s_event, mode, event, fx, fy, shape)
            shape = new_shape if mode is FLIGHT else None
            jump_loss += loss
            g0 = None
            events += 1
        if s[1] - s[5] + self._hinge_height <= 0.0:
            raise SimulationError(
                f"the suspension bottomed out at t = {t_end:.6f} s: hinge D reached the feet's hinge "
                f"line (y1 - zf = {s[1] - s[5]:.6g} m); the excitation is too large for the legs")
        self._steps += 1
        self._t = t_end
        self._fext = (fx, fy)
        self._jump_loss += jump_loss
        self._s = s
        self._mode = mode
        self._shape = shape
        # Switching values depend on the state alone (not on time or the excitation), so the
        # values at the end of this period are the next period's starting values.
        self._g = g0
        self._f_end, self._f_end_force = f_end, (fx, fy)
        if record:
            self._state = self._record(events)
            return self._state
        return None

    def _record(self, events: int) -> State:
        dyn = self.dynamics
        s, mode, shape = self._s, self._mode, self._shape
        fx, fy = self._fext
        f = self._f_end if self._f_end is not None else dyn.forces(self._t, s, mode, fx, fy, shape)
        d = dyn.rates(s, mode, f)
        ledger = EnergyLedger(
            work_in=s[8], kinetic=dyn.kinetic_energy(s),
            spring=dyn.spring_energy_from(f),
            gravity=dyn.gravity_energy(s), damper_loss=s[9], friction_loss=s[10],
            impact_loss=self._jump_loss)
        limit = self.params.mu_s * f.normal
        utilization = abs(f.friction) / limit if limit > 0.0 else 0.0
        return State(
            t=self._t, x=s[0], y=s[1], vx=s[2], vy=s[3], ax=d[2], ay=d[3],
            feet_x=s[4], feet_z=s[5], feet_vx=f.slip if mode is not STICK else 0.0, mode=mode,
            normal_force=f.normal, friction_force=f.friction, friction_utilization=utilization,
            leg_lengths=(f.l1, f.l2), leg_forces=(f.s1, f.s2), excitation=(f.f1x, f.f1y),
            external=(fx, fy), energy=ledger, events=events)


def _bind(derivative: Callable, mode: Mode, fx: float, fy: float, shape: FlightShape | None):
    def fun(t: float, s: Sequence[float]) -> list[float]:
        return derivative(t, s, mode, fx, fy, shape)
    return fun


__all__ = ["Stepper", "rk4", "find_switch", "EVENT_TOLERANCE", "MAX_EVENTS_PER_STEP"]
