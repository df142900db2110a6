"""Forces, rates, switching functions and energies of the hybrid model (compiled, scalar).

Written once for every integrator: the kernel's RK4 stepper (one lane or many) and the
solve_ivp reference call these functions. Arrays and codes as in :mod:`layout`. Scalar
``math`` on purpose: the model has two legs and two bodies, so the arithmetic is a few
hundred flops per evaluation; compiled, that is tens of nanoseconds.

Leg i (compression positive, pushing hinge D away from the feet):
``S_i = P_i + k_i*(L_i0 - L_i) - c_i*dL_i/dt + q_i``, with ``q_i`` its end stop's force;
the legs' resultant on the body is ``F = S_1*e_1 + S_2*e_2 = (fh, fv)``, on the feet ``-F``.
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.model.jit import jit
from vibro_ros.model.layout import (A0X, B0X, BODY_FREE, BODY_RELEASED, BODY_SLIP_BACKWARD,
                                    BODY_SLIP_FORWARD, BODY_STICK, C1, C2, CG, CLEAR, CS, FEET,
                                    FLIGHT, G, H, K1, K2, KG, KS, L10, L20, LMAX1, LMAX2, LMIN1,
                                    LMIN2, M1, MF, MU_K, MU_S, P1, P2, RX, RY, SHAPE_L1,
                                    SHAPE_L2, SLIP_FORWARD, STICK, STOP1, STOP2, STOP_FREE,
                                    STOP_LONG, STOP_SHORT, STOP_SHORT_RELEASED, UM, XA, XO, XP,
                                    XW, YA, YO, YP, YW, BODY, FOLD, LFOLD, EXM, ROT_T0, GN, GT,
                                    MUS_F, MUK_F, MUS_B, MUK_B, NEDGES, EDGES, ZONE_F, ZONE_B, ZMU)
from vibro_ros.model.exciter import rotors_force

INF = math.inf
# Entries of the forces tuple.
(F_FH, F_FV, F_NORMAL, F_FRICTION, F_SLIP, F_S1, F_S2, F_L1, F_L2, F_L1DOT, F_L2DOT, F_Q1, F_Q2,
 F_NB, F_TB, F_F1X, F_F1Y, F_ERR, F_RY, F_RYDOT, F_Q3) = range(21)
NF = 21


@jit
def excitation(P, A, t, fx, fy):
    """(F1x, F1y) [N]: the built-in exciter at ``t`` [s] (the ideal generator, or the
    unbalanced rotors from their state at A[ROT_T0]) plus the external force (fx, fy)."""
    if P[EXM] == 0.0:
        f1x = P[XA] * math.sin(P[XW] * t + P[XP]) + P[XO] + fx
        f1y = P[YA] * math.sin(P[YW] * t + P[YP]) + P[YO] + fy
        return f1x, f1y
    rx, ry = rotors_force(P, A, t - A[ROT_T0])
    return rx + fx, ry + fy


@jit
def stop_depth(state, length, rate, lmin, lmax):
    """(depth [m], depth rate [m/s]) into the stop that ``state`` names (0, 0 when clear)."""
    if state == STOP_FREE:
        return 0.0, 0.0
    if state <= STOP_SHORT_RELEASED:
        return lmin - length, -rate
    return length - lmax, rate


@jit
def body_depth(P, s):
    """(depth [m], depth rate [m/s]) of the body's bottom below the floor."""
    return -P[CLEAR] - s[1], -s[3]


