"""Equations of motion of each contact mode, switching functions and mode transitions.

One object serves both integrators (the real-time stepper and the solve_ivp reference).
It is written in scalar ``math`` on purpose: for a 2-DOF system numpy's per-call overhead
is larger than the arithmetic. The hybrid state vector ``s`` (length ``STATE_SIZE``):

    0 x1, 1 y1, 2 vx1, 3 vy1   body position [m] and velocity [m/s] (paper axes)
    4 xf, 5 zf, 6 vxf, 7 vzf   feet position and velocity (vxf of massless feet is the
                               algebraic slip velocity, stored for output)
    8 work_in, 9 damper_loss, 10 friction_loss   energy quadratures [J]

A switching function is a plain ``g(t, s) -> float``; a mode switch happens when one of the
mode's functions goes from >= 0 to < 0 (see :meth:`SuspensionDynamics.switching`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from vibro_ros.exceptions import SimulationError
from vibro_ros.model.geometry import RestGeometry, free_configuration, free_lengths, rest_geometry
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.state import Mode

STATE_SIZE = 11
# Normal force, relative to the weight, counted as zero when choosing a landing mode.
CONTACT_TOLERANCE = 1e-9
STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT = Mode.STICK, Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD, Mode.FLIGHT
# Names of each mode's switching functions, in the order switching() returns them.
SWITCH_NAMES = {
    STICK: ("slip_backward", "slip_forward", "liftoff"),
    SLIP_FORWARD: ("stop", "liftoff"),
    SLIP_BACKWARD: ("stop", "liftoff"),
    FLIGHT: ("touchdown",),
}


@dataclass(frozen=True)
class FlightShape:
    """Leg configuration of idealized massless feet in flight (legs unloaded).

    u, y : relative coordinates of D over the feet [m];  l1, l2 : leg lengths [m]
    """

    u: float
    y: float
    l1: float
    l2: float


class Forces(NamedTuple):
    """Forces at one instant (SI). fh, fv: total leg force on the body; normal, friction:
    ground reaction on the feet; slip: feet velocity; s1, s2: axial leg forces (compression
    positive); l1, l2 and l1dot, l2dot: leg lengths and rates; f1x, f1y: total excitation."""

    fh: float
    fv: float
    normal: float
    friction: float
    slip: float
    s1: float
    s2: float
    l1: float
    l2: float
    l1dot: float
    l2dot: float
    f1x: float
    f1y: float


class SuspensionDynamics:
    """The hybrid model of one parameter set. Stateless apart from the excitation in use."""

    def __init__(self, params: Params, excitation: Excitation | None = None) -> None:
        self.params = params
        self.geometry: RestGeometry = rest_geometry(params)
        self.excitation = excitation or params.excitation
        self.massless = params.foot_mass == 0.0
        self._unload_margin = CONTACT_TOLERANCE * params.m1 * params.g
        geo = self.geometry
        # Constants of the hot path as one tuple: a single attribute read per evaluation.
        self._legs = (geo.a0x, geo.b0x, geo.h, geo.l10, geo.l20, geo.p1, geo.p2,
                      params.k1, params.k2, params.c1, params.c2, 0.0, 0.0)
        # Rounding of the preload balance, measured with the same arithmetic the forces use,
        # so that the rest state is an exact fixed point (no creep).
        f = self.forces(0.0, [0.0] * STATE_SIZE, STICK, 0.0, 0.0, None)
        self._legs = self._legs[:11] + (f.fh, f.fv - params.m1 * params.g)

    @property
    def excitation(self) -> Excitation:
        """The built-in generator in use (replaceable between steps)."""
        return self._excitation

    @excitation.setter
    def excitation(self, ex: Excitation) -> None:
        self._excitation = ex
        self._ex = (ex.x.amplitude, ex.x.omega, ex.x.phase, ex.x.offset,
                    ex.y.amplitude, ex.y.omega, ex.y.phase, ex.y.offset)

    # ----------------------------------------------------------------- forces
    def forces(self, t: float, s, mode: Mode, fx_ext: float, fy_ext: float,
               shape: FlightShape | None) -> Forces:
        """All forces of ``mode`` at time ``t`` [s] and state ``s`` with external force [N]."""
        ax_, wx, phx, ox, ay_, wy, phy, oy = self._ex
        f1x = ax_ * math.sin(wx * t + phx) + ox + fx_ext
        f1y = ay_ * math.sin(wy * t + phy) + oy + fy_ext
        massless = self.massless
        if mode is FLIGHT and massless:
            if shape is None:
                raise SimulationError("massless feet in flight need their flight shape")
            return Forces(0.0, 0.0, 0.0, 0.0, s[2], 0.0, 0.0, shape.l1, shape.l2, 0.0, 0.0, f1x, f1y)
        a0x, b0x, h, l10, l20, p1, p2, k1, k2, c1, c2, rx, ry_ = self._legs
        u = s[0] - s[4]
        y = s[1] - s[5]
        du = s[2] if massless else s[2] - s[6]
        dy = s[3] - s[7]
        r1x = a0x + u
        r2x = b0x + u
        ry = h + y
        l1 = math.sqrt(r1x * r1x + ry * ry)
        l2 = math.sqrt(r2x * r2x + ry * ry)
        e1x, e1y, e2x, e2y = r1x / l1, ry / l1, r2x / l2, ry / l2
        l1dot = e1x * du + e1y * dy
        l2dot = e2x * du + e2y * dy
        s1 = p1 + k1 * (l10 - l1) - c1 * l1dot
        s2 = p2 + k2 * (l20 - l2) - c2 * l2dot
        fh = s1 * e1x + s2 * e2x - rx
        fv = s1 * e1y + s2 * e2y - ry_
        if massless:
            normal, friction, slip = fv, fh, 0.0
            if mode is SLIP_FORWARD or mode is SLIP_BACKWARD:
                # Feet velocity v from the feet's force balance F_h(v) = -mu_k*sign(v)*N(v);
                # the forces depend on v linearly through the dampers (du = vx1 - v).
                sgn = 1.0 if mode is SLIP_FORWARD else -1.0
                mk = self.params.mu_k * sgn
                chh = c1 * e1x * e1x + c2 * e2x * e2x
                chv = c1 * e1x * e1y + c2 * e2x * e2y
                den = chh + mk * chv
                if den <= 0.0:
                    raise SimulationError(
                        f"at t = {t:.9f} s massless feet slipping {mode.name}: the dampers' horizontal action "
                        f"({chh:.6g}) is overcome by friction coupling ({-mk * chv:.6g} N*s/m), so the "
                        "slip velocity is indeterminate (Painleve paradox); set foot_mass > 0")
                slip = -(fh + mk * fv) / den
                fh += slip * chh
                fv += slip * chv
                s1 += c1 * e1x * slip
                s2 += c2 * e2x * slip
                l1dot -= e1x * slip
                l2dot -= e2x * slip
                normal, friction = fv, fh
        else:
            p = self.params
            normal = fv + p.foot_mass * p.g
            slip = s[6]
            if mode is STICK:
                friction = fh
            elif mode is FLIGHT:
                normal = friction = 0.0
            else:
                friction = -p.mu_k * normal * (1.0 if mode is SLIP_FORWARD else -1.0)
        return Forces(fh, fv, normal, friction, slip, s1, s2, l1, l2, l1dot, l2dot, f1x, f1y)

    # ------------------------------------------------------------- derivative
    def derivative(self, t: float, s, mode: Mode, fx_ext: float, fy_ext: float,
                   shape: FlightShape | None) -> list[float]:
        """ds/dt of the hybrid state in ``mode`` (see the module docstring for the layout)."""
        return self.rates(s, mode, self.forces(t, s, mode, fx_ext, fy_ext, shape))

    def rates(self, s, mode: Mode, f: Forces) -> list[float]:
        """ds/dt from the state and the forces already evaluated for it."""
        p = self.params
        m1 = p.m1
        vx, vy = s[2], s[3]
        power = f.f1x * vx + f.f1y * vy
        damp = p.c1 * f.l1dot * f.l1dot + p.c2 * f.l2dot * f.l2dot
        if self.massless:
            if mode is FLIGHT:
                return [vx, vy, f.f1x / m1, f.f1y / m1 - p.g, vx, vy, 0.0, 0.0, power, 0.0, 0.0]
            ax = (f.fh + f.f1x) / m1
            ay = (f.fv + f.f1y) / m1 - p.g
            return [vx, vy, ax, ay, f.slip, 0.0, 0.0, 0.0, power, damp, -f.friction * f.slip]
        mf = p.foot_mass
        ax = (f.fh + f.f1x) / m1
        ay = (f.fv + f.f1y) / m1 - p.g
        if mode is STICK:
            return [vx, vy, ax, ay, 0.0, 0.0, 0.0, 0.0, power, damp, 0.0]
        if mode is FLIGHT:
            return [vx, vy, ax, ay, s[6], s[7], -f.fh / mf, -f.fv / mf - p.g, power, damp, 0.0]
        return [vx, vy, ax, ay, s[6], 0.0, (f.friction - f.fh) / mf, 0.0, power, damp,
                -f.friction * s[6]]

    # -------------------------------------------------------------- switching
    def switching(self, t: float, s, mode: Mode, fx_ext: float, fy_ext: float,
                  shape: FlightShape | None) -> tuple[float, ...]:
        """Values of ``mode``'s switching functions (names in ``SWITCH_NAMES[mode]``); the mode
        ends when one goes from >= 0 to < 0."""
        if mode is FLIGHT:
            return (s[5],)
        return self.switching_from(s, mode, self.forces(t, s, mode, fx_ext, fy_ext, shape))

    def switching_from(self, s, mode: Mode, f: Forces) -> tuple[float, ...]:
        """Switching values from forces already evaluated for (s, mode)."""
        if mode is FLIGHT:
            return (s[5],)
        # Lift-off at N = -CONTACT_TOLERANCE*m1*g, not at 0, so that a landing accepted with
        # N ~ 0 (see _slip_consistent) starts with its lift-off function armed (>= 0).
        unload = f.normal + self._unload_margin
        if mode is STICK:
            limit = self.params.mu_s * f.normal
            return (limit - f.friction, limit + f.friction, unload)
        direction = 1.0 if mode is SLIP_FORWARD else -1.0
        return (direction * f.slip, unload)

    # ------------------------------------------------------------- transition
    def contact_mode(self, t: float, s, fx_ext: float, fy_ext: float) -> Mode:
        """The consistent contact mode for feet on the ground (massive feet: at rest, vxf = 0).

        STICK if the feet at rest are pressed down and friction can hold them; else the slip
        direction whose solved feet velocity and normal force agree with it (massless feet
        may land already sliding); FLIGHT if no contact mode is consistent.
        """
        f = self.forces(t, s, STICK, fx_ext, fy_ext, None)
        if f.normal > 0.0 and abs(f.friction) <= self.params.mu_s * f.normal:
            return STICK
        # Friction opposes the slip, so the feet slide the way the legs push them (-T) first.
        first, second = (SLIP_BACKWARD, SLIP_FORWARD) if f.friction > 0.0 else (SLIP_FORWARD, SLIP_BACKWARD)
        if not self.massless:
            return first if f.normal > 0.0 else FLIGHT
        for candidate in (first, second):
            if self._slip_consistent(t, s, candidate, fx_ext, fy_ext):
                return candidate
        return FLIGHT

    def _slip_consistent(self, t: float, s, mode: Mode, fx_ext: float, fy_ext: float) -> bool:
        """Massless feet: does slipping in ``mode`` give a slip velocity of its own sign and a
        non-negative normal force? (Landing with unloaded legs can give N = 0 up to rounding:
        the feet then slide along unloaded until the springs take up load.)"""
        try:
            g = self.forces(t, s, mode, fx_ext, fy_ext, None)
        except SimulationError:
            return False  # no determinate slip velocity in this direction
        direction = 1.0 if mode is SLIP_FORWARD else -1.0
        return g.normal >= -self._unload_margin and direction * g.slip > 0.0

    def transition(self, t: float, s: list[float], mode: Mode, event: str, fx_ext: float,
                   fy_ext: float, shape: FlightShape | None = None
                   ) -> tuple[Mode, list[float], FlightShape | None, float]:
        """Mode after ``event`` fired in ``mode`` at (t, s); ``shape``: the flight shape in use.

        Returns (new mode, state (a new list), flight shape or None, impact loss [J]).
        """
        s = list(s)
        p = self.params
        loss = 0.0
        if event in ("slip_backward", "slip_forward"):
            new = SLIP_BACKWARD if event == "slip_backward" else SLIP_FORWARD
            if self.massless and not self._slip_consistent(t, s, new, fx_ext, fy_ext):
                # Near the Painleve limit the slip law of massless feet can demand N < 0:
                # the feet unload instead, i.e. they lift off.
                return self._massless_liftoff(t, s, mode, fx_ext, fy_ext)
        elif event == "stop":
            s[6] = 0.0
            new = self.contact_mode(t, s, fx_ext, fy_ext)
            if new is FLIGHT:
                new = SLIP_BACKWARD if mode is SLIP_FORWARD else SLIP_FORWARD
        elif event == "liftoff":
            if self.massless:
                return self._massless_liftoff(t, s, mode, fx_ext, fy_ext)
            new = FLIGHT
        elif event == "touchdown":
            s[5] = 0.0
            if self.massless:
                # The feet land where they hang; the legs take the body's current height.
                landed = s[:6] + [0.0, 0.0] + s[8:]
                new = self.contact_mode(t, landed, fx_ext, fy_ext)
                if new is FLIGHT:
                    if s[3] >= 0.0:
                        # A grazing touch at the body's lowest point: touch and go.
                        return FLIGHT, s, shape, 0.0
                    raise SimulationError(
                        f"touchdown at t = {t:.9f} s with legs pulling the feet up (no contact "
                        "mode gives a normal force >= 0; a steep leg makes the slip law of "
                        "massless feet indeterminate): set foot_mass > 0")
                loss = (self.spring_energy(t, s, FLIGHT, fx_ext, fy_ext, shape)
                        - self.spring_energy(t, landed, STICK, fx_ext, fy_ext, None))
                s = landed
            else:
                # Plastic impact with Coulomb friction: the normal impulse m_f*|vz| also brings
                # a tangential one of at most mu times it (stopping the feet if mu_s allows).
                vz, vx = abs(s[7]), s[6]
                if abs(vx) <= p.mu_s * vz:
                    new_vx = 0.0
                else:
                    new_vx = vx - math.copysign(p.mu_k * vz, vx)
                loss = 0.5 * p.foot_mass * (vz * vz + vx * vx - new_vx * new_vx)
                s[6], s[7] = new_vx, 0.0
                if self.forces(t, s, STICK, fx_ext, fy_ext, None).normal <= 0.0:
                    # The legs pull the stopped feet up harder than gravity: they leave again.
                    new = FLIGHT
                elif s[6] > 0.0:
                    new = SLIP_FORWARD
                elif s[6] < 0.0:
                    new = SLIP_BACKWARD
                else:
                    new = self.contact_mode(t, s, fx_ext, fy_ext)
        else:
            raise ValueError(f"unknown event {event!r}")
        return new, s, None, loss

    def _massless_liftoff(self, t: float, s: list[float], mode: Mode, fx_ext: float,
                          fy_ext: float) -> tuple[Mode, list[float], FlightShape | None, float]:
        """Massless feet unload: the legs relax at once to their unloaded shape (MODEL.md).

        If that shape reaches below the ground (a damper was still loaded at N = 0), the feet
        cannot hang there: they stay on the ground, unloaded, at the shape's horizontal place,
        and the ground is met again when the body comes back to its lift-off height.
        """
        before = self.spring_energy(t, s, mode, fx_ext, fy_ext, None)
        shape = self.flight_shape(t, s, mode, fx_ext, fy_ext)
        s[4] = s[0] - shape.u
        s[5] = max(s[1] - shape.y, 0.0)
        s[6], s[7] = s[2], s[3]
        return FLIGHT, s, shape, before - self.spring_energy(t, s, FLIGHT, fx_ext, fy_ext, shape)

    def flight_shape(self, t: float, s, mode: Mode, fx_ext: float, fy_ext: float) -> FlightShape:
        """Unloaded leg shape taken by massless feet at lift-off from (t, s, mode)."""
        f = self.forces(t, s, mode, fx_ext, fy_ext, None)
        lengths = free_lengths(self.params, self.geometry, (f.l1, f.l2))
        u, y = free_configuration(self.geometry, lengths)
        return FlightShape(u, y, lengths[0], lengths[1])

    # ----------------------------------------------------------------- energy
    def spring_energy(self, t: float, s, mode: Mode, fx_ext: float, fy_ext: float,
                      shape: FlightShape | None) -> float:
        """Spring potential P*dL + k*dL^2/2 of both legs [J], zero at rest."""
        return self.spring_energy_from(self.forces(t, s, mode, fx_ext, fy_ext, shape))

    def spring_energy_from(self, f: Forces) -> float:
        """Spring potential [J] from forces already evaluated (uses the leg lengths)."""
        geo, p = self.geometry, self.params
        d1 = geo.l10 - f.l1
        d2 = geo.l20 - f.l2
        return geo.p1 * d1 + 0.5 * p.k1 * d1 * d1 + geo.p2 * d2 + 0.5 * p.k2 * d2 * d2

    def kinetic_energy(self, s) -> float:
        """Kinetic energy of body and feet [J]."""
        p = self.params
        body = 0.5 * p.m1 * (s[2] * s[2] + s[3] * s[3])
        return body + 0.5 * p.foot_mass * (s[6] * s[6] + s[7] * s[7])

    def gravity_energy(self, s) -> float:
        """Gravity potential relative to rest [J]."""
        p = self.params
        return p.g * (p.m1 * s[1] + p.foot_mass * s[5])
