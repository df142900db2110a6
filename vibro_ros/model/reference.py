"""Reference solver: the same hybrid system on scipy.integrate.solve_ivp with terminal events.

Slow and accurate (DOP853, rtol 1e-10 by default); used to validate the real-time stepper.
Each smooth mode is integrated until one of its switching functions (the same plain
functions the stepper uses) crosses zero downward; the transition rules are shared too.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model.analysis import check_well_posed
from vibro_ros.model.dynamics import FLIGHT, STATE_SIZE, SWITCH_NAMES, SuspensionDynamics
from vibro_ros.model.params import Params
from vibro_ros.model.state import EnergyLedger, Mode

# Events closer together than this are one chattering cluster; more than MAX_ZENO such
# events in a row stop the solve with a failure status instead of looping.
ZENO_INTERVAL = 1e-12
MAX_ZENO = 50


@dataclass(frozen=True)
class SwitchEvent:
    """One mode switch: time [s], the switching function that fired, modes before/after."""

    t: float
    name: str
    before: Mode
    after: Mode


@dataclass(frozen=True)
class ReferenceResult:
    """Result of :func:`solve_reference`, shaped like scipy's OdeResult.

    t : (n,) output times [s];  s : (n, STATE_SIZE) hybrid state (layout in dynamics.py)
    mode : (n,) Mode codes at ``t``;  events : every mode switch, in order
    ledger : energy ledger at the final time;  status : 0 success, -1 failure
    message : solver message;  nfev : right-hand-side evaluations
    """

    t: np.ndarray
    s: np.ndarray
    mode: np.ndarray
    events: tuple[SwitchEvent, ...]
    ledger: EnergyLedger
    status: int
    message: str
    nfev: int
    mode_time: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == 0


def _event(dyn: SuspensionDynamics, mode: Mode, index: int, fx: float, fy: float, shape):
    def g(t: float, s: np.ndarray) -> float:
        return dyn.switching(t, s, mode, fx, fy, shape)[index]
    g.terminal = True
    g.direction = -1.0
    return g


def solve_reference(params: Params, duration: float, *, t_eval: np.ndarray | None = None,
                    force_ext: tuple[float, float] = (0.0, 0.0), method: str = "DOP853",
                    rtol: float = 1e-10, atol: float = 1e-12, max_step: float = 2e-3,
                    initial: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
                    ) -> ReferenceResult:
    """Solve the hybrid model from rest (or a body offset/velocity ``initial`` = (x, y, vx, vy))
    over [0, duration] s with a constant external force ``force_ext`` [N].

    ``max_step`` [s] keeps trial stages near the solution (a wild trial step could leave the
    geometry where the slip law is undefined); it is far below the excitation period.
    """
    if not duration > 0.0:
        raise ValueError(f"duration must be > 0 s, got {duration!r}")
    report = check_well_posed(params)
    if not report.ok and not params.allow_unstable:
        raise WellPosednessError(report.message)
    dyn = SuspensionDynamics(params)
    fx, fy = float(force_ext[0]), float(force_ext[1])
    t_eval = np.linspace(0.0, duration, 2) if t_eval is None else np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or np.any(np.diff(t_eval) < 0) or t_eval[0] < 0 or t_eval[-1] > duration:
        raise ValueError("t_eval must be increasing times within [0, duration]")
    s = np.array(list(initial) + [0.0] * (STATE_SIZE - 4))
    mode = dyn.contact_mode(0.0, s, fx, fy)
    shape = None
    t = 0.0
    out_s = np.full((len(t_eval), STATE_SIZE), np.nan)
    out_mode = np.full(len(t_eval), -1, dtype=int)
    events: list[SwitchEvent] = []
    mode_time = {m.name: 0.0 for m in Mode}
    jump_loss = 0.0
    nfev = 0
    zeno = 0
    status, message = 0, "reached the final time"
    while t < duration:
        m, sh = mode, shape
        fun = lambda tt, ss, m=m, sh=sh: dyn.derivative(tt, ss, m, fx, fy, sh)  # noqa: E731
        evs = [_event(dyn, mode, i, fx, fy, shape) for i in range(len(SWITCH_NAMES[mode]))]
        sol = solve_ivp(fun, (t, duration), s, method=method, rtol=rtol, atol=atol,
                        events=evs, dense_output=True, max_step=max_step)
        nfev += sol.nfev
        if sol.status == -1:
            status, message = -1, sol.message
            break
        t_stop = sol.t[-1]
        sel = (t_eval >= t) & (t_eval <= t_stop)
        if np.any(sel):
            out_s[sel] = sol.sol(t_eval[sel]).T
            out_mode[sel] = int(mode)
        mode_time[mode.name] += t_stop - t
        if np.any(sol.y[1] - sol.y[5] + dyn.geometry.h <= 0.0):
            status, message = -1, "the suspension bottomed out (hinge D reached the hinge line)"
            break
        if sol.status == 0:
            s = sol.y[:, -1]
            t = duration
            break
        fired = [(te[0], i) for i, te in enumerate(sol.t_events) if len(te)]
        t_ev, index = min(fired)
        s_ev = sol.y_events[index][0]
        zeno = zeno + 1 if t_ev - t < ZENO_INTERVAL else 0
        if zeno > MAX_ZENO:
            status, message = -1, f"chattering mode switches at t = {t_ev:.12g} s"
            break
        name = SWITCH_NAMES[mode][index]
        try:
            new, s_list, shape, loss = dyn.transition(t_ev, list(s_ev), mode, name, fx, fy, shape)
        except SimulationError as exc:
            status, message = -1, str(exc)
            break
        jump_loss += loss
        events.append(SwitchEvent(float(t_ev), name, mode, new))
        mode = new
        s = np.array(s_list)
        t = float(t_ev)
    f = dyn.forces(t, s, mode, fx, fy, shape)
    ledger = EnergyLedger(work_in=float(s[8]), kinetic=dyn.kinetic_energy(s),
                          spring=dyn.spring_energy_from(f), gravity=dyn.gravity_energy(s),
                          damper_loss=float(s[9]), friction_loss=float(s[10]), impact_loss=jump_loss)
    return ReferenceResult(t_eval, out_s, out_mode, tuple(events), ledger, status, message, nfev,
                           mode_time)
