"""Statics and well-posedness: preloads, linearized stiffness, natural modes, verdict.

The linearized stiffness of the body on its legs (feet held) at rest is

    K = sum_i k_i e_i e_i^T + sum_i (P_i / L_i0) (e_i e_i^T - I)

(the second term is the geometric stiffness of a preloaded hinged leg: compression makes it
soft across its axis). K must be positive definite for the rest state to be stable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.exceptions import SimulationError
from vibro_ros.model.geometry import (RestGeometry, free_configuration, free_lengths,
                                      gravity_components, rest_geometry)
from vibro_ros.model.params import Params

# Relative eigenvalue of K (to its largest) under which a direction counts as having no stiffness.
SOFT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class NaturalMode:
    """One natural mode of the body on held feet.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency [Hz] (nan if the stiffness is not positive).
    omega : float
        Undamped angular frequency [rad/s].
    stiffness : float
        Eigenvalue of K [N/m].
    direction : tuple of float, shape (2,)
        Unit mode shape (x, y), paper axes.
    angle_deg : float
        Its angle to the ground [deg].
    damping_ratio : float
        Modal damping ratio from the damped eigenproblem [-].
    damped_omega : float
        Damped angular frequency [rad/s].
    """

    frequency_hz: float
    omega: float
    stiffness: float
    direction: tuple[float, float]
    angle_deg: float
    damping_ratio: float
    damped_omega: float


@dataclass(frozen=True)
class WellPosedness:
    """Verdict of a load-time check.

    Attributes
    ----------
    ok : bool
        The set passes.
    message : str
        What is wrong and what to change (or a short confirmation).
    soft_direction : tuple of float, shape (2,), or None
        Unit direction (x, y) without stiffness, where that is the reason.
    """

    ok: bool
    message: str
    soft_direction: tuple[float, float] | None = None


@dataclass(frozen=True)
class Analysis:
    """The full static and modal analysis of a parameter set (SI units, paper axes).

    Attributes
    ----------
    params : Params
        The analysed set.
    geometry : RestGeometry
        Rest geometry and exact preloads.
    stiffness : ndarray, shape (2, 2)
        Linearized stiffness K at rest [N/m], geometric (preload) term included.
    damping : ndarray, shape (2, 2)
        Linearized damping C at rest [N*s/m].
    modes : tuple of NaturalMode, length 2
        Natural modes of the body on held feet, slowest first.
    verdict : WellPosedness
        The load-time verdict (small motions about rest).
    free_lengths : tuple of float, shape (2,), or None
        Unloaded leg lengths [m]; None if undefined.
    touchdown_height : float or None
        Body height y1 at which hanging feet touch the ground [m].
    static_margin : float
        mu_s*N - |T| at the static equilibrium under the offsets [N].
    peak_utilization : float
        Quasi-static max |F1x| / (mu_s (m1 g - F1y)) over a period [-].
    slip_denominators : tuple of float, shape (2,)
        C_hh + mu_k*s*C_hv for s = +1, -1 [N*s/m].
    """

    params: Params
    geometry: RestGeometry
    stiffness: np.ndarray          # K, 2x2 [N/m]
    damping: np.ndarray            # C, 2x2 [N*s/m]
    modes: tuple[NaturalMode, ...]
    verdict: WellPosedness
    free_lengths: tuple[float, float] | None   # unloaded leg lengths [m]; None if undefined
    touchdown_height: float | None  # body height y1 at which hanging feet touch the ground [m]
    static_margin: float           # mu_s*N - |T| at the static equilibrium under the offsets [N]
    peak_utilization: float        # quasi-static max |F1x| / (mu_s (m1 g - F1y)) over a period
    slip_denominators: tuple[float, float]  # C_hh + mu_k*s*C_hv for s = +1, -1 [N*s/m]

    @property
    def preloads(self) -> tuple[float, float]:
        """tuple of float, shape (2,): axial preloads (P1, P2) [N], compression positive."""
        return self.geometry.p1, self.geometry.p2


def stiffness_matrix(p: Params, geo: RestGeometry) -> np.ndarray:
    """Linearized stiffness K [N/m] at rest, geometric (preload) term included."""
    eye = np.eye(2)
    K = np.zeros((2, 2))
    for k, pre, l0, e in ((p.k1, geo.p1, geo.l10, geo.e1), (p.k2, geo.p2, geo.l20, geo.e2)):
        ee = np.outer(e, e)
        K += k * ee + (pre / l0) * (ee - eye)
    return K


def damping_matrix(p: Params, geo: RestGeometry) -> np.ndarray:
    """Linearized damping C [N*s/m] at rest."""
    return p.c1 * np.outer(geo.e1, geo.e1) + p.c2 * np.outer(geo.e2, geo.e2)


def _direction_name(v: np.ndarray) -> str:
    angle = math.degrees(math.atan2(v[1], v[0])) % 180.0
    return f"({v[0]:+.3f}, {v[1]:+.3f}), {angle:.1f} deg to the ground"


def smallest_eigenvalue(p: Params) -> float:
    """Smallest eigenvalue of the rest stiffness K [N/m]."""
    return float(np.linalg.eigvalsh(stiffness_matrix(p, rest_geometry(p)))[0])


def critical_stiffness(p: Params, name: str) -> float | None:
    """Smallest value of stiffness ``name`` ('k1' or 'k2') [N/m] above which K is positive
    definite, the others fixed; None if no value up to 1e9 N/m helps. Bisection: K grows
    monotonically with each k_i (the preloads do not depend on stiffness)."""
    lo, hi = 0.0, 1e9
    if smallest_eigenvalue(p.replace(**{name: hi})) <= 0.0:
        return None
    if smallest_eigenvalue(p.replace(**{name: lo})) > 0.0:
        return 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if smallest_eigenvalue(p.replace(**{name: mid})) > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-9 * hi:
            break
    return hi


def check_well_posed(p: Params) -> WellPosedness:
    """Refuse configurations without a stable rest state.

    Parameters
    ----------
    p : Params
        The parameter set.

    Returns
    -------
    WellPosedness
        ok when the rest state is stable; else the message names the soft direction.
    """
    geo = rest_geometry(p)
    K = stiffness_matrix(p, geo)
    values, vectors = np.linalg.eigh(K)
    scale = max(abs(values).max(), p.k1 + p.k2, 1.0)
    if values[0] <= SOFT_TOLERANCE * scale:
        v = vectors[:, 0]
        v = v if v[1] >= 0 else -v
        what = "negative" if values[0] < -SOFT_TOLERANCE * scale else "zero"
        fixes = []
        for name in ("k1", "k2"):
            needed = critical_stiffness(p, name)
            if needed is not None and needed > getattr(p, name):
                fixes.append(f"{name} > {needed:.5g} N/m")
        fix = (" or ".join(fixes) + " would make it stable (e.g. k1 = 1e4 N/m, the 'default' "
               "scenario)") if fixes else "no leg stiffness alone makes it stable"
        msg = (f"no stable rest state: the linearized stiffness has a {what} eigenvalue "
               f"{values[0]:.6g} N/m along direction {_direction_name(v)} "
               f"(preloads P1 = {geo.p1:.6g} N, P2 = {geo.p2:.6g} N; k1 = {p.k1:g}, k2 = {p.k2:g} N/m). "
               f"The body would drift along it and fall. {fix}; or change the leg angles; "
               "set allow_unstable: true to run anyway.")
        return WellPosedness(False, msg, (float(v[0]), float(v[1])))
    return WellPosedness(True, f"stable rest state (smallest stiffness {values[0]:.6g} N/m)")


# RK4 is stable for |lambda*h| up to about 2.6-2.8 (real and imaginary axes). The rates are
# taken at rest; a deformed suspension can be faster (a slip denominator shrinks as a leg
# steepens), so runs near this bound should be checked with a shorter period.
RK4_STABLE_LAMBDA_H = 2.5


def fastest_rates(p: Params) -> list[tuple[float, str]]:
    """Magnitudes |lambda| [1/s] of the fastest linear dynamics the stepper must resolve, each
    with what it is: the body on held feet, the feet on their legs (massive feet, flight), and
    the relaxation of massless feet sliding against their dampers (both directions)."""
    geo = rest_geometry(p)
    K, C = stiffness_matrix(p, geo), damping_matrix(p, geo)
    rates = []
    body = np.block([[np.zeros((2, 2)), np.eye(2)], [-K / p.m1, -C / p.m1]])
    rates.append((float(np.max(np.abs(np.linalg.eigvals(body)))), "body on its legs"))
    if p.foot_mass > 0.0:
        Kf = np.block([[K, -K], [-K, K]])
        Cf = np.block([[C, -C], [-C, C]])
        minv = np.diag(1.0 / np.array([p.m1, p.m1, p.foot_mass, p.foot_mass]))
        full = np.block([[np.zeros((4, 4)), np.eye(4)], [-minv @ Kf, -minv @ Cf]])
        rates.append((float(np.max(np.abs(np.linalg.eigvals(full)))), "feet on their legs"))
    else:
        for sign, name in ((1.0, "forward"), (-1.0, "backward")):
            den = C[0, 0] + sign * p.mu_k * C[0, 1]
            stiff = K[0, 0] + sign * p.mu_k * K[0, 1]
            if den > 0.0:
                rates.append((abs(stiff) / den, f"massless feet sliding {name} against the dampers"))
    return rates


def check_period(p: Params, period: float) -> WellPosedness:
    """Can explicit RK4 at ``period`` [s] resolve the model's fastest dynamics?"""
    rate, what = max(fastest_rates(p))
    if rate * period > RK4_STABLE_LAMBDA_H:
        return WellPosedness(False, (
            f"the physics period {period:g} s is too long for the fastest dynamics ({what}: "
            f"time constant {1.0 / rate:.3g} s, |lambda*h| = {rate * period:.3g} > "
            f"{RK4_STABLE_LAMBDA_H:g}; RK4 goes unstable near 2.8): use a period below "
            f"{RK4_STABLE_LAMBDA_H / rate:.3g} s, more leg damping, or foot_mass > 0"))
    return WellPosedness(True, f"period {period:g} s resolves {what} (|lambda*h| = {rate * period:.3g})")


