"""Impacts of the hybrid model (compiled): the impulses of plastic touchdowns and end stops.

Pure functions of one lane's arrays (layout in :mod:`layout`); the transitions that apply
them are in :mod:`events`. The friction coefficients are those under the feet (A[MUS_F],
A[MUK_F]) or the body, as the caller passes them.
"""

from __future__ import annotations

import math

from vibro_ros.model.jit import jit
from vibro_ros.model.layout import FEET, FLIGHT, M1, MF, MUK_F, MUS_F


@jit
def coulomb_tangential(vx, vz, mu_s, mu_k):
    """Tangential velocity [m/s] after a plastic impact that stops the normal speed ``vz``
    [m/s] (> 0): the tangential impulse is at most mu times the normal one, so ``vx`` stops
    if mu_s allows, else loses mu_k*vz (the feet's touchdown and the body's landing)."""
    if abs(vx) <= mu_s * vz:
        return 0.0
    return vx - math.copysign(mu_k * vz, vx)


@jit
def _slip_impulse(s, P, A, ex, ey, rate, sigma):
    """Axial impulse J of a plastic stop impact with the feet on the ground sliding in
    direction ``sigma`` (+1 forward) during it: the ground's normal impulse J*ey, its
    friction impulse mu_k*J*ey against the sliding. Returns (J, feet vx after), or (nan, 0)
    where that sliding is not consistent."""
    den = 1.0 / P[M1] + ex * (ex + sigma * A[MUK_F] * ey) / P[MF]
    if den <= 0.0:
        return math.nan, 0.0
    j = -rate / den
    new_vx = s[6] + j * (-ex - sigma * A[MUK_F] * ey) / P[MF]
    if j * ey >= 0.0 and sigma * new_vx > 0.0:
        return j, new_vx
    return math.nan, 0.0


@jit
def stop_impulse(s, M, P, A, ex, ey, rate):
    """Plastic impact of a stop of feet of mass along the axis (ex, ey): the impulse J (on the
    body +J*e, on the feet -J*e) that stops the rate along it. Feet on the ground take a
    normal impulse (never pulling) and a Coulomb-bounded tangential one: sliding feet go on
    sliding unless that is inconsistent, feet at rest stay if friction can hold them.
    Returns (J, feet vx after, feet leave the ground)."""
    m1, mf = P[M1], P[MF]
    j_free = -rate / (1.0 / m1 + 1.0 / mf)
    vxf_free = s[6] - j_free * ex / mf
    if M[FEET] == FLIGHT:
        return j_free, vxf_free, False
    vxf = s[6]
    # Feet held by friction (vxf -> 0): J = -m1*(rate + ex*vxf), ground impulse (Jt, J*ey).
    j_hold = -m1 * (rate + ex * vxf)
    hold = j_hold * ey >= 0.0 and abs(j_hold * ex - mf * vxf) <= A[MUS_F] * j_hold * ey
    first = 1.0 if vxf > 0.0 else -1.0
    if vxf != 0.0:
        j, new_vx = _slip_impulse(s, P, A, ex, ey, rate, first)
        if not math.isnan(j):
            return j, new_vx, False
    if hold:
        return j_hold, 0.0, False
    for sigma in (first, -first):
        j, new_vx = _slip_impulse(s, P, A, ex, ey, rate, sigma)
        if not math.isnan(j):
            return j, new_vx, False
    # No contact impulse fits (the stop pulls the feet up): they leave the ground.
    return j_free, vxf_free, True


__all__ = ["coulomb_tangential", "stop_impulse"]
