"""Mode transitions of the hybrid model (compiled): what happens when a switching function
fires. Feet: stick/slip/lift-off/touchdown (plastic impact with a Coulomb-bounded tangential
impulse for feet of mass; instant relaxation to the unloaded shape for massless feet); end
stops: engage, release, clear; the body on the floor: touch, stick/slip, release, clear.

Each function works in place on one lane's arrays (layout in :mod:`layout`) and returns an
outcome code (OK or ERR_*). Impact losses are booked in ``A[IMPACT]``.
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.model.jit import jit
from vibro_ros.model.layout import (BODY, BODY_FREE, BODY_RELEASED, BODY_SLIP_BACKWARD,
                                    BODY_SLIP_FORWARD, BODY_STICK, ERR_FLIGHT, ERR_PAINLEVE,
                                    ERR_SHAPE, ERR_TOUCHDOWN, FEET, FK1, FK2, FLIGHT, FREE1,
                                    FREE2, FREE_KEEP, FREE_UNDEFINED, A0X, B0X, H, IMPACT, M1, MF,
                                    MUS_B, MUK_B, MUS_F, MUK_F, OK, SHAPE_L1, SHAPE_L2, SHAPE_U, SHAPE_Y,
                                    SLIP_BACKWARD, SLIP_FORWARD, STICK, STOP1, STOP2, STOP_FREE,
                                    STOP_LONG, STOP_SHORT, UM, LIFTOFFS, LIFT_FROM, LMIN1, NG,
                                    LMIN2, LMAX1, LMAX2, FOLD, LFOLD, ZONE_F, ZONE_B)
from vibro_ros.model.impacts import coulomb_tangential, stop_impulse
from vibro_ros.model.physics import (F_ERR, F_FRICTION, F_L1, F_L2, F_NB, F_NORMAL, F_SLIP,
                                     F_TB, NF, body_depth, copy_forces, forces_at, kinetic_energy,
                                     set_friction,
                                     spring_energy, switching_at)


@jit
def _forces_as(t, s, M, P, A, fx, fy, feet_mode):
    keep = M[FEET]
    M[FEET] = feet_mode
    F = forces_at(t, s, M, P, A, fx, fy)
    M[FEET] = keep
    return F


@jit
def _slip_consistent(t, s, M, P, A, fx, fy, mode):
    """Massless feet: does slipping in ``mode`` give a slip velocity of its own sign and a
    non-negative normal force? (Landing with unloaded legs can give N = 0 up to rounding.)"""
    F = _forces_as(t, s, M, P, A, fx, fy, mode)
    if F[F_ERR] != 0.0:
        return False  # no determinate slip velocity in this direction
    direction = 1.0 if mode == SLIP_FORWARD else -1.0
    return F[F_NORMAL] >= -P[UM] and direction * F[F_SLIP] > 0.0


@jit
def contact_mode(t, s, M, P, A, fx, fy):
    """The consistent feet mode on the ground (feet of mass: at rest, vxf = 0): STICK if the
    feet are pressed down and friction holds them; else the slip direction the legs push them
    (massless feet: whose solved velocity agrees with it); FLIGHT if none is consistent."""
    F = _forces_as(t, s, M, P, A, fx, fy, np.int64(STICK))
    normal, friction = F[F_NORMAL], F[F_FRICTION]
    if normal > 0.0 and abs(friction) <= A[MUS_F] * normal:
        return STICK
    first, second = (SLIP_BACKWARD, SLIP_FORWARD) if friction > 0.0 else (SLIP_FORWARD, SLIP_BACKWARD)
    if P[MF] != 0.0:
        return first if normal > 0.0 else FLIGHT
    if _slip_consistent(t, s, M, P, A, fx, fy, first):
        return first
    if _slip_consistent(t, s, M, P, A, fx, fy, second):
        return second
    return FLIGHT


@jit
def _spring_as(t, s, M, P, A, fx, fy, feet_mode):
    F = np.empty(NF)
    copy_forces(_forces_as(t, s, M, P, A, fx, fy, feet_mode), F)
    keep = M[FEET]
    M[FEET] = feet_mode
    e = spring_energy(s, M, P, F)
    M[FEET] = keep
    return e


@jit
def massless_liftoff(t, s, M, P, A, fx, fy):
    """Massless feet unload: the legs relax at once to their unloaded shape (docs/model.md);
    the spring energy released is booked as an impact loss. If that shape reaches below the
    ground, the feet stay on it, unloaded, until the body comes back to its lift-off height."""
    F = _forces_as(t, s, M, P, A, fx, fy, M[FEET])
    before = _spring_as(t, s, M, P, A, fx, fy, M[FEET])
    lengths = (F[F_L1], F[F_L2])
    free = [P[FREE1], P[FREE2]]
    kinds = (P[FK1], P[FK2])
    for i in range(2):
        if kinds[i] == FREE_UNDEFINED:
            return ERR_FLIGHT
        if kinds[i] == FREE_KEEP:
            free[i] = lengths[i]
    l1, l2 = free[0], free[1]
    # D = A + r_A = B + r_B with A at (-a0x, -h) and B at (-b0x, -h) in (u, y) coordinates.
    ax_, bx_ = -P[A0X], -P[B0X]
    d = bx_ - ax_
    if d == 0.0:
        return ERR_SHAPE
    xa = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d)
    yy = l1 * l1 - xa * xa
    if yy < 0.0:
        return ERR_SHAPE
    u = ax_ + xa
    y = math.sqrt(yy) - P[H]
    A[SHAPE_U], A[SHAPE_Y], A[SHAPE_L1], A[SHAPE_L2] = u, y, l1, l2
    s[4] = s[0] - u
    s[5] = max(s[1] - y, 0.0)
    s[6], s[7] = s[2], s[3]
    M[FEET] = FLIGHT
    M[STOP1] = STOP_FREE
    M[STOP2] = STOP_FREE
    after = _spring_as(t, s, M, P, A, fx, fy, np.int64(FLIGHT))
    A[IMPACT] += before - after
    return OK


@jit
def _feet_event(t, s, M, P, A, fx, fy, k):
    """Feet switching function ``k`` of the current feet mode fired at (t, s)."""
    mode = M[FEET]
    massless = P[MF] == 0.0
    if mode == STICK and k < 2:
        new = SLIP_BACKWARD if k == 0 else SLIP_FORWARD
        if massless and not _slip_consistent(t, s, M, P, A, fx, fy, new):
            # Near the Painleve limit the slip law of massless feet can demand N < 0:
            # the feet unload instead, i.e. they lift off.
            return _liftoff(t, s, M, P, A, fx, fy)
        M[FEET] = new
        return OK
    if mode != STICK and mode != FLIGHT and k == 0:   # slip stops
        s[6] = 0.0
        new = contact_mode(t, s, M, P, A, fx, fy)
        if new == FLIGHT:
            new = SLIP_BACKWARD if mode == SLIP_FORWARD else SLIP_FORWARD
        M[FEET] = new
        return OK
    if mode != FLIGHT:                                 # lift-off
        return _liftoff(t, s, M, P, A, fx, fy)
    s[5] = 0.0                                         # touchdown
    if massless:
        # The feet land where they hang; the legs take the body's current height.
        before = _spring_as(t, s, M, P, A, fx, fy, np.int64(FLIGHT))
        keep6, keep7 = s[6], s[7]
        s[6], s[7] = 0.0, 0.0
        new = contact_mode(t, s, M, P, A, fx, fy)
        if new == FLIGHT:
            s[6], s[7] = keep6, keep7
            if s[3] >= 0.0:
                return OK   # a grazing touch at the body's lowest point: touch and go
            return ERR_TOUCHDOWN
        A[IMPACT] += before - _spring_as(t, s, M, P, A, fx, fy, np.int64(STICK))
        M[FEET] = new
        return OK
    # Plastic impact with Coulomb friction: the normal impulse m_f*|vz| also brings a
    # tangential one of at most mu times it (stopping the feet if mu_s allows).
    vz, vx = abs(s[7]), s[6]
    new_vx = coulomb_tangential(vx, vz, A[MUS_F], A[MUK_F])
    A[IMPACT] += 0.5 * P[MF] * (vz * vz + vx * vx - new_vx * new_vx)
    s[6], s[7] = new_vx, 0.0
    if _forces_as(t, s, M, P, A, fx, fy, np.int64(STICK))[F_NORMAL] <= 0.0:
        M[FEET] = FLIGHT   # the legs pull the stopped feet up harder than gravity: they leave
    elif s[6] > 0.0:
        M[FEET] = SLIP_FORWARD
    elif s[6] < 0.0:
        M[FEET] = SLIP_BACKWARD
    else:
        M[FEET] = contact_mode(t, s, M, P, A, fx, fy)
    return OK


@jit
def _liftoff(t, s, M, P, A, fx, fy):
    if t >= A[LIFT_FROM]:
        M[LIFTOFFS] += 1
    if P[MF] == 0.0:
        return massless_liftoff(t, s, M, P, A, fx, fy)
    M[FEET] = FLIGHT
    return OK


@jit
def _body_landing(s, M, P, A):
    """The body's bottom lands on the floor: a plastic impact (the floor's compliance carries
    the load that follows, not the landing), with a Coulomb-bounded tangential impulse, as
    the feet's touchdown. The kinetic energy lost is booked as an impact loss."""
    vz, vx = -s[3], s[2]
    if vz <= 0.0:
        return
    new_vx = coulomb_tangential(vx, vz, A[MUS_B], A[MUK_B])
    A[IMPACT] += 0.5 * P[M1] * (vz * vz + vx * vx - new_vx * new_vx)
    s[2], s[3] = new_vx, 0.0


