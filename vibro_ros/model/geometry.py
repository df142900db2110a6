"""Rest geometry of the two legs and the exact static preloads (paper eqs. 2-7, 13).

Leg 1 joins hinge A on the feet to hinge D on the body (k1, c1, rest angle
``Params.leg1_rest_angle`` = the paper's phi20); leg 2 joins hinge B to D (k2, c2, rest angle
``Params.leg2_rest_angle`` = phi10). Relative coordinates of D with respect to the feet:
u (forward) and y (up), zero at rest. With h = l_db0*sin(phi10):

    r_A = (-h*cot(phi20) + u, h + y)   (A -> D),    r_B = (l_db0*cos(phi10) + u, h + y)   (B -> D)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.exceptions import SimulationError
from vibro_ros.model.params import Params


@dataclass(frozen=True)
class RestGeometry:
    """Leg vectors, lengths and preloads at the rest state (SI).

    a0x, b0x : x of A->D and B->D at rest [m];  h : height of D above the hinges [m]
    l10, l20 : rest lengths of legs 1 and 2 [m] (computed as the dynamics computes lengths,
        so that the rest state is an exact fixed point)
    e1, e2 : unit vectors A->D and B->D at rest
    p1, p2 : axial preloads [N], compression positive (eq. 13 solved exactly)
    """

    a0x: float
    b0x: float
    h: float
    l10: float
    l20: float
    e1: tuple[float, float]
    e2: tuple[float, float]
    p1: float
    p2: float


def rest_geometry(p: Params) -> RestGeometry:
    """Rest geometry and exact preloads for ``p`` (legs are never parallel: Params checks)."""
    leg1, leg2 = p.leg1_rest_angle, p.leg2_rest_angle
    h = p.l_db0 * math.sin(leg2)
    a0x = -h * math.cos(leg1) / math.sin(leg1)
    b0x = p.l_db0 * math.cos(leg2)
    # Same expression as the dynamics' lengths, so that dL = 0 exactly at rest.
    l10 = math.sqrt(a0x * a0x + h * h)
    l20 = math.sqrt(b0x * b0x + h * h)
    e1 = (a0x / l10, h / l10)
    e2 = (b0x / l20, h / l20)
    # P1*e1 + P2*e2 = m1*(-gt, gn): the legs alone carry the body's weight (eq. 13, exact),
    # on an incline both its components.
    det = e1[0] * e2[1] - e2[0] * e1[1]
    gt, gn = gravity_components(p)
    if gt == 0.0:
        weight = p.m1 * p.g
        p1 = -e2[0] * weight / det
        p2 = e1[0] * weight / det
    else:
        wx, wy = -p.m1 * gt, p.m1 * gn
        p1 = (wx * e2[1] - e2[0] * wy) / det
        p2 = (e1[0] * wy - wx * e1[1]) / det
    return RestGeometry(a0x, b0x, h, l10, l20, e1, e2, p1, p2)


def gravity_components(p: Params) -> tuple[float, float]:
    """Gravity in the ground's axes [m/s^2]: (forward component -g*sin(incline), normal
    magnitude g*cos(incline)); exactly (0, g) on level ground."""
    a = p.ground.incline
    if a == 0.0:
        return 0.0, p.g
    return -p.g * math.sin(a), p.g * math.cos(a)


def free_lengths(p: Params, geo: RestGeometry, current: tuple[float, float]) -> tuple[float, float]:
    """Unloaded lengths L_i0 + P_i/k_i [m]. A leg with neither stiffness nor preload keeps its
    ``current`` length (a pure damper relaxes to no particular length)."""
    out = []
    for k, pre, l0, lc, name in ((p.k1, geo.p1, geo.l10, current[0], "leg 1 (k1)"),
                                 (p.k2, geo.p2, geo.l20, current[1], "leg 2 (k2)")):
        if k > 0.0:
            out.append(l0 + pre / k)
        elif abs(pre) < 1e-9 * p.m1 * p.g:
            out.append(lc)
        else:
            raise SimulationError(f"{name} has zero stiffness but carries a preload of {pre:.6g} N: "
                                  "its unloaded length is undefined, so flight is undefined; give it "
                                  "stiffness or set foot_mass > 0")
    return out[0], out[1]


def free_configuration(geo: RestGeometry, lengths: tuple[float, float]) -> tuple[float, float]:
    """Relative coordinates (u, y) [m] of D with both legs at ``lengths`` (circle intersection,
    D above the hinges)."""
    l1, l2 = lengths
    # D = A + r_A = B + r_B, with A at (-a0x, -h) and B at (-b0x, -h) in (u, y) coordinates.
    ax_, bx_ = -geo.a0x, -geo.b0x
    d = bx_ - ax_
    if d == 0.0:
        raise SimulationError("hinges A and B coincide: the free configuration is undefined")
    xa = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d)
    yy = l1 * l1 - xa * xa
    if yy < 0.0:
        raise SimulationError(f"the unloaded legs (lengths {l1:.6g} m, {l2:.6g} m) cannot meet over "
                              f"hinges {abs(d):.6g} m apart")
    height = math.sqrt(yy)
    return ax_ + xa, height - geo.h
