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

ROWS = ("m1", "g", "k1", "k2", "c1", "c2", "mu_s", "mu_k", "mf", "a0x", "b0x", "h", "l10",
        "l20", "p1", "p2", "rx", "ry", "xa", "xw", "xp", "xo", "ya", "yw", "yp", "yo", "fx", "fy",
        "um")   # um: unload margin, the normal force [N] below which the feet lift off
R = {name: i for i, name in enumerate(ROWS)}
_SGN = np.array([0.0, 1.0, -1.0, 0.0])           # slip direction of each Mode code
_FLIGHT = int(Mode.FLIGHT)
_INF = math.inf


class Lanes:
    """Parameter rows (and mode data) of a set of lanes, as attributes; ``idx``: lane numbers."""

    def __init__(self, P: np.ndarray, idx: np.ndarray, mode: np.ndarray, shape_l: np.ndarray,
                 massless: np.ndarray, errors: dict, shifted: bool) -> None:
        for name, row in zip(ROWS, P):
            setattr(self, name, row)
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
        self.sl1, self.sl2 = shape_l

    def take(self, sel: np.ndarray) -> "Lanes":
        """The lanes at positions ``sel`` of this set (repeats allowed)."""
        out = object.__new__(Lanes)
        for name, value in self.__dict__.items():
            out.__dict__[name] = value[sel] if isinstance(value, np.ndarray) else value
        out.any_flight = bool(out.flight.any())
        out.all_massless = bool(out.massless.all())
        return out


def excitation(L: Lanes, t):
    """(F1x, F1y) [N] of the lanes at ``t`` (generator + external), as SuspensionDynamics."""
    fx = L.xa * np.sin(L.xw * t + L.xp)
    fy = L.ya * np.sin(L.yw * t + L.yp)
    # Adding zeros changes no bits, so the common all-zero offsets are skipped.
    if L.shifted:
        fx = fx + L.xo + L.fx
        fy = fy + L.yo + L.fy
    return fx, fy


def forces(L: Lanes, S: np.ndarray, ex=None):
    """SuspensionDynamics.forces, vectorized: (fh, fv, normal, friction, slip, l1, l2, l1dot,
    l2dot, f1x, f1y) for the lanes ``L`` in their modes; ``ex`` = (F1x, F1y) from
    :func:`excitation` (None where only the switching values are wanted: they do not depend
    on the excitation)."""
    f1x, f1y = ex if ex is not None else (None, None)
    u = S[0] - S[4]
    y = S[1] - S[5]
    du = S[2] if L.all_massless else np.where(L.massless, S[2], S[2] - S[6])
    dy = S[3] - S[7]
    r1x = L.a0x + u
    r2x = L.b0x + u
    ry = L.h + y
    ry2 = ry * ry
    l1 = np.sqrt(r1x * r1x + ry2)
    l2 = np.sqrt(r2x * r2x + ry2)
    e1x, e1y, e2x, e2y = r1x / l1, ry / l1, r2x / l2, ry / l2
    l1dot = e1x * du + e1y * dy
    l2dot = e2x * du + e2y * dy
    s1 = L.p1 + L.k1 * (L.l10 - l1) - L.c1 * l1dot
    s2 = L.p2 + L.k2 * (L.l20 - l2) - L.c2 * l2dot
    fh = s1 * e1x + s2 * e2x - L.rx
    fv = s1 * e1y + s2 * e2y - L.ry
    sliding = L.slip if L.all_massless else L.slip & L.massless
    if sliding.any():
        # Massless feet slipping: v from F_h(v) = -mu_k*sign(v)*N(v) (linear in v).
        mk = L.mu_k * L.sgn
        chh = L.c1 * e1x * e1x + L.c2 * e2x * e2x
        chv = L.c1 * e1x * e1y + L.c2 * e2x * e2y
        den = chh + mk * chv
        bad = sliding & ~(den > 0.0)
        if bad.any():
            for j in L.idx[bad]:
                L.errors.setdefault(int(j), "massless feet slipping: the slip velocity is "
                                    "indeterminate (Painleve paradox); set foot_mass > 0")
        with np.errstate(divide="ignore", invalid="ignore"):
            slip = np.where(sliding, -(fh + mk * fv) / den, 0.0)
        fh = fh + slip * chh
        fv = fv + slip * chv
        l1dot = l1dot - e1x * slip
        l2dot = l2dot - e2x * slip
    else:
        slip = np.zeros_like(fh)
    if L.all_massless:
        normal, friction = fv, fh
    else:
        normal = np.where(L.massless, fv, fv + L.mf * L.g)
        slip = np.where(L.massless, slip, S[6])
        friction = np.where(L.massless | L.stick, fh, -L.mu_k * normal * L.sgn)
    if L.any_flight:
        fl = L.flight
        free = fl & L.massless
        zero = np.zeros_like(fh)
        normal = np.where(fl, zero, normal)
        friction = np.where(fl, zero, friction)
        fh = np.where(free, zero, fh)
        fv = np.where(free, zero, fv)
        slip = np.where(free, S[2], slip)
        l1 = np.where(free, L.sl1, l1)
        l2 = np.where(free, L.sl2, l2)
        l1dot = np.where(free, zero, l1dot)
        l2dot = np.where(free, zero, l2dot)
    return fh, fv, normal, friction, slip, l1, l2, l1dot, l2dot, f1x, f1y


def rates(L: Lanes, S: np.ndarray, ex) -> np.ndarray:
    """SuspensionDynamics.derivative, vectorized: dS/dt, shape (STATE_SIZE, lanes)."""
    fh, fv, normal, friction, slip, l1, l2, l1dot, l2dot, f1x, f1y = forces(L, S, ex)
    vx, vy = S[2], S[3]
    D = np.empty_like(S)
    D[0] = vx
    D[1] = vy
    D[2] = (fh + f1x) / L.m1
    D[3] = (fv + f1y) / L.m1 - L.g
    D[8] = f1x * vx + f1y * vy
    D[9] = L.c1 * l1dot * l1dot + L.c2 * l2dot * l2dot
    if L.all_massless:
        D[4] = slip
        D[5] = np.where(L.flight, vy, 0.0) if L.any_flight else 0.0
        D[6] = 0.0
        D[7] = 0.0
        D[10] = -friction * slip
        return D
    ml, fl, st = L.massless, L.flight, L.stick
    mf = np.where(ml, 1.0, L.mf)
    D[4] = np.where(ml, slip, np.where(st, 0.0, S[6]))
    D[5] = np.where(fl, np.where(ml, vy, S[7]), 0.0)
    D[6] = np.where(ml | st, 0.0, np.where(fl, -fh / mf, (friction - fh) / mf))
    D[7] = np.where(fl & ~ml, -fv / mf - L.g, 0.0)
    D[10] = np.where(ml, -friction * slip, np.where(L.slip, -friction * S[6], 0.0))
    return D


def switching(L: Lanes, S: np.ndarray, F) -> np.ndarray:
    """SuspensionDynamics.switching_from, vectorized, shape (3, lanes); unused entries +inf.
    Lift-off when N + um goes below 0 (the dynamics' margin ``CONTACT_TOLERANCE*m1*g``)."""
    normal, friction, slip = F[2], F[3], F[4]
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