@jit
def _axis_impact(t, s, M, P, A, fx, fy, ex, ey, short):
    """A stop of feet of mass engages along the axis (ex, ey) from the feet to the body: a
    plastic impact (see :func:`~vibro_ros.model.impacts.stop_impulse`), so that a fast
    approach does not overrun the stop by its speed over the stop's frequency; the kinetic
    energy lost is booked as an impact loss. ``short``: the stop holds the axis from
    shortening."""
    rate = ex * (s[2] - s[6]) + ey * (s[3] - s[7])
    if (rate >= 0.0) if short else (rate <= 0.0):
        return   # grazing: no approach speed into the stop
    before = kinetic_energy(s, P)
    j, new_vxf, leaves = stop_impulse(s, M, P, A, ex, ey, rate)
    s[2] += j * ex / P[M1]
    s[3] += j * ey / P[M1]
    s[6] = new_vxf
    if M[FEET] == FLIGHT or leaves:
        s[7] -= j * ey / P[MF]
        if leaves:
            M[FEET] = FLIGHT
    elif new_vxf > 0.0:
        M[FEET] = SLIP_FORWARD
    elif new_vxf < 0.0:
        M[FEET] = SLIP_BACKWARD
    else:
        M[FEET] = contact_mode(t, s, M, P, A, fx, fy)
    if M[BODY] != BODY_FREE and M[BODY] != BODY_RELEASED:
        # The impulse changed the body's velocity: its floor friction state follows it.
        M[BODY] = _body_tangential(t, s, M, P, A, fx, fy)
    A[IMPACT] += before - kinetic_energy(s, P)


