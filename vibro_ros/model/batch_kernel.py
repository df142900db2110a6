"""Vectorized kernels of the batch stepper: SuspensionDynamics and stepper.rk4/find_switch
over arrays of lanes, operation for operation (so each lane gets the single stepper's bits).

``P`` holds one row per parameter (``ROWS``) and one column per lane; ``S`` is the hybrid
state, shape (STATE_SIZE, lanes), rows as in vibro_ros.model.dynamics.
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import EVENT_TOLERANCE, ROOT_ITERATIONS

# Parameter rows. Pairs that the kernels use together are adjacent, so that a slice is a
# (2, lanes) view: the two legs (a0x/b0x ... c1/c2), the two excitation axes (xa/ya ...),
# the force pair (rx/ry: the preload balance's rounding) and the gravity pair (zero/g).
ROWS = ("m1", "mu_s", "mu_k", "mf", "h", "um", "zero", "g", "rx", "ry",
        "a0x", "b0x", "l10", "l20", "p1", "p2", "k1", "k2", "c1", "c2",
        "xa", "ya", "xw", "yw", "xp", "yp", "xo", "yo", "fx", "fy")
R = {name: i for i, name in enumerate(ROWS)}
# um: unload margin, the normal force [N] below which the feet lift off (CONTACT_TOLERANCE*m1*g)
_PAIRS = {"G2": "zero", "RXY": "rx", "X0": "a0x", "L0": "l10", "P0": "p1", "K": "k1", "C": "c1",
          "EA": "xa", "EW": "xw", "EP": "xp", "EO": "xo", "EF": "fx"}
_SGN = np.array([0.0, 1.0, -1.0, 0.0])           # slip direction of each Mode code
_FLIGHT = int(Mode.FLIGHT)
_INF = math.inf


class Lanes:
    """Parameter rows (single rows by name, pairs as (2, lanes) views) and mode data of a set
    of lanes; ``idx``: their lane numbers; ``SL``: flight-shape leg lengths, shape (2, lanes)."""

    def __init__(self, P: np.ndarray, idx: np.ndarray, mode: np.ndarray, shape_l: np.ndarray,
                 massless: np.ndarray, errors: dict, shifted: bool) -> None:
        self.P, self.mode, self.SL = P, mode, shape_l
        for name, row in zip(ROWS, P):
            setattr(self, name, row)
        for pair, first in _PAIRS.items():
            setattr(self, pair, P[R[first]:R[first] + 2])
        self.shifted = shifted
        self.idx = idx
        self.errors = errors
        self.sgn = _SGN[mode]
        self.flight = mode == _FLIGHT
        self.any_flight = bool(self.flight.any())
        self.stick = mode == 0
        self.slip = self.sgn != 0.0
        self.massless = massless
        self.all_massless = bool(massless.all())

    def take(self, sel: np.ndarray) -> "Lanes":
        """The lanes at positions ``sel`` of this set (repeats allowed)."""
        return Lanes(self.P[:, sel], self.idx[sel], self.mode[sel], self.SL[:, sel],
                     self.massless[sel], self.errors, self.shifted)


def excitation(L: Lanes, t) -> np.ndarray:
    """(F1x, F1y) [N] of the lanes at ``t`` (generator + external), shape (2, lanes), as
    SuspensionDynamics computes them."""
    f1 = L.EA * np.sin(L.EW * t + L.EP)
    # Adding zeros changes no bits, so the common all-zero offsets are skipped.
    if L.shifted:
        f1 = f1 + L.EO + L.EF
    return f1


def forces(L: Lanes, S: np.ndarray, f1=None):
    """SuspensionDynamics.forces, vectorized: (FHV, normal, friction, slip, l, ldot, f1) for
    the lanes ``L`` in their modes; FHV = (F_h, F_v), l and ldot: (2, lanes) leg lengths and
    rates. ``f1`` from :func:`excitation` (None where only the switching values are wanted:
    they do not depend on the excitation). Each operation is the scalar code's, two legs or
    two axes at a time, so every lane gets the scalar results bit for bit."""
    u = S[0] - S[4]
    y = S[1] - S[5]
    du = S[2] if L.all_massless else np.where(L.massless, S[2], S[2] - S[6])
    dy = S[3] - S[7]
    rx = L.X0 + u                               # r1x, r2x
    ry = L.h + y
    l = np.sqrt(rx * rx + ry * ry)              # l1, l2
    E = np.empty((2,) + l.shape)                # E[0] = (e1x, e2x), E[1] = (e1y, e2y)
    E[0] = rx
    E[1] = ry
    E /= l
    ldot = E[0] * du + E[1] * dy
    s = L.P0 + L.K * (L.L0 - l) - L.C * ldot    # axial leg forces s1, s2
    SE = E * s
    FHV = SE[:, 0] + SE[:, 1] - L.RXY           # (fh, fv)
    sliding = L.slip if L.all_massless else L.slip & L.massless
    if sliding.any():
        # Massless feet slipping: v from F_h(v) = -mu_k*sign(v)*N(v) (linear in v).
        mk = L.mu_k * L.sgn
        CH = (L.C * E[0]) * E
        CHV = CH[:, 0] + CH[:, 1]               # (chh, chv)
        den = CHV[0] + mk * CHV[1]
        bad = sliding & ~(den > 0.0)
        if bad.any():
            for j in L.idx[bad]:
                L.errors.setdefault(int(j), "massless feet slipping: the slip velocity is "
                                    "indeterminate (Painleve paradox); set foot_mass > 0")
        num = -(FHV[0] + mk * FHV[1])
        slip = np.divide(num, den, out=np.zeros_like(num), where=sliding & (den != 0.0))
        FHV = FHV + slip * CHV
        ldot = ldot - E[0] * slip
    else:
        slip = np.zeros_like(u)
    if L.all_massless:
        normal, friction = FHV[1], FHV[0]
    else:
        normal = np.where(L.massless, FHV[1], FHV[1] + L.mf * L.g)
        slip = np.where(L.massless, slip, S[6])
        friction = np.where(L.massless | L.stick, FHV[0], -L.mu_k * normal * L.sgn)
    if L.any_flight:
        fl = L.flight
        free = fl & L.massless
        normal = np.where(fl, 0.0, normal)
        friction = np.where(fl, 0.0, friction)
        FHV = np.where(free, 0.0, FHV)
        slip = np.where(free, S[2], slip)
        l = np.where(free, L.SL, l)
        ldot = np.where(free, 0.0, ldot)
    return FHV, normal, friction, slip, l, ldot, f1


def rates(L: Lanes, S: np.ndarray, f1) -> np.ndarray:
    """SuspensionDynamics.derivative, vectorized: dS/dt, shape (STATE_SIZE, lanes)."""
    FHV, normal, friction, slip, l, ldot, f1 = forces(L, S, f1)
    V = S[2:4]
    D = np.empty_like(S)
    D[0:2] = V
    D[2:4] = (FHV + f1) / L.m1 - L.G2           # (ax, ay): ay has the - g
    P = f1 * V
    D[8] = P[0] + P[1]                          # power of F1
    CL = L.C * ldot * ldot
    D[9] = CL[0] + CL[1]                        # damper dissipation
    if L.all_massless:
        D[4] = slip
        D[5] = np.where(L.flight, V[1], 0.0) if L.any_flight else 0.0
        D[6] = 0.0
        D[7] = 0.0
        D[10] = -friction * slip
        return D
    ml, fl, st = L.massless, L.flight, L.stick
    mf = np.where(ml, 1.0, L.mf)
    fh, fv = FHV
    D[4] = np.where(ml, slip, np.where(st, 0.0, S[6]))
    D[5] = np.where(fl, np.where(ml, V[1], S[7]), 0.0)
    D[6] = np.where(ml | st, 0.0, np.where(fl, -fh / mf, (friction - fh) / mf))
    D[7] = np.where(fl & ~ml, -fv / mf - L.g, 0.0)
    D[10] = np.where(ml, -friction * slip, np.where(L.slip, -friction * S[6], 0.0))
    return D


def switching(L: Lanes, S: np.ndarray, F) -> np.ndarray:
    """SuspensionDynamics.switching_from, vectorized, shape (3, lanes); unused entries +inf.
    Lift-off when N + um goes below 0 (the dynamics' margin ``CONTACT_TOLERANCE*m1*g``)."""
    normal, friction, slip = F[1], F[2], F[3]
    limit = L.mu_s * normal
    unload = normal + L.um
    G = np.empty((3, S.shape[1]))
    G[0] = np.where(L.stick, limit - friction, np.where(L.flight, S[5], L.sgn * slip))
    G[1] = np.where(L.stick, limit + friction, np.where(L.flight, _INF, unload))
    G[2] = np.where(L.stick, unload, _INF)
    return G


def rk4(L: Lanes, t, S: np.ndarray, h, k1=None) -> np.ndarray:
    """stepper.rk4, vectorized (``t``, ``h``: scalars or per-lane arrays); ``k1``: the rates
    at (t, S) when the caller has them."""
    if k1 is None:
        k1 = rates(L, S, excitation(L, t))
    half = 0.5 * h
    ex = excitation(L, t + half)     # k2 and k3 share their instant
    k2 = rates(L, S + half * k1, ex)
    k3 = rates(L, S + half * k2, ex)
    k4 = rates(L, S + h * k3, excitation(L, t + h))
    sixth = h / 6.0
    return S + sixth * (k1 + 2.0 * (k2 + k3) + k4)


def find_switch(L: Lanes, t, S, row, g_lo, g_hi, h, tolerance=EVENT_TOLERANCE):
    """stepper.find_switch for many (lane, function) pairs at once; returns the brackets' right
    ends. Pairs that have converged keep their bracket while the others iterate."""
    lo = np.zeros_like(h)
    hi = h.copy()
    side = np.zeros(h.shape, dtype=np.int8)
    cols = np.arange(h.size)
    active = np.ones(h.shape, dtype=bool)
    k1 = rates(L, S, excitation(L, t))    # every trial step starts from (t, S)
    for _ in range(ROOT_ITERATIONS):
        active &= ~(hi - lo <= tolerance)
        if not active.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        width = hi - lo
        mid = np.minimum(np.maximum(mid, lo + 0.01 * tolerance), hi - 0.01 * tolerance)
        mid = np.where(width < 4.0 * tolerance, 0.5 * (lo + hi), mid)
        mid = np.where(active, mid, hi)
        S_mid = rk4(L, t, S, mid, k1)
        gm = switching(L, S_mid, forces(L, S_mid))[row, cols]
        up = active & (gm >= 0.0)
        down = active & ~(gm >= 0.0)
        g_hi = np.where(up & (side == 1), g_hi * 0.5, g_hi)
        g_lo = np.where(down & (side == -1), g_lo * 0.5, g_lo)
        lo = np.where(up, mid, lo)
        g_lo = np.where(up, gm, g_lo)
        hi = np.where(down, mid, hi)
        g_hi = np.where(down, gm, g_hi)
        side = np.where(up, 1, np.where(down, -1, side)).astype(np.int8)
    return hi