def natural_modes(p: Params, geo: RestGeometry, K: np.ndarray, C: np.ndarray) -> tuple[NaturalMode, ...]:
    """Undamped modes of M*x'' + K*x = 0 (M = m1*I) with damping ratios from the damped problem."""
    values, vectors = np.linalg.eigh(K)
    # Damped problem: state-space eigenvalues, matched to undamped modes by frequency.
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K / p.m1, -C / p.m1]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag >= 0] if np.count_nonzero(lam.imag > 0) == 2 else lam[:2]
    modes = []
    for idx in range(2):
        kv = float(values[idx])
        v = vectors[:, idx]
        v = v if v[1] >= 0 else -v
        omega = math.sqrt(kv / p.m1) if kv > 0 else math.nan
        zeta, wd = math.nan, math.nan
        if kv > 0 and len(lam):
            j = int(np.argmin(abs(abs(lam) - omega)))
            wn = abs(lam[j])
            zeta, wd = float(-lam[j].real / wn), float(abs(lam[j].imag))
        modes.append(NaturalMode(omega / (2 * math.pi), omega, kv, (float(v[0]), float(v[1])),
                                 math.degrees(math.atan2(v[1], v[0])) % 180.0, zeta, wd))
    return tuple(modes)


def analyze(p: Params) -> Analysis:
    """Full static and modal analysis (never raises for a physically odd set: it reports it).

    Parameters
    ----------
    p : Params
        The parameter set.

    Returns
    -------
    Analysis
        Preloads, K, C, natural modes, the verdict and the static figures.
    """
    geo = rest_geometry(p)
    K = stiffness_matrix(p, geo)
    C = damping_matrix(p, geo)
    verdict = check_well_posed(p)
    try:
        lengths = free_lengths(p, geo, (geo.l10, geo.l20))
        touchdown = free_configuration(geo, lengths)[1]
    except SimulationError:
        lengths, touchdown = None, None
    ex = p.excitation
    gt, gn = gravity_components(p)
    weight = p.m1 * gn
    # Static equilibrium under the constant parts: the feet carry T = -(F_off_x + m1*gt),
    # N = m1*gn - F_off_y (on an incline gravity's forward part gt too).
    offset_x = (ex.x.offset if ex.model == "force" else 0.0) + p.m1 * gt
    normal = weight - (ex.y.offset if ex.model == "force" else 0.0)
    margin = p.mu_s * normal - abs(offset_x)
    if ex.model == "force":
        t = np.linspace(0.0, 2 * math.pi / max(ex.x.omega, ex.y.omega, 1e-3), 2001)
        fx = ex.x.amplitude * np.sin(ex.x.omega * t + ex.x.phase) + ex.x.offset
        fy = ex.y.amplitude * np.sin(ex.y.omega * t + ex.y.phase) + ex.y.offset
    else:   # the rotors turning steadily at their start command, masses aligned
        u = ex.unbalanced
        turn = np.linspace(0.0, 2 * math.pi, 2001)
        w2 = u.unbalance * u.speed * u.speed
        if u.rotors == 2:
            fx = 2 * w2 * np.cos(turn) * math.cos(u.direction)
            fy = 2 * w2 * np.cos(turn) * math.sin(u.direction)
        else:
            fx, fy = w2 * np.cos(u.direction + turn), w2 * np.sin(u.direction + turn)
    fx = fx + p.m1 * gt
    support = p.mu_s * (weight - fy)
    peak = float(np.max(np.where(support > 0, np.abs(fx) / np.maximum(support, 1e-300), np.inf)))
    e1x, e1y = geo.e1
    e2x, e2y = geo.e2
    chh = p.c1 * e1x * e1x + p.c2 * e2x * e2x
    chv = p.c1 * e1x * e1y + p.c2 * e2x * e2y
    dens = (chh + p.mu_k * chv, chh - p.mu_k * chv)
    return Analysis(p, geo, K, C, natural_modes(p, geo, K, C), verdict, lengths, touchdown,
                    margin, peak, dens)


