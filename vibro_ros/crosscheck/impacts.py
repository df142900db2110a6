"""The plastic impacts of the model's contacts, for the MuJoCo twin (plain Python floats).

vibro_ros's model engages its end stops and its floor with a plastic impact (docs/model.md):
the body landing on the floor, and the feet touching down, lose their sinking speed and a
Coulomb-bounded part of their sliding speed; a leg reaching a stop stops its rate by an axial impulse J (+J*e on the body,
-J*e on the feet), the feet on the ground taking a normal and a Coulomb-bounded tangential
impulse from it. MuJoCo's actuators carry the spring-damper that follows; these functions
give the velocity jumps at the step where a stop or the floor switches on
(:meth:`~vibro_ros.crosscheck.mujoco_model.MujocoRobots.gate`). One friction coefficient
``mu`` (MuJoCo has one): the twins' mu_s = mu_k.
"""

from __future__ import annotations

import math


def landing(vx: float, vz: float, mu: float) -> tuple[float, float]:
    """Velocity (vx, vz) [m/s] of the body landing on the floor, or of the feet touching down
    on the ground, at (vx, vz): vz -> 0, and the normal impulse m*|vz| brings a tangential one
    of at most mu times it."""
    if vz >= 0.0:
        return vx, vz
    sink = -vz
    return (0.0 if abs(vx) <= mu * sink else vx - math.copysign(mu * sink, vx)), 0.0


def _slip(vxf: float, ex: float, ey: float, rate: float, m1: float, mf: float, mu: float,
          sigma: float) -> tuple[float, float] | None:
    """(J, feet vx after) with the feet sliding in direction ``sigma`` during the impact (ground
    normal impulse J*ey, friction mu*J*ey against the sliding), None if inconsistent."""
    den = 1.0 / m1 + ex * (ex + sigma * mu * ey) / mf
    if den <= 0.0:
        return None
    j = -rate / den
    new_vx = vxf + j * (-ex - sigma * mu * ey) / mf
    return (j, new_vx) if j * ey >= 0.0 and sigma * new_vx > 0.0 else None


def stop_impulse(vxf: float, ex: float, ey: float, rate: float, m1: float, mf: float, mu: float,
                 on_ground: bool) -> tuple[float, float, bool]:
    """The axial impulse J [N*s] of a stop engaging along the unit axis (ex, ey) (feet hinge ->
    hinge D) at the axis rate ``rate`` [m/s], feet vx ``vxf`` [m/s]: (J, feet vx after, feet
    leave the ground). Feet in flight: a free two-body impact. Feet on the ground: sliding
    feet go on sliding unless inconsistent, feet held if friction can, else sliding either
    way; if no ground impulse fits (the stop pulls the feet up) they leave the ground."""
    j_free = -rate / (1.0 / m1 + 1.0 / mf)
    vxf_free = vxf - j_free * ex / mf
    if not on_ground:
        return j_free, vxf_free, False
    j_hold = -m1 * (rate + ex * vxf)
    hold = j_hold * ey >= 0.0 and abs(j_hold * ex - mf * vxf) <= mu * j_hold * ey
    first = 1.0 if vxf > 0.0 else -1.0
    if vxf != 0.0:
        slip = _slip(vxf, ex, ey, rate, m1, mf, mu, first)
        if slip is not None:
            return slip[0], slip[1], False
    if hold:
        return j_hold, 0.0, False
    for sigma in (first, -first):
        slip = _slip(vxf, ex, ey, rate, m1, mf, mu, sigma)
        if slip is not None:
            return slip[0], slip[1], False
    return j_free, vxf_free, True


__all__ = ["landing", "stop_impulse"]
