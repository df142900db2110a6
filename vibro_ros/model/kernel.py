"""The physics kernel: fixed periods, RK4 inside each smooth mode, exact mode switches.

One source for every stepper: :class:`~vibro_ros.model.stepper.Stepper` runs one lane of it,
:class:`~vibro_ros.model.batch.BatchStepper` runs many lanes in parallel (``prange``).

Each period (``P[PERIOD]``, split into ``P[NSUB]`` equal sub-steps where feet of mass need
it, and into steps of at most ``P[HSTIFF]`` while an end stop or the floor is engaged) is integrated with the classical 4th-order Runge-Kutta method in the current modes; when
a switching function goes from >= 0 to < 0 the switch instant is bracketed by the Illinois
(modified regula falsi) method on RK4 sub-steps from the segment's start until the bracket is
shorter than ``P[EVTOL]`` (default ``EVENT_TOLERANCE``), the state is taken at the bracket's far side, the
transition applied (:mod:`events`), and integration restarts there. Work per period is
bounded by ``MAX_EVENTS_PER_STEP`` switches per sub-step. A failed period leaves the lane's
arrays as they were and sets its outcome code.
"""

from __future__ import annotations

import numpy as np

from vibro_ros.model.events import contact_mode, settle, transition
from vibro_ros.model.exciter import advance_rotors
from vibro_ros.model.jit import borrow, jit, jit_parallel, prange
from vibro_ros.model.layout import (EVTOL, ERR_CHATTER, ERR_INVERTED, ERR_NONFINITE,
                                    ERR_PAINLEVE, EVENTS, FAIL_T, FEET, FX, FY, H, IMPACT,
                                    MAX_EVENTS_PER_STEP, MU_S, NA, NG, NM, NP, NR, NS, NSUB, OK,
                                    HSTIFF,
                                    STOP_FREE, BODY_FREE,
                                    OUTCOME, PERIOD, ROOT_ITERATIONS, STEPS, STICK, STOP1, STOP2,
                                    BODY, FOLD, EXM, MUS_F, ROTORS, ROT_A1, ROT_W1, ROT_A2,
                                    ROT_W2, STORED0)
from vibro_ros.model.physics import (F_ERR, F_F1X, F_F1Y, F_FRICTION, F_L1, F_L2, F_NB, F_Q3, F_RY,
                                     F_NORMAL, F_S1, F_S2, F_SLIP, F_TB, NF, copy_forces,
                                     excitation, forces,
                                     forces_at, gravity_energy, kinetic_energy, rates,
                                     spring_energy, start_ground, switching, switching_at)

# Rows of a lane's work space W (NW, NS): RK4 stages, trial states, the saved state.
K1, K2, K3, K4, TMP, SNEW, SEV, SAVE = range(8)
NW = 8

# One lane packed into a float64 row (NLF,) and an int64 row (NLI,): what a Stepper holds
# and what each BatchStepper lane is. Float row: S, A, P, then the kernel's work space:
# carried forces FB (3, NF) and switching values GS (3, NG) and their validity CV (3,)
# (see step_period), RK4 rows W (NW, NS), saved A, the record row, record's rates. Int row:
# M, then the saved M.
LF_S = 0
LF_A = LF_S + NS
LF_P = LF_A + NA
LF_FB = LF_P + NP
LF_GS = LF_FB + 3 * NF
LF_CV = LF_GS + 3 * NG
LF_W = LF_CV + 3
LF_AS = LF_W + NW * NS
LF_ROW = LF_AS + NA
LF_D = LF_ROW + NR
NLF = LF_D + NS
LI_M, LI_MS = 0, NM
NLI = 2 * NM


