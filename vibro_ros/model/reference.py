"""Reference solver: the same hybrid system on scipy.integrate.solve_ivp with terminal events.

Slow and accurate (DOP853, rtol 1e-10 by default); used to validate the real-time stepper.
Its integration path is its own (adaptive steps, dense output, scipy's event location); it
evaluates the kernel's scalar forces, rates and switching functions (:mod:`physics`) and
applies the same transition rules (:mod:`events`): one model, two integrators.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from vibro_ros.exceptions import SimulationError, WellPosednessError
from vibro_ros.model import layout as L
from vibro_ros.model.analysis import check_well_posed
from vibro_ros.model.events import contact_mode, settle, transition
from vibro_ros.model.lanes import OK_OUTCOME, Outcome, lane_parameters, outcome
from vibro_ros.model.params import Params
from vibro_ros.model.physics import (derivative, forces_at, gravity_energy, kinetic_energy,
                                     spring_energy, start_ground, switching_at)
from vibro_ros.model.state import EnergyLedger, Mode

# Events closer together than this are one chattering cluster; more than MAX_ZENO such
# events in a row stop the solve with a failure status instead of looping.
ZENO_INTERVAL = 1e-12
MAX_ZENO = 50
STATE_SIZE = L.NS


@dataclass(frozen=True)
class SwitchEvent:
    """One mode switch of the reference solution.

    Attributes
    ----------
    t : float
        Time of the switch [s].
    index : int
        The switching function that fired (a ``layout.G_*`` slot).
    before, after : Mode
        The feet's mode before and after it.
    """

    t: float
    index: int
    before: Mode
    after: Mode


@dataclass(frozen=True)
class ReferenceResult:
    """Result of :func:`solve_reference`, shaped like scipy's OdeResult.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output times [s].
    s : ndarray, shape (n, layout.NS)
        Hybrid state at ``t``, one row per time, columns the layout slots (x1, y1 [m],
        vx1, vy1 [m/s], xf, zf [m], vxf, vzf [m/s], energy quadratures [J]), as
        ``BatchStepper.s`` and ``Stepper.s``.
    mode : ndarray of int, shape (n,)
        The feet's Mode codes at ``t``.
    events : tuple of SwitchEvent
        Every switch, in order.
    ledger : EnergyLedger
        Energy ledger at the final time [J].
    outcome : Outcome
        How the solve ended.
    nfev : int
        Right-hand-side evaluations.
    mode_time : dict of str to float
        Time spent in each feet mode [s], by Mode name.
    """

    t: np.ndarray
    s: np.ndarray
    mode: np.ndarray
    events: tuple[SwitchEvent, ...]
    ledger: EnergyLedger
    outcome: Outcome
    nfev: int
    mode_time: dict[str, float] = field(default_factory=dict)

    @property
    def status(self) -> int:
        """int: 0 success, -1 failure (scipy's convention)."""
        return 0 if self.outcome.ok else -1

    @property
    def message(self) -> str:
        """str: the outcome's message, or "reached the final time"."""
        return self.outcome.message or "reached the final time"

    @property
    def success(self) -> bool:
        """bool: the solve reached the final time."""
        return self.outcome.ok


class _Painleve(SimulationError):
    def __init__(self, t: float) -> None:
        super().__init__(f"indeterminate slip at t = {t:.9f} s")
        self.t = t


def _rhs(M, P, A, fx, fy):
    def fun(t: float, s: np.ndarray) -> np.ndarray:
        out = np.empty(L.NS)
        if derivative(t, s, M, P, A, fx, fy, out) != 0.0:
            raise _Painleve(t)
        return out
    return fun


def _event(M, P, A, fx, fy, index: int):
    G = np.empty(L.NG)

    def g(t: float, s: np.ndarray) -> float:
        switching_at(t, s, M, P, A, fx, fy, G)
        return G[index]
    g.terminal = True
    g.direction = -1.0
    return g


def _past(sol, t_ev: float, s: np.ndarray, index: int, M, P, A, fx, fy, G):
    """The state just past the located switch, where its function is < 0 (as the stepper
    takes it), from the dense output: scipy's root may lie on either side by rounding."""
    for dt in (0.0, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10):
        s_try = s if dt == 0.0 else sol.sol(t_ev + dt)
        switching_at(t_ev + dt, s_try, M, P, A, fx, fy, G)
        if G[index] < 0.0:
            return t_ev + dt, np.array(s_try)
    return t_ev, s


def solve_reference(params: Params, duration: float, *, t_eval: np.ndarray | None = None,
                    external_force: tuple[float, float] = (0.0, 0.0), method: str = "DOP853",
                    rtol: float = 1e-10, atol: float = 1e-12, max_step: float = 2e-3,
                    initial: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
                    ) -> ReferenceResult:
    """Solve the hybrid model with scipy's solve_ivp and terminal events (slow, accurate).

    Parameters
    ----------
    params : Params
        The parameter set (refused as the Stepper refuses it).
    duration : float
        End time [s], > 0; the solve starts at t = 0.
    t_eval : array_like, shape (n,), optional
        Increasing output times in [0, duration] [s] (default: 0 and ``duration``).
    external_force : tuple of float, shape (2,)
        Constant (fx, fy) on the body [N], paper axes.
    method : str
        solve_ivp's method.
    rtol, atol : float
        solve_ivp's relative and absolute tolerances.
    max_step : float
        Largest step [s]: keeps trial stages near the solution (a wild trial step could
        leave the geometry where the slip law is undefined); far below the excitation period.
    initial : tuple of float, shape (4,)
        Start offset and velocity of the body (x, y [m], vx, vy [m/s]), feet at rest.

    Returns
    -------
    ReferenceResult
        The solution at ``t_eval``; a failure is its ``outcome`` (never raised).

    Raises
    ------
    ValueError
        For a duration or ``t_eval`` out of range.
    WellPosednessError
        The rest state is not stable (unless ``params.allow_unstable``).
    """
    if not duration > 0.0:
        raise ValueError(f"duration must be > 0 s, got {duration!r}")
    report = check_well_posed(params)
    if not report.ok and not params.allow_unstable:
        raise WellPosednessError(report.message)
    P = lane_parameters(params, 1e-3)
    fx, fy = float(external_force[0]), float(external_force[1])
    t_eval = np.linspace(0.0, duration, 2) if t_eval is None else np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or np.any(np.diff(t_eval) < 0) or t_eval[0] < 0 or t_eval[-1] > duration:
        raise ValueError("t_eval must be increasing times within [0, duration]")
    s = np.zeros(L.NS)
    s[:4] = initial
    M = np.zeros(L.NM, dtype=np.int64)
    A = np.zeros(L.NA)
    start_ground(s, M, P, A)
    M[L.FEET] = contact_mode(0.0, s, M, P, A, fx, fy)
    F = forces_at(0.0, s, M, P, A, fx, fy)
    initial = kinetic_energy(s, P) + spring_energy(s, M, P, F) + gravity_energy(s, P)
    G = np.empty(L.NG)
    t = 0.0
    out_s = np.full((len(t_eval), L.NS), np.nan)
    out_mode = np.full(len(t_eval), -1, dtype=int)
    events: list[SwitchEvent] = []
    mode_time = {m.name: 0.0 for m in Mode}
    nfev = 0
    zeno = 0
    result = OK_OUTCOME
    while t < duration:
        switching_at(t, s, M, P, A, fx, fy, G)
        armed = [i for i in range(L.NG) if math.isfinite(G[i])]
        evs = [_event(M, P, A, fx, fy, i) for i in armed]
        try:
            sol = solve_ivp(_rhs(M, P, A, fx, fy), (t, duration), s, method=method, rtol=rtol,
                            atol=atol, events=evs, dense_output=True, max_step=max_step)
        except _Painleve as exc:
            result = outcome(L.ERR_PAINLEVE, exc.t, int(M[L.FEET]))
            break
        nfev += sol.nfev
        if sol.status == -1:
            result = Outcome("solver", t, sol.message)
            break
        t_stop = sol.t[-1]
        sel = (t_eval >= t) & (t_eval <= t_stop)
        if np.any(sel):
            out_s[sel] = sol.sol(t_eval[sel]).T
            out_mode[sel] = int(M[L.FEET])
        mode_time[Mode(int(M[L.FEET])).name] += t_stop - t
        if np.any(sol.y[1] - sol.y[5] + P[L.H] <= 0.0):
            result = outcome(L.ERR_INVERTED, t, int(M[L.FEET]))
            break
        if sol.status == 0:
            s = sol.y[:, -1].copy()
            t = duration
            break
        fired = [(te[0], k) for k, te in enumerate(sol.t_events) if len(te)]
        t_ev, k = min(fired)
        s = np.array(sol.y_events[k][0])
        zeno = zeno + 1 if t_ev - t < ZENO_INTERVAL else 0
        if zeno > MAX_ZENO:
            result = Outcome("chattering", float(t_ev),
                             f"chattering mode switches at t = {t_ev:.12g} s")
            break
        before = Mode(int(M[L.FEET]))
        index = armed[k]
        t_ev, s = _past(sol, float(t_ev), s, index, M, P, A, fx, fy, G)
        code = transition(float(t_ev), s, M, P, A, fx, fy, index)
        if code == L.OK:
            code, _ = settle(float(t_ev), s, M, P, A, fx, fy, G, L.MAX_EVENTS_PER_STEP)
        if code != L.OK:
            result = outcome(code, float(t_ev), int(before))
            break
        events.append(SwitchEvent(float(t_ev), index, before, Mode(int(M[L.FEET]))))
        t = float(t_ev)
    F = forces_at(t, s, M, P, A, fx, fy)
    ledger = EnergyLedger(work_in=float(s[8]), kinetic=kinetic_energy(s, P),
                          spring=spring_energy(s, M, P, F), gravity=gravity_energy(s, P),
                          damper_loss=float(s[9]), friction_loss=float(s[10]),
                          impact_loss=float(A[L.IMPACT]), stop_loss=float(s[11]),
                          ground_loss=float(s[12]), initial=float(initial))
    return ReferenceResult(t_eval, out_s, out_mode, tuple(events), ledger, result, nfev, mode_time)