@jit
def forces(s, M, P, A, f1x, f1y):
    """All forces in the modes ``M`` at state ``s`` with total excitation (f1x, f1y) [N].

    Returns (fh, fv, normal, friction, slip, S1, S2, L1, L2, dL1/dt, dL2/dt, q1, q2, Nb, Tb,
    f1x, f1y, err, ry, dry/dt, q3): resultant of the legs and the fold stop on the body; ground
    reaction on the feet (up, forward); feet slip velocity; axial leg forces; leg lengths and
    rates; end-stop forces (compression positive); floor reaction on the body (up, forward);
    the excitation; err = 1.0 where the slip of massless feet is indeterminate (Painleve),
    else 0.0; height [m] of hinge D above the feet's hinge line, its rate [m/s], and the fold
    stop's force [N] (up on the body, down on the feet).
    """
    fm = M[FEET]
    st1 = M[STOP1]
    st2 = M[STOP2]
    massless = P[MF] == 0.0
    err = 0.0
    q3 = 0.0
    ry = P[H] + (s[1] - s[5])
    dy = s[3] - s[7]
    if fm == FLIGHT and massless:
        fh = fv = normal = friction = s1 = s2 = l1dot = l2dot = q1 = q2 = dy = 0.0
        slip = s[2]
        l1 = A[SHAPE_L1]
        l2 = A[SHAPE_L2]
    else:
        u = s[0] - s[4]
        du = s[2] if massless else s[2] - s[6]
        r1x = P[A0X] + u
        r2x = P[B0X] + u
        l1 = math.sqrt(r1x * r1x + ry * ry)
        l2 = math.sqrt(r2x * r2x + ry * ry)
        e1x, e1y, e2x, e2y = r1x / l1, ry / l1, r2x / l2, ry / l2
        l1dot = e1x * du + e1y * dy
        l2dot = e2x * du + e2y * dy
        c1, c2 = P[C1], P[C2]
        s1 = P[P1] + P[K1] * (P[L10] - l1) - c1 * l1dot
        s2 = P[P2] + P[K2] * (P[L20] - l2) - c2 * l2dot
        q1 = q2 = 0.0
        # A pressing stop adds its spring-damper to the leg (its damper acts like the leg's).
        if st1 == STOP_SHORT or st1 == STOP_LONG:
            d, dd = stop_depth(st1, l1, l1dot, P[LMIN1], P[LMAX1])
            q1 = P[KS] * d + P[CS] * dd
            q1 = q1 if st1 == STOP_SHORT else -q1
            s1 += q1
            c1 = c1 + P[CS]
        if st2 == STOP_SHORT or st2 == STOP_LONG:
            d, dd = stop_depth(st2, l2, l2dot, P[LMIN2], P[LMAX2])
            q2 = P[KS] * d + P[CS] * dd
            q2 = q2 if st2 == STOP_SHORT else -q2
            s2 += q2
            c2 = c2 + P[CS]
        if M[FOLD] == STOP_SHORT:
            # Fold stop (feet of mass only): hinge D held above the feet's hinge line.
            q3 = P[KS] * (P[LFOLD] - ry) - P[CS] * dy
        fh = s1 * e1x + s2 * e2x - P[RX]
        fv = s1 * e1y + s2 * e2y - P[RY] + q3
        slip = 0.0
        if massless:
            normal, friction = fv, fh
            if fm != STICK:
                # Feet velocity v from the feet's force balance F_h(v) = -mu_k*sign(v)*N(v);
                # the forces depend on v linearly through the dampers (du = vx1 - v).
                sgn = 1.0 if fm == SLIP_FORWARD else -1.0
                mk = A[MUK_F] * sgn
                chh = c1 * e1x * e1x + c2 * e2x * e2x
                chv = c1 * e1x * e1y + c2 * e2x * e2y
                den = chh + mk * chv
                if den <= 0.0:
                    err = 1.0
                else:
                    slip = -(fh + mk * fv) / den
                    fh += slip * chh
                    fv += slip * chv
                    s1 += c1 * e1x * slip
                    s2 += c2 * e2x * slip
                    q1 += (P[CS] * e1x * slip) if st1 == STOP_SHORT or st1 == STOP_LONG else 0.0
                    q2 += (P[CS] * e2x * slip) if st2 == STOP_SHORT or st2 == STOP_LONG else 0.0
                    l1dot -= e1x * slip
                    l2dot -= e2x * slip
                normal, friction = fv, fh
        else:
            normal = fv + P[MF] * P[GN]
            slip = s[6]
            if fm == STICK:
                friction = fh - P[MF] * P[GT]   # the feet's own weight down the slope too
            elif fm == FLIGHT:
                normal = friction = 0.0
            else:
                friction = -A[MUK_F] * normal * (1.0 if fm == SLIP_FORWARD else -1.0)
    bm = M[BODY]
    nb = tb = 0.0
    if bm != BODY_FREE and bm != BODY_RELEASED:
        d, dd = body_depth(P, s)
        nb = P[KG] * d + P[CG] * dd
        if bm == BODY_STICK:
            tb = -(fh + f1x + P[M1] * P[GT])
        elif bm == BODY_SLIP_FORWARD:
            tb = -A[MUK_B] * nb
        else:
            tb = A[MUK_B] * nb
    return (fh, fv, normal, friction, slip, s1, s2, l1, l2, l1dot, l2dot, q1, q2, nb, tb,
            f1x, f1y, err, ry, dy, q3)