@jit
def lane_views(F, I):
    """A lane's arrays as borrowed views of its rows F (NLF,) and I (NLI,):
    (S, M, A, P, W, GS, FB, CV, Ms, As, row, d)."""
    F = borrow(F)
    I = borrow(I)
    return (F[LF_S:LF_A], I[LI_M:LI_MS], F[LF_A:LF_P], F[LF_P:LF_FB],
            F[LF_W:LF_AS].reshape((NW, NS)), F[LF_GS:LF_CV].reshape((3, NG)),
            F[LF_FB:LF_GS].reshape((3, NF)), F[LF_CV:LF_W], I[LI_MS:NLI], F[LF_AS:LF_ROW],
            F[LF_ROW:LF_D], F[LF_D:NLF])


@jit
def rk4(t, s, h, M, P, A, fx, fy, W, F, out):
    """One classical RK4 step of size ``h`` [s] from (t, s) into ``out``; ``W[K1]`` must hold
    the rates at (t, s); ``F`` (NF,): scratch for the stages' forces. Returns the Painleve
    flag of the stages (0.0: none)."""
    half = 0.5 * h
    ex, ey = excitation(P, A, t + half, fx, fy)      # k2 and k3 share their instant
    k1, k2, k3, k4, tmp = W[K1], W[K2], W[K3], W[K4], W[TMP]
    for i in range(NS):
        tmp[i] = s[i] + half * k1[i]
    copy_forces(forces(tmp, M, P, A, ex, ey), F)
    err = F[F_ERR]
    rates(tmp, M, P, F, k2)
    for i in range(NS):
        tmp[i] = s[i] + half * k2[i]
    copy_forces(forces(tmp, M, P, A, ex, ey), F)
    err += F[F_ERR]
    rates(tmp, M, P, F, k3)
    ex, ey = excitation(P, A, t + h, fx, fy)
    for i in range(NS):
        tmp[i] = s[i] + h * k3[i]
    copy_forces(forces(tmp, M, P, A, ex, ey), F)
    err += F[F_ERR]
    rates(tmp, M, P, F, k4)
    sixth = h / 6.0
    for i in range(NS):
        out[i] = s[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    return err


@jit
def illinois_trial(lo, hi, g_lo, g_hi, tol):
    """The next trial point of the Illinois method on the bracket [lo, hi]."""
    mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
    # Keep the trial point strictly inside so the bracket always shrinks.
    width = hi - lo
    mid = min(max(mid, lo + 0.01 * tol), hi - 0.01 * tol)
    if width < 4.0 * tol:
        mid = 0.5 * (lo + hi)
    return mid


@jit
def illinois_update(lo, hi, g_lo, g_hi, side, mid, gm):
    """The bracket (lo, hi, g_lo, g_hi, side) after g(mid) = gm: the retained end's value is
    halved when the same side moves twice (what makes regula falsi superlinear)."""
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
    return lo, hi, g_lo, g_hi, side


@jit
def find_switch(i, g_lo, g_hi, h, t, s, M, P, A, fx, fy, W, Fs, G):
    """Smallest-bracket root of switching function ``i`` on (0, h] with g(0) = g_lo >= 0 >
    g(h) = g_hi, along RK4 steps from (t, s) (``W[K1]``: the rates there). Returns (the
    bracket's right end, where g < 0, so that the state there is just past the switch;
    Painleve flag). Illinois method: superlinear, never leaves the bracket."""
    lo, hi = 0.0, h
    side = 0
    tol = P[EVTOL]
    out = W[SEV]
    for _ in range(ROOT_ITERATIONS):
        if hi - lo <= tol:
            break
        mid = illinois_trial(lo, hi, g_lo, g_hi, tol)
        if rk4(t, s, mid, M, P, A, fx, fy, W, Fs, out) != 0.0:
            return hi, 1.0
        if switching_at(t + mid, out, M, P, A, fx, fy, G) != 0.0:
            return hi, 1.0
        lo, hi, g_lo, g_hi, side = illinois_update(lo, hi, g_lo, g_hi, side, mid, G[i])
    return hi, 0.0


@jit
def copy(src, dst):
    """dst[:] = src, as a plain loop (numba's slice assignment checks shapes and broadcasts:
    several times the cost for these short rows)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@jit
def _fail(S, M, A, W, Ms, As, code, t):
    copy(W[SAVE], S)
    copy(Ms, M)
    copy(As, A)
    M[OUTCOME] = code
    A[FAIL_T] = t
    return -1


@jit
def step_period(S, M, A, P, fx, fy, W, GS, FB, CV, Ms, As):
    """Advance one lane one period with external force (fx, fy) [N].

    Work space: ``W`` (NW, NS), ``GS`` (3, NG), ``Ms`` (NM,), ``As`` (NA,); carried between
    periods: ``FB`` (3, NF) forces and ``CV`` (3,) = (valid, fx, fy): the forces and switching
    values at the end of the last period are this period's first (same arithmetic, same
    bits), valid while the external force is unchanged (set CV[0] = 0 after changing P).
    Returns the mode switches made, or -1 when the period failed (then S, M, A are as
    before and M[OUTCOME] says why)."""
    n_sub = int(P[NSUB])
    period = P[PERIOD]
    steps = M[STEPS]
    t = steps * period
    copy(S, W[SAVE])
    copy(M, Ms)
    copy(A, As)
    g0, g1, gt = GS[0], GS[1], GS[2]
    F0, F1, Fs = FB[0], FB[1], FB[2]
    k1, s_new, s_ev = W[K1], W[SNEW], W[SEV]
    events = 0
    cap = MAX_EVENTS_PER_STEP * n_sub
    fresh = not (CV[0] == 1.0 and CV[1] == fx and CV[2] == fy)
    CV[0] = 0.0
    for k in range(1, n_sub + 1):
        t_end = (steps + 1) * period if k == n_sub else steps * period + k * (period / n_sub)
        while True:
            seg_end = t_end
            if (M[STOP1] != STOP_FREE or M[STOP2] != STOP_FREE or M[BODY] != BODY_FREE
                    or M[FOLD] != STOP_FREE):
                # A stiff contact is engaged: shorter RK4 steps until it lets go.
                seg_end = min(t_end, t + P[HSTIFF])
            h = seg_end - t
            if h <= 0.0:
                break
            if fresh:
                copy_forces(forces_at(t, S, M, P, A, fx, fy), F0)
                switching(S, M, P, A, F0, g0)
            rates(S, M, P, F0, k1)
            bad = F0[F_ERR] + rk4(t, S, h, M, P, A, fx, fy, W, Fs, s_new)
            if t + h == seg_end:   # the last RK4 stage's excitation is the one at seg_end
                copy_forces(forces(s_new, M, P, A, Fs[F_F1X], Fs[F_F1Y]), F1)
            else:
                copy_forces(forces_at(seg_end, s_new, M, P, A, fx, fy), F1)
            if bad + F1[F_ERR] != 0.0:
                return _fail(S, M, A, W, Ms, As, np.int64(ERR_PAINLEVE), t)
            if events >= cap:
                # Finishing the period without switches would break the friction law, and
                # looping on would never end: stop, saying where.
                return _fail(S, M, A, W, Ms, As, np.int64(ERR_CHATTER), t)
            switching(s_new, M, P, A, F1, g1)
            best_i = -1
            best_h = h
            for i in range(NG):
                if g0[i] >= 0.0 and g1[i] < 0.0:
                    if best_i < 0:
                        best_i = i
                    theta, err = find_switch(i, g0[i], g1[i], h, t, S, M, P, A, fx, fy, W, Fs, gt)
                    if err != 0.0:
                        return _fail(S, M, A, W, Ms, As, np.int64(ERR_PAINLEVE), t)
                    if theta < best_h:
                        best_h, best_i = theta, i
            if best_i < 0:
                copy(s_new, S)
                t = seg_end
                copy(F1, F0)
                copy(g1, g0)
                fresh = False
                if seg_end == t_end:
                    break
                continue
            if rk4(t, S, best_h, M, P, A, fx, fy, W, Fs, s_ev) != 0.0:
                return _fail(S, M, A, W, Ms, As, np.int64(ERR_PAINLEVE), t)
            copy(s_ev, S)
            t = t + best_h
            code = transition(t, S, M, P, A, fx, fy, best_i)
            events += 1
            if code == OK:   # a part the switch left inconsistent switches at once
                code, more = settle(t, S, M, P, A, fx, fy, g0, cap - events)
                events += more
            if code != OK:
                return _fail(S, M, A, W, Ms, As, code, t)
            fresh = True
    if S[1] - S[5] + P[H] <= 0.0:
        return _fail(S, M, A, W, Ms, As, np.int64(ERR_INVERTED), t)
    for i in range(NS):
        if not np.isfinite(S[i]):
            return _fail(S, M, A, W, Ms, As, np.int64(ERR_NONFINITE), t)
    M[STEPS] = steps + 1
    M[EVENTS] += events
    if P[EXM] != 0.0:   # the rotors' closed-form motion restarts from the period's end
        advance_rotors(P, A, t)
    if fresh:   # the period ended on a switch: forces at its end in the new modes
        copy_forces(forces_at(t, S, M, P, A, fx, fy), F0)
        switching(S, M, P, A, F0, g0)
    CV[0], CV[1], CV[2] = 1.0, fx, fy
    return events


@jit
def record(S, M, A, P, fx, fy, events, row, d, F):
    """The lane's state after its last period into ``row`` (layout.RECORD), from its forces
    ``F`` there (see :func:`forces_at`); ``d``: (NS,) work space."""
    t = M[STEPS] * P[PERIOD]
    rates(S, M, P, F, d)
    limit = A[MUS_F] * F[F_NORMAL]
    mode = M[FEET]
    kinetic = kinetic_energy(S, P)
    spring = spring_energy(S, M, P, F)
    gravity = gravity_energy(S, P)
    row[0], row[1], row[2], row[3], row[4] = t, S[0], S[1], S[2], S[3]
    row[5], row[6], row[7], row[8] = d[2], d[3], S[4], S[5]
    row[9] = F[F_SLIP] if mode != STICK else 0.0
    row[10], row[11], row[12], row[13] = d[5], mode, F[F_NORMAL], F[F_FRICTION]
    row[14] = abs(F[F_FRICTION]) / limit if limit > 0.0 else 0.0
    row[15], row[16], row[17], row[18] = F[F_L1], F[F_L2], F[F_S1], F[F_S2]
    row[19], row[20], row[21], row[22] = F[F_F1X], F[F_F1Y], fx, fy
    row[23], row[24], row[25], row[26] = S[8], kinetic, spring, gravity
    row[27], row[28], row[29], row[30], row[31] = S[9], S[10], A[IMPACT], S[11], S[12]
    row[32], row[33], row[34] = F[F_NB], F[F_TB], M[BODY]
    row[35], row[36], row[37] = M[STOP1], M[STOP2], events
    row[38], row[39], row[40] = F[F_RY], M[FOLD], F[F_Q3]
    row[41] = A[STORED0]
    row[42] = P[ROTORS] if P[EXM] != 0.0 else 0.0
    row[43], row[44], row[45], row[46] = A[ROT_A1], A[ROT_W1], A[ROT_A2], A[ROT_W2]


@jit
def advance_lane(F, I, FXS, FYS, rec):
    """Advance one lane (rows F, I: see :func:`lane_views`) n = len(rec) periods with
    external forces FXS[i], FYS[i] [N] in period i ((n,) arrays, or (1,) for a force held
    throughout), recording each period's end into rec[i] (rec: (n, NR)). Returns the
    periods done (fewer than asked when one failed: M[OUTCOME] says why, the arrays are
    those after the last good period)."""
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    FXS, FYS, rec = borrow(FXS), borrow(FYS), borrow(rec)
    n = rec.shape[0]
    each = FXS.shape[0] == n
    for i in range(n):
        k = i if each else 0
        events = step_period(S, M, A, P, FXS[k], FYS[k], W, GS, FB, CV, Ms, As)
        if events < 0:
            return i
        record(S, M, A, P, FXS[k], FYS[k], events, rec[i], d, FB[0])
    return n


@jit
def step_lane(F, I, fx, fy):
    """One period of one lane with external force (fx, fy) [N], recorded into the lane's own
    record row; returns the mode switches made, or -1 when the period failed."""
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    events = step_period(S, M, A, P, fx, fy, W, GS, FB, CV, Ms, As)
    if events >= 0:
        record(S, M, A, P, fx, fy, events, row, d, FB[0])
    return events


@jit
def start_lane(F, I, fx, fy):
    """A lane whose state S was just set (feet at rest, t = 0): its ground intervals and
    friction, the feet's consistent contact mode, and the stored energy the ledger audits
    from. Returns the feet mode (FLIGHT: no ground contact)."""
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    start_ground(S, M, P, A)
    M[FEET] = contact_mode(0.0, S, M, P, A, fx, fy)
    Fs = FB[2]
    copy_forces(forces_at(0.0, S, M, P, A, fx, fy), Fs)
    A[STORED0] = kinetic_energy(S, P) + spring_energy(S, M, P, Fs) + gravity_energy(S, P)
    return M[FEET]


@jit
def record_lane(F, I, fx, fy):
    """The lane's current state into its record row (events 0), from fresh forces."""
    S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F, I)
    Fs = FB[2]
    copy_forces(forces_at(M[STEPS] * P[PERIOD], S, M, P, A, fx, fy), Fs)
    record(S, M, A, P, fx, fy, 0, row, d, Fs)