@jit
def _stop_geometry(s, P, slot):
    """(length [m], axis x, axis y, lower limit, upper limit) of the stop in ``slot``: a leg's
    length along its axis (feet hinge -> D), or the fold stop's height of D above the feet's
    hinge line (axis up, no upper limit)."""
    ry = P[H] + (s[1] - s[5])
    if slot == FOLD:
        return ry, 0.0, 1.0, P[LFOLD], math.inf
    one = slot == STOP1
    rx = (P[A0X] if one else P[B0X]) + (s[0] - s[4])
    length = math.sqrt(rx * rx + ry * ry)
    if one:
        return length, rx / length, ry / length, P[LMIN1], P[LMAX1]
    return length, rx / length, ry / length, P[LMIN2], P[LMAX2]


@jit
def _stop_event(t, s, M, P, A, fx, fy, slot, k):
    """End stop ``slot`` (STOP1, STOP2 or FOLD): its switching function ``k`` fired."""
    state = M[slot]
    length, ex, ey, lmin, lmax = _stop_geometry(s, P, slot)
    if state == STOP_FREE:
        M[slot] = STOP_SHORT if k == 0 else STOP_LONG
        if P[MF] != 0.0:
            _axis_impact(t, s, M, P, A, fx, fy, ex, ey, k == 0)
    elif state == STOP_SHORT or state == STOP_LONG:
        # The stop would pull: released while the leg is still in it, else clear of it
        # (an undamped stop lets go exactly at zero depth).
        depth = lmin - length if state == STOP_SHORT else length - lmax
        M[slot] = STOP_FREE if depth <= 0.0 else state + 1
    else:
        M[slot] = state - 1 if k == 0 else STOP_FREE
    return OK