@jit
def stop_loss_rate(state, length, rate, lmin, lmax, ks, cs):
    """Power [W] dissipated by one end stop: its damper while pressing; while released the
    damper holds the spring's force as the leg withdraws (k*depth*|rate|)."""
    if state == STOP_FREE:
        return 0.0
    d, dd = stop_depth(state, length, rate, lmin, lmax)
    if state == STOP_SHORT or state == STOP_LONG:
        return cs * dd * dd
    # Never negative: RK4's trial states can put d or dd past zero, and a dissipation total
    # must not decrease.
    return max(-ks * d * dd, 0.0)


@jit
def rates(s, M, P, F, out):
    """ds/dt into ``out`` from the state and its forces ``F`` (see :func:`forces`)."""
    fm = M[FEET]
    bm = M[BODY]
    m1, g, gt = P[M1], P[GN], P[GT]
    vx, vy = s[2], s[3]
    fh, fv, friction, slip = F[F_FH], F[F_FV], F[F_FRICTION], F[F_SLIP]
    f1x, f1y = F[F_F1X], F[F_F1Y]
    massless = P[MF] == 0.0
    power = f1x * vx + f1y * vy
    damp = P[C1] * F[F_L1DOT] * F[F_L1DOT] + P[C2] * F[F_L2DOT] * F[F_L2DOT]
    if fm == FLIGHT and massless:
        nx, ny = f1x, f1y
    else:
        nx, ny = fh + f1x, fv + f1y
    on_floor = bm != BODY_FREE and bm != BODY_RELEASED
    if on_floor:
        nx += F[F_TB]
        ny += F[F_NB]
    out[0] = vx
    out[1] = vy
    out[2] = 0.0 if bm == BODY_STICK else nx / m1 + gt
    out[3] = ny / m1 - g
    out[8] = power
    if massless:
        if fm == FLIGHT:
            out[4], out[5], out[6], out[7], out[9], out[10] = vx, vy, 0.0, 0.0, 0.0, 0.0
        else:
            out[4], out[5], out[6], out[7] = slip, 0.0, 0.0, 0.0
            out[9] = damp
            out[10] = -friction * slip
    else:
        mf = P[MF]
        out[9] = damp
        if fm == STICK:
            out[4], out[5], out[6], out[7], out[10] = 0.0, 0.0, 0.0, 0.0, 0.0
        elif fm == FLIGHT:
            out[4], out[5], out[6], out[7], out[10] = s[6], s[7], -fh / mf + gt, -fv / mf - g, 0.0
        else:
            out[4], out[5], out[6], out[7] = s[6], 0.0, (friction - fh) / mf + gt, 0.0
            out[10] = -friction * s[6]
    if bm == BODY_SLIP_FORWARD or bm == BODY_SLIP_BACKWARD:
        out[10] += -F[F_TB] * vx
    out[11] = (stop_loss_rate(M[STOP1], F[F_L1], F[F_L1DOT], P[LMIN1], P[LMAX1], P[KS], P[CS])
               + stop_loss_rate(M[STOP2], F[F_L2], F[F_L2DOT], P[LMIN2], P[LMAX2], P[KS], P[CS])
               + stop_loss_rate(M[FOLD], F[F_RY], F[F_RYDOT], P[LFOLD], INF, P[KS], P[CS]))
    if bm == BODY_FREE:
        out[12] = 0.0
    else:
        d, dd = body_depth(P, s)
        out[12] = max(-P[KG] * d * dd, 0.0) if bm == BODY_RELEASED else P[CG] * dd * dd