@jit_parallel
def advance_lanes(F, I, n):
    """Advance every lane whose outcome is OK by ``n`` periods (its external force in P[FX],
    P[FY]), lanes in parallel. F (lanes, NLF), I (lanes, NLI): the lanes' rows."""
    for j in prange(F.shape[0]):
        S, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F[j], I[j])
        if M[OUTCOME] != OK:
            continue
        CV[0] = 0.0   # P may have changed since the last call
        for _ in range(n):
            if step_period(S, M, A, P, P[FX], P[FY], W, GS, FB, CV, Ms, As) < 0:
                break


@jit_parallel
def run_lanes(F, I, k0, k1, n_tr, end_at, stats):
    """BatchStepper.run's loop: advance every OK lane from period k0 to k1 and collect its
    figures after the transient ``n_tr`` into ``stats`` (lanes, 10): feet x at the window's
    start and end (``end_at`` (lanes,) periods), min/max y, max vx, max |vy|, period ends in
    each feet mode (4)."""
    for j in prange(F.shape[0]):
        s, M, A, P, W, GS, FB, CV, Ms, As, row, d = lane_views(F[j], I[j])
        if M[OUTCOME] != OK:
            continue
        CV[0] = 0.0
        st = stats[j]
        for k in range(k0 + 1, k1 + 1):
            if step_period(s, M, A, P, P[FX], P[FY], W, GS, FB, CV, Ms, As) < 0:
                break
            if k == n_tr:
                st[0] = s[4]
            if k > n_tr:
                st[2] = min(st[2], s[1])
                st[3] = max(st[3], s[1])
                st[4] = max(st[4], s[2])
                st[5] = max(st[5], abs(s[3]))
                st[6 + M[FEET]] += 1.0
                if k == end_at[j]:
                    st[1] = s[4]


@jit_parallel
def record_lanes(F, I, rec):
    """Every lane's current state into rec (lanes, NR), as :func:`record` (events 0)."""
    for j in prange(F.shape[0]):
        record_lane(F[j], I[j], F[j, LF_P + FX], F[j, LF_P + FY])
        rec[j, :] = F[j, LF_ROW:LF_D]
