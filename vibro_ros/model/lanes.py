"""From Params to the kernel's arrays, and from the kernel's outcome codes to records.

:func:`lane_parameters` fills one lane's parameter row (layout.P_NAMES) with the rest
geometry, the exact preloads, the end stops, the sub-steps per period and the free lengths;
:class:`Outcome` is the one typed record of how a run ended, shared by Stepper, BatchStepper
and the reference solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.model import layout as L
from vibro_ros.model.geometry import gravity_components, rest_geometry
from vibro_ros.model.ground import partition
from vibro_ros.model.physics import forces_at
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode

# Outcome kinds by code (layout.OK, ERR_*), and the reason each gives.
KINDS = ("ok", "painleve", "touchdown", "chattering", "inverted", "non_finite",
         "flight_undefined", "free_shape")
_REASONS = {
    L.ERR_PAINLEVE: "massless feet slipping: the slip velocity is indeterminate (Painleve "
                    "paradox: friction coupling overcomes the dampers' horizontal action); set "
                    "foot_mass > 0",
    L.ERR_TOUCHDOWN: "touchdown with legs pulling the feet up (no contact mode gives a normal "
                     "force >= 0; a steep leg makes the slip law of massless feet "
                     "indeterminate): set foot_mass > 0",
    L.ERR_CHATTER: f"chattering: {L.MAX_EVENTS_PER_STEP} mode switches within one period; the "
                   "massless-feet idealization grazes lift-off here: set foot_mass > 0 or lower "
                   "the excitation",
    L.ERR_INVERTED: "hinge D reached the feet's hinge line (the legs would fold through it); "
                    "the suspension bottomed out: the excitation is too large for the legs",
    L.ERR_NONFINITE: "the state became non-finite",
    L.ERR_FLIGHT: "a leg with zero stiffness carries a preload: its unloaded length is "
                  "undefined, so flight of massless feet is undefined; give it stiffness or "
                  "set foot_mass > 0",
    L.ERR_SHAPE: "the unloaded legs cannot meet over their hinges: the flight shape of "
                 "massless feet is undefined",
}


@dataclass(frozen=True)
class Outcome:
    """How a run (or a lane) ended: the one failure record of the Stepper, the BatchStepper,
    the reference solver and the node.

    Attributes
    ----------
    kind : str
        "ok", one of ``KINDS`` (e.g. "touchdown", "non_finite"), or "invalid" for a
        parameter set refused at load.
    time : float
        Start of the failed period [s] (nan when ok or refused).
    message : str
        Human-readable reason ("" when ok).
    """

    kind: str
    time: float
    message: str

    @property
    def ok(self) -> bool:
        """bool: kind == "ok"."""
        return self.kind == "ok"


OK_OUTCOME = Outcome("ok", math.nan, "")


def outcome(code: int, t: float, mode: int) -> Outcome:
    """The Outcome of kernel outcome ``code`` at time ``t`` [s] in feet mode ``mode``."""
    if code == L.OK:
        return OK_OUTCOME
    return Outcome(KINDS[code], float(t),
                   f"at t = {t:.9f} s (feet {Mode(mode).name}): {_REASONS[code]}")


def _steps(period: float, lam: float) -> int:
    return max(1, math.ceil(period * lam / L.SUBSTEP_LAMBDA_H - 1e-12))


def substeps(p: Params, period: float) -> int:
    """Equal RK4 sub-steps per period so that RK4 resolves the legs (the body on them, feet of
    mass on them): |lambda*h| <= SUBSTEP_LAMBDA_H."""
    legs_k, legs_c = p.k1 + p.k2, p.c1 + p.c2
    lam = max(math.sqrt(legs_k / p.m1), legs_c / p.m1)
    if p.foot_mass > 0.0:
        lam = max(lam, math.sqrt(legs_k / p.foot_mass), legs_c / p.foot_mass)
    return _steps(period, lam)


def stiff_step(p: Params, period: float) -> float:
    """Longest RK4 step [s] while an end stop or the floor is engaged (their stiffness on the
    feet and the body), a whole fraction of the period."""
    ks, cs = p.stop_stiffness, p.stop_damping
    # Two leg stops and the fold stop can press at once.
    legs_k, legs_c = p.k1 + p.k2 + 3.0 * ks, p.c1 + p.c2 + 3.0 * cs
    lam = max(math.sqrt((legs_k + p.ground_stiffness) / p.m1), (legs_c + p.ground_damping) / p.m1)
    if p.foot_mass > 0.0:
        lam = max(lam, math.sqrt(legs_k / p.foot_mass), legs_c / p.foot_mass)
    # The count is taken at 1 ms for shorter periods, so that the steps keep shrinking with
    # the period (a convergence study halves every step, not only the clear ones).
    return period / max(_steps(max(period, 1e-3), lam), substeps(p, period))


def fold_limit(p: Params) -> float:
    """The fold stop's limit [m]: hinge D is kept at least stop_min_ratio * h above the feet's
    hinge line (h: its rest height), so that the legs never fold flat (feet of mass with end
    stops; -inf, no fold stop, otherwise: massless feet keep the ``inverted`` outcome)."""
    if p.foot_mass > 0.0 and p.stop_stiffness > 0.0:
        return p.stop_min_ratio * rest_geometry(p).h
    return -math.inf


def lane_parameters(p: Params, period: float,
                    event_tolerance: float = L.EVENT_TOLERANCE) -> np.ndarray:
    """One lane's parameter row (NP,) for ``p`` stepped at ``period`` [s], switch instants
    bracketed to ``event_tolerance`` [s]."""
    geo = rest_geometry(p)
    ex = p.excitation
    row = np.zeros(L.NP)
    values = dict(m1=p.m1, g=p.g, k1=p.k1, k2=p.k2, c1=p.c1, c2=p.c2, mu_s=p.mu_s, mu_k=p.mu_k,
                  mf=p.foot_mass, a0x=geo.a0x, b0x=geo.b0x, h=geo.h, l10=geo.l10, l20=geo.l20,
                  p1=geo.p1, p2=geo.p2, um=L.CONTACT_TOLERANCE * p.m1 * p.g,
                  xa=ex.x.amplitude, xw=ex.x.omega, xp=ex.x.phase, xo=ex.x.offset,
                  ya=ex.y.amplitude, yw=ex.y.omega, yp=ex.y.phase, yo=ex.y.offset,
                  ks=p.stop_stiffness, cs=p.stop_damping,
                  lmin1=p.stop_min_ratio * geo.l10, lmax1=p.stop_max_ratio * geo.l10,
                  lmin2=p.stop_min_ratio * geo.l20, lmax2=p.stop_max_ratio * geo.l20,
                  kg=p.ground_stiffness, cg=p.ground_damping, clear=p.body_clearance,
                  n_sub=substeps(p, period), period=period, h_stiff=stiff_step(p, period),
                  lfold=fold_limit(p), evtol=event_tolerance)
    for i, (k, pre, l0) in enumerate(((p.k1, geo.p1, geo.l10), (p.k2, geo.p2, geo.l20))):
        if k > 0.0:
            values[f"free{i + 1}"], values[f"fk{i + 1}"] = l0 + pre / k, L.FREE_FIXED
        elif abs(pre) < 1e-9 * p.m1 * p.g:
            values[f"fk{i + 1}"] = L.FREE_KEEP
        else:
            values[f"fk{i + 1}"] = L.FREE_UNDEFINED
        if f"free{i + 1}" in values:
            # An unloaded leg of massless feet that would relax past a stop rests on it.
            lo, hi = p.stop_min_ratio * l0, p.stop_max_ratio * l0
            if p.stop_stiffness > 0.0:
                values[f"free{i + 1}"] = min(max(values[f"free{i + 1}"], lo), hi)
    gt, gn = gravity_components(p)
    values.update(gn=gn, gt=gt)
    edges, mus = partition(p.ground, p.mu_s, p.mu_k)
    values["nedges"] = len(edges)
    for name, value in values.items():
        row[L.P_NAMES.index(name)] = value
    row[L.EDGES:L.EDGES + len(edges)] = edges
    for i, (mu_s, mu_k) in enumerate(mus):
        row[L.ZMU + 2 * i], row[L.ZMU + 2 * i + 1] = mu_s, mu_k
    set_excitation_row(row, ex)
    # Rounding of the preload balance, measured with the kernel's own arithmetic, so that the
    # rest state is an exact fixed point (no creep).
    F = forces_at(0.0, np.zeros(L.NS), np.zeros(L.NM, dtype=np.int64), row, np.zeros(L.NA),
                  0.0, 0.0)
    row[L.RX] = F[0] - p.m1 * -gt if gt else F[0]
    row[L.RY] = F[1] - p.m1 * p.g if gn == p.g else F[1] - p.m1 * gn
    return row


def rotor_commands(p: Params, speeds) -> tuple[float, float]:
    """The P[WC1], P[WC2] values of rotor speed command(s) ``speeds`` [rad/s] (one for all
    rotors, or one per rotor) for ``p``'s unbalanced exciter; ValueError for a command the
    exciter refuses (no unbalanced exciter, a wrong count, not finite, past max_speed)."""
    u = p.excitation.unbalanced
    if p.excitation.model != "unbalanced":
        raise ValueError("rotor speed commands need excitation.model = unbalanced (it is "
                         f"{p.excitation.model!r})")
    values = [speeds] if isinstance(speeds, (int, float)) else list(speeds)
    if len(values) not in (1, u.rotors):
        raise ValueError(f"{len(values)} rotor speed commands for {u.rotors} rotor(s): give 1 "
                         f"(all rotors) or {u.rotors}")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"rotor speed command {v!r} is not a finite number")
        if abs(v) > u.max_speed:
            raise ValueError(f"rotor speed command {v!r} rad/s exceeds max_speed = "
                             f"{u.max_speed:g} rad/s")
    w1 = float(values[0])
    return w1, float(values[-1]) if u.rotors == 2 else w1


def set_excitation_row(row: np.ndarray, ex) -> None:
    """Write the exciter ``ex`` (an Excitation) into a lane's parameter row: the ideal
    generator, or the unbalanced rotors with their speed commands set to ``ex.unbalanced.speed``."""
    u = ex.unbalanced
    for slot, value in ((L.XA, ex.x.amplitude), (L.XW, ex.x.omega), (L.XP, ex.x.phase),
                        (L.XO, ex.x.offset), (L.YA, ex.y.amplitude), (L.YW, ex.y.omega),
                        (L.YP, ex.y.phase), (L.YO, ex.y.offset),
                        (L.EXM, float(ex.model == "unbalanced")), (L.ROTORS, u.rotors),
                        (L.ME, u.unbalance), (L.RDIR, u.direction), (L.TAU, u.time_constant),
                        (L.WMAX, u.max_speed), (L.AMAX, u.max_acceleration), (L.WC1, u.speed),
                        (L.WC2, u.speed)):
        row[..., slot] = value