@jit
def _stop_switching(state, length, rate, lmin, lmax, ks, cs, G, i):
    if state == STOP_FREE:
        G[i] = length - lmin
        G[i + 1] = lmax - length
        return
    d, dd = stop_depth(state, length, rate, lmin, lmax)
    if state == STOP_SHORT or state == STOP_LONG:
        G[i] = ks * d + cs * dd      # the stop would pull: released (or clear)
        G[i + 1] = INF
    else:
        G[i] = -(ks * d + cs * dd)   # it pushes again: pressing
        G[i + 1] = d                 # the leg left the stop: clear


@jit
def switching(s, M, P, A, F, G):
    """Switching functions of the modes ``M`` into ``G`` (NG,), from the forces ``F``;
    a part's state ends when its function goes from >= 0 to < 0 (+inf: not armed)."""
    fm = M[FEET]
    normal, friction = F[F_NORMAL], F[F_FRICTION]
    if fm == FLIGHT:
        G[0], G[1], G[2] = s[5], INF, INF
    elif fm == STICK:
        # Lift-off at N = -CONTACT_TOLERANCE*m1*g, not at 0, so that a landing accepted with
        # N ~ 0 starts with its lift-off function armed (>= 0).
        limit = A[MUS_F] * normal
        G[0], G[1], G[2] = limit - friction, limit + friction, normal + P[UM]
    else:
        direction = 1.0 if fm == SLIP_FORWARD else -1.0
        G[0], G[1], G[2] = direction * F[F_SLIP], normal + P[UM], INF
    if P[KS] == 0.0 or (fm == FLIGHT and P[MF] == 0.0):
        G[3], G[4], G[5], G[6] = INF, INF, INF, INF
    else:
        _stop_switching(M[STOP1], F[F_L1], F[F_L1DOT], P[LMIN1], P[LMAX1], P[KS], P[CS], G, 3)
        _stop_switching(M[STOP2], F[F_L2], F[F_L2DOT], P[LMIN2], P[LMAX2], P[KS], P[CS], G, 5)
    if P[LFOLD] == -INF or fm == FLIGHT and P[MF] == 0.0:
        G[10], G[11] = INF, INF
    else:
        _stop_switching(M[FOLD], F[F_RY], F[F_RYDOT], P[LFOLD], INF, P[KS], P[CS], G, 10)
    bm = M[BODY]
    nb, tb = F[F_NB], F[F_TB]
    if bm == BODY_FREE:
        G[7], G[8], G[9] = s[1] + P[CLEAR], INF, INF
    elif bm == BODY_STICK:
        G[7], G[8], G[9] = A[MUS_B] * nb - tb, A[MUS_B] * nb + tb, nb
    elif bm == BODY_RELEASED:
        d, dd = body_depth(P, s)
        G[7], G[8], G[9] = -(P[KG] * d + P[CG] * dd), d, INF
    else:
        direction = 1.0 if bm == BODY_SLIP_FORWARD else -1.0
        G[7], G[8], G[9] = direction * s[2], nb, INF
    if P[NEDGES] == 0.0:
        G[12], G[13], G[14], G[15] = INF, INF, INF, INF
    else:
        _zone_switching(P, M[ZONE_F], s[4], G, 12)
        _zone_switching(P, M[ZONE_B], s[0], G, 14)


