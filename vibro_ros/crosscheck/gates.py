"""Switching the twin's end stops and floor per MuJoCo step (:class:`Gates`, used by
:meth:`~vibro_ros.crosscheck.mujoco_model.MujocoRobots.gate`).

Before each ``mj_step``, from the state at the step's start (MuJoCo tests its own contacts
once per step, too): a stop's actuator is on (control 1) while its leg is past it, the floor's
while the body is below it; the floor's friction bound on the body's horizontal joint is mu
times the floor's force. Where a stop or the floor switches on, the model's plastic impact
(:mod:`~vibro_ros.crosscheck.impacts`) sets the velocities first; so does the model's plastic
touchdown where the feet's sphere reaches the plane (MuJoCo's soft contact alone stops their
slide too late: over its time constant, while they bounce). Leg lengths come from the
joint positions as the MJCF's sites place the hinges (test: equal to MuJoCo's tendon lengths).
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.crosscheck.impacts import landing, stop_impulse
from vibro_ros.crosscheck.mjcf import MujocoSettings, import_mujoco
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.motion_check import leg_stop_lengths
from vibro_ros.model.params import Params

# Rows of the on/off state: short and long stop of leg 1, of leg 2, the floor.
SWITCHES = 5


class Gates:
    """Per robot: rest geometry, stop lengths, floor height and law, masses, friction and
    actuator ids (-1: none); ``joints``: index arrays q_bx, q_bz, q_fx, q_fz, v_bx, v_bz,
    v_fx, v_fz."""

    def __init__(self, model, params: list[Params], settings: MujocoSettings, joints) -> None:
        mujoco = import_mujoco()
        self.joints = joints
        geos = [rest_geometry(p) for p in params]
        self.a0x = np.array([g.a0x for g in geos])
        self.b0x = np.array([g.b0x for g in geos])
        self.h = np.array([g.h for g in geos])
        limits = [leg_stop_lengths(p) for p in params]
        self.limits = np.array([[lo1, hi1, lo2, hi2] for (lo1, hi1), (lo2, hi2) in limits]).T

        def actuator(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        n = len(params)
        self.ids = np.array([[actuator(f"stop_{side}_leg{i}_{k}") for k in range(n)]
                             for i in (1, 2) for side in ("short", "long")]
                            + [[actuator(f"floor{k}") for k in range(n)]])
        self.z_floor = np.array([-p.body_clearance for p in params])
        self.kg = np.array([p.ground_stiffness for p in params])
        self.cg = np.array([p.ground_damping for p in params])
        self.mu = np.array([settings.friction(p) for p in params])
        self.m1 = np.array([p.m1 for p in params])
        self.mf = np.array([settings.foot_mass(p) for p in params])
        self.was = np.zeros((SWITCHES, n), dtype=bool)
        self.feet_down = np.ones(n, dtype=bool)   # built resting on the plane

    def states(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(on (SWITCHES, n), leg lengths l1, l2, floor depth) at the joint positions ``q``."""
        q_bx, q_bz, q_fx, q_fz = self.joints[:4]
        u = q[q_bx] - q[q_fx]
        ry = self.h + q[q_bz] - q[q_fz]
        l1 = np.hypot(self.a0x + u, ry)
        l2 = np.hypot(self.b0x + u, ry)
        depth = self.z_floor - q[q_bz]
        lim = self.limits
        on = np.array([l1 < lim[0], l1 > lim[1], l2 < lim[2], l2 > lim[3], depth > 0.0])
        return on & (self.ids >= 0), l1, l2, depth

    def apply(self, model, data) -> None:
        q, v = data.qpos, data.qvel
        on, l1, l2, depth = self.states(q)
        for k in np.flatnonzero((on & ~self.was).any(axis=0)):
            self._impacts(q, v, int(k), on[:, k] & ~self.was[:, k], float(l1[k]), float(l2[k]))
        self.was = on
        self._touchdowns(q, v)
        present = self.ids >= 0
        data.ctrl[self.ids[present]] = on[present]
        v_bx, v_bz = self.joints[4], self.joints[5]
        normal = np.where(on[4], np.maximum(self.kg * depth - self.cg * v[v_bz], 0.0), 0.0)
        model.dof_frictionloss[v_bx] = self.mu * normal

    def _touchdowns(self, q, v) -> None:
        """Feet whose sphere reaches the plane at this step (it touches at q_fz <= 0): the
        model's plastic touchdown, their sinking speed gone and their sliding speed cut by at
        most mu times it (:func:`~vibro_ros.crosscheck.impacts.landing`)."""
        q_fz, v_fx, v_fz = self.joints[3], self.joints[6], self.joints[7]
        down = q[q_fz] <= 0.0
        for k in np.flatnonzero(down & ~self.feet_down):
            a, b = int(v_fx[k]), int(v_fz[k])
            v[a], v[b] = landing(float(v[a]), float(v[b]), float(self.mu[k]))
        self.feet_down = down

    def _impacts(self, q, v, k: int, engaged, l1: float, l2: float) -> None:
        """Robot ``k``: the plastic impacts of the stops and the floor in ``engaged``."""
        q_bx, q_bz, q_fx, q_fz, v_bx, v_bz, v_fx, v_fz = (int(j[k]) for j in self.joints)
        m1, mf, mu = float(self.m1[k]), float(self.mf[k]), float(self.mu[k])
        ry = float(self.h[k]) + q[q_bz] - q[q_fz]
        u = q[q_bx] - q[q_fx]
        for row, (x0, length) in enumerate(((self.a0x[k], l1), (self.a0x[k], l1),
                                            (self.b0x[k], l2), (self.b0x[k], l2))):
            if not engaged[row]:
                continue
            ex, ey = (float(x0) + u) / length, ry / length
            rate = ex * (v[v_bx] - v[v_fx]) + ey * (v[v_bz] - v[v_fz])
            short = row % 2 == 0
            if (rate >= 0.0) if short else (rate <= 0.0):
                continue   # grazing: no approach speed into the stop
            on_ground = q[q_fz] <= 0.0   # the feet's sphere touches the plane
            j, vxf, leaves = stop_impulse(float(v[v_fx]), ex, ey, rate, m1, mf, mu, on_ground)
            v[v_bx] += j * ex / m1
            v[v_bz] += j * ey / m1
            v[v_fx] = vxf
            if leaves or not on_ground:
                v[v_fz] -= j * ey / mf
        if engaged[4]:
            v[v_bx], v[v_bz] = landing(float(v[v_bx]), float(v[v_bz]), mu)


__all__ = ["Gates", "SWITCHES"]