@jit
def _body_tangential(t, s, M, P, A, fx, fy):
    """Tangential state of the body pressed on the floor: sliding the way it moves, or, at
    rest, stuck if friction can hold it, else sliding the way the forces push it."""
    if s[2] > 0.0:
        return BODY_SLIP_FORWARD
    if s[2] < 0.0:
        return BODY_SLIP_BACKWARD
    keep = M[BODY]
    M[BODY] = BODY_STICK
    F = _forces_as(t, s, M, P, A, fx, fy, M[FEET])
    M[BODY] = keep
    nb, tb = F[F_NB], F[F_TB]
    if abs(tb) <= A[MUS_B] * nb:
        return BODY_STICK
    return BODY_SLIP_BACKWARD if tb > 0.0 else BODY_SLIP_FORWARD


@jit
def _body_event(t, s, M, P, A, fx, fy, k):
    """The body's floor-contact function ``k`` fired."""
    bm = M[BODY]
    d, _ = body_depth(P, s)
    if bm == BODY_FREE:
        _body_landing(s, M, P, A)
        M[BODY] = _body_tangential(t, s, M, P, A, fx, fy)
    elif bm == BODY_RELEASED and k == 0:
        M[BODY] = _body_tangential(t, s, M, P, A, fx, fy)
    elif bm == BODY_RELEASED:
        M[BODY] = BODY_FREE
    elif bm == BODY_STICK and k < 2:
        s[2] = 0.0
        M[BODY] = BODY_SLIP_BACKWARD if k == 0 else BODY_SLIP_FORWARD
    elif bm != BODY_STICK and k == 0:                 # sliding body stops
        s[2] = 0.0
        new = _body_tangential(t, s, M, P, A, fx, fy)
        if new != BODY_STICK:
            new = BODY_SLIP_BACKWARD if bm == BODY_SLIP_FORWARD else BODY_SLIP_FORWARD
        M[BODY] = new
    else:                                             # the floor would pull: released or clear
        M[BODY] = BODY_FREE if d <= 0.0 else BODY_RELEASED
    return OK


@jit
def transition(t, s, M, P, A, fx, fy, index):
    """Apply switching function ``index`` (layout's G_* slots) fired at (t, s)."""
    if index < 3:
        return _feet_event(t, s, M, P, A, fx, fy, index)
    if index < 7:
        return _stop_event(t, s, M, P, A, fx, fy, STOP1 if index < 5 else STOP2, (index - 3) % 2)
    if index < 10:
        return _body_event(t, s, M, P, A, fx, fy, index - 7)
    if index < 12:
        return _stop_event(t, s, M, P, A, fx, fy, FOLD, index - 10)
    # A zone edge (12-13 the feet's, 14-15 the body's; even: the edge on the left): the
    # friction coefficients change there; a mode they leave inconsistent switches at once
    # (settle).
    M[ZONE_F if index < 14 else ZONE_B] += -1 if index % 2 == 0 else 1
    set_friction(P, M, A)
    return OK


@jit
def settle(t, s, M, P, A, fx, fy, G, budget):
    """After a switch: a part whose state it left inconsistent (a switching function already
    < 0: e.g. a stop's or the floor's damper taking up load, or an impact changing the
    rates, changes the forces at once) switches at the same instant. At most ``budget`` switches; returns
    (outcome code, switches made). ``G`` (NG,): work space."""
    made = 0
    while made < budget:
        if switching_at(t, s, M, P, A, fx, fy, G) != 0.0:
            return ERR_PAINLEVE, made
        first = -1
        for i in range(NG):
            if G[i] < 0.0:
                first = i
                break
        if first < 0:
            return OK, made
        code = transition(t, s, M, P, A, fx, fy, first)
        made += 1
        if code != OK:
            return code, made
    return OK, made


__all__ = ["contact_mode", "massless_liftoff", "settle", "transition"]