@jit
def _zone_switching(P, k, x, G, i):
    """The edges left and right of ground interval ``k`` seen from ``x`` [m] (>= 0 inside)."""
    G[i] = x - P[EDGES + k - 1] if k > 0 else INF
    G[i + 1] = P[EDGES + k] - x if k < P[NEDGES] else INF


@jit
def spring_energy(s, M, P, F):
    """Spring potential [J]: legs (P*dL + k*dL^2/2, zero at rest), engaged stops (the fold
    stop too) and the floor under the body (k*depth^2/2)."""
    d1 = P[L10] - F[F_L1]
    d2 = P[L20] - F[F_L2]
    e = P[P1] * d1 + 0.5 * P[K1] * d1 * d1 + P[P2] * d2 + 0.5 * P[K2] * d2 * d2
    if M[STOP1] != STOP_FREE:
        d, _ = stop_depth(M[STOP1], F[F_L1], 0.0, P[LMIN1], P[LMAX1])
        e += 0.5 * P[KS] * d * d
    if M[STOP2] != STOP_FREE:
        d, _ = stop_depth(M[STOP2], F[F_L2], 0.0, P[LMIN2], P[LMAX2])
        e += 0.5 * P[KS] * d * d
    if M[FOLD] != STOP_FREE:
        d = P[LFOLD] - F[F_RY]
        e += 0.5 * P[KS] * d * d
    if M[BODY] != BODY_FREE:
        d, _ = body_depth(P, s)
        e += 0.5 * P[KG] * d * d
    return e


@jit
def kinetic_energy(s, P):
    """Kinetic energy of body and feet [J]."""
    body = 0.5 * P[M1] * (s[2] * s[2] + s[3] * s[3])
    return body + 0.5 * P[MF] * (s[6] * s[6] + s[7] * s[7])


@jit
def gravity_energy(s, P):
    """Gravity potential relative to rest [J] (on an incline the along-slope part too)."""
    e = P[GN] * (P[M1] * s[1] + P[MF] * s[5])
    if P[GT] != 0.0:
        e -= P[GT] * (P[M1] * s[0] + P[MF] * s[4])
    return e


@jit
def set_friction(P, M, A):
    """The friction coefficients under the feet and the body from their ground intervals."""
    f, b = ZMU + 2 * M[ZONE_F], ZMU + 2 * M[ZONE_B]
    A[MUS_F], A[MUK_F], A[MUS_B], A[MUK_B] = P[f], P[f + 1], P[b], P[b + 1]


@jit
def start_ground(s, M, P, A):
    """The ground intervals of the feet and the body at state ``s`` and their friction (a
    lane's start: reset, reference solve)."""
    for slot, x in ((ZONE_F, s[4]), (ZONE_B, s[0])):
        k = 0
        for i in range(int(P[NEDGES])):
            if P[EDGES + i] <= x:
                k = i + 1
        M[slot] = k
    set_friction(P, M, A)


@jit
def forces_at(t, s, M, P, A, fx, fy):
    """The forces tuple (see physics.forces) at time ``t`` with external force (fx, fy)."""
    f1x, f1y = excitation(P, A, t, fx, fy)
    return forces(s, M, P, A, f1x, f1y)


@jit
def copy_forces(F, out):
    """The forces tuple into an array (NF,): every consumer takes arrays (one compiled
    version of each)."""
    for i in range(NF):
        out[i] = F[i]


@jit
def derivative(t, s, M, P, A, fx, fy, out):
    """ds/dt at (t, s) into ``out``; returns the Painleve flag (the reference solver's rhs)."""
    F = np.empty(NF)
    copy_forces(forces_at(t, s, M, P, A, fx, fy), F)
    rates(s, M, P, F, out)
    return F[F_ERR]


@jit
def switching_at(t, s, M, P, A, fx, fy, G):
    """Switching functions at (t, s) into ``G``; returns the Painleve flag."""
    F = np.empty(NF)
    copy_forces(forces_at(t, s, M, P, A, fx, fy), F)
    switching(s, M, P, A, F, G)
    return F[F_ERR]