def format_analysis(a: Analysis) -> str:
    """The analysis as a readable plain-text table."""
    p, geo = a.params, a.geometry
    rows = [
        ("preload P1 (leg 1, A-D)", f"{geo.p1:.6g}", "N", "compression positive"),
        ("preload P2 (leg 2, B-D)", f"{geo.p2:.6g}", "N", ""),
        ("rest length L1 / L2", f"{geo.l10:.6g} / {geo.l20:.6g}", "m", ""),
        ("unloaded length L1 / L2",
         "undefined" if a.free_lengths is None else f"{a.free_lengths[0]:.6g} / {a.free_lengths[1]:.6g}",
         "m", "zero-stiffness leg with preload" if a.free_lengths is None else ""),
        ("touchdown height", "undefined" if a.touchdown_height is None else f"{a.touchdown_height:.6g}",
         "m", "body height where hanging feet touch"),
    ]
    K = a.stiffness
    rows.append(("stiffness K [[xx, xy], [yx, yy]]",
                 f"[[{K[0, 0]:.6g}, {K[0, 1]:.6g}], [{K[1, 0]:.6g}, {K[1, 1]:.6g}]]", "N/m",
                 "geometric term included"))
    for i, m in enumerate(a.modes, 1):
        stiff = not math.isnan(m.frequency_hz)
        rows.append((f"mode {i}: frequency", f"{m.frequency_hz:.6g}" if stiff else "n/a (not stiff)",
                     "Hz", f"omega = {m.omega:.6g} rad/s" if stiff else "no oscillation"))
        rows.append((f"mode {i}: direction", f"({m.direction[0]:+.4f}, {m.direction[1]:+.4f})", "",
                     f"{m.angle_deg:.2f} deg to the ground"))
        zeta = f"{m.damping_ratio:.4g}" if stiff else "n/a"
        rows.append((f"mode {i}: stiffness, damping ratio", f"{m.stiffness:.6g}, {zeta}", "N/m, -", ""))
    rows.append(("static holding margin", f"{a.static_margin:.6g}", "N",
                 "mu_s*N - |T| at rest under the offsets"))
    rows.append(("quasi-static friction use (peak)", f"{a.peak_utilization:.4g}", "-",
                 "> 1: the excitation makes the feet slip"))
    rows.append(("slip denominators (+, -)", f"{a.slip_denominators[0]:.6g}, {a.slip_denominators[1]:.6g}",
                 "N*s/m", "> 0 needed for massless feet"))
    width = max(len(r[0]) for r in rows)
    vwidth = max(len(r[1]) for r in rows)
    lines = [f"vibro_ros analysis: m1 = {p.m1:g} kg, k1 = {p.k1:g}, k2 = {p.k2:g} N/m, "
             f"c1 = {p.c1:g}, c2 = {p.c2:g} N*s/m, mu_s = {p.mu_s:g}, mu_k = {p.mu_k:g}, "
             f"foot_mass = {p.foot_mass:g} kg", ""]
    lines += [f"  {n:<{width}}  {v:>{vwidth}}  {u:<6} {c}".rstrip() for n, v, u, c in rows]
    lines += ["", ("VERDICT: OK - " if a.verdict.ok else "VERDICT: REJECTED - ") + a.verdict.message]
    return "\n".join(lines)
