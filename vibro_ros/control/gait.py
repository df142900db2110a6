"""A gait: one setting of the robot's exciter.

With the ideal generator (``excitation.model: force``) a gait is one setting of it (no
offsets): it drives the body with ``F1x = x_amplitude*sin(omega*t + x_phase)`` and
``F1y = y_amplitude*sin(omega*t + y_phase)`` (paper axes, t the sim time since its reset).

With the unbalanced exciter (``excitation.model: unbalanced``, vibro_ros.model.exciter) the
only thing a controller sets is the rotor speed: a *rotor gait* (``rotors`` set) is one rotor
speed command ``omega`` [rad/s] >= 0, and its amplitudes and phases are the force the rotors
make once they turn steadily at that speed (rotors*m*e*omega^2 along the force line for a
counter-rotating pair; a rotating m*e*omega^2 for one rotor), so that the planner compares
both kinds by their force amplitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import dataclasses

from vibro_ros.model.params import (EXCITATION_NAMES, AxisExcitation, Excitation, Params,
                                    Unbalanced)


@dataclass(frozen=True)
class Gait:
    """One excitation setting.

    x_amplitude, y_amplitude : force amplitudes [N] (>= 0); both 0 is the stop gait
    omega : excitation frequency [rad/s], both axes
    x_phase, y_phase : phases [rad] of the two axes (offsets are 0)
    rotors : None for the ideal generator; the unbalanced exciter's device for a rotor gait
        (omega is then the rotor speed command; see the module docstring and
        :meth:`of_rotors`)
    """

    x_amplitude: float
    y_amplitude: float
    omega: float
    x_phase: float = 0.0
    y_phase: float = 0.0
    rotors: Unbalanced | None = None

    @classmethod
    def of_rotors(cls, rotors: Unbalanced, speed: float) -> "Gait":
        """The rotor gait of ``rotors`` at the rotor speed command ``speed`` [rad/s] >= 0:
        amplitudes and phases of their steady force (rotor angles 0 at the reset)."""
        if not (math.isfinite(speed) and 0.0 <= speed <= rotors.max_speed):
            raise ValueError(f"a rotor gait's speed must be in [0, {rotors.max_speed!r}] rad/s "
                             f"(max_speed), got {speed!r}")
        if rotors.speed != 0.0:    # the device alone: gaits of one exciter compare equal
            rotors = dataclasses.replace(rotors, speed=0.0)
        a = rotors.unbalance * speed * speed
        d = rotors.direction
        if rotors.rotors == 2:
            # mirror images about the force line: 2*m*e*w^2*cos(w*t) along it
            x, y = 2.0 * a * math.cos(d), 2.0 * a * math.sin(d)
            return cls(abs(x), abs(y), float(speed), math.pi / 2 + (math.pi if x < 0 else 0.0),
                       math.pi / 2 + (math.pi if y < 0 else 0.0), rotors)
        # one rotor: m*e*w^2 turning from the force line
        return cls(a, a, float(speed), wrap_angle(d + math.pi / 2), wrap_angle(d), rotors)

    @property
    def rotor_speed(self) -> float | None:
        """The rotor speed command [rad/s] of a rotor gait (None for the ideal generator)."""
        return None if self.rotors is None else self.omega

    @property
    def drive(self) -> tuple:
        """What stays the same along a family of gaits that differ only in force: omega and
        the phases for the ideal generator, the device for rotor gaits (their omega is the
        rotor speed, which grows with the force)."""
        if self.rotors is not None:
            return ("rotors", self.rotors)
        return (self.omega, self.x_phase, self.y_phase)

    @property
    def force(self) -> float:
        """Force amplitude [N]: the norm of (x_amplitude, y_amplitude)."""
        return math.hypot(self.x_amplitude, self.y_amplitude)

    @property
    def is_stop(self) -> bool:
        """True when the gait applies no force."""
        return self.x_amplitude == 0.0 and self.y_amplitude == 0.0

    @property
    def period(self) -> float:
        """Excitation period 2*pi/omega [s] (inf for omega = 0)."""
        return 2.0 * math.pi / self.omega if self.omega > 0.0 else math.inf

    def scaled(self, force: float) -> "Gait":
        """The same family (omega, phases, direction) with force amplitude ``force`` [N]."""
        f = self.force
        if f == 0.0:
            raise ValueError("a stop gait has no direction to scale")
        k = force / f
        if self.rotors is not None:    # the force grows with the rotor speed squared
            return Gait.of_rotors(self.rotors, min(self.omega * math.sqrt(k),
                                                   self.rotors.max_speed))
        return Gait(self.x_amplitude * k, self.y_amplitude * k, self.omega, self.x_phase,
                    self.y_phase)

    def stopped(self) -> "Gait":
        """The stop gait of this family: amplitudes 0, omega and phases kept (so that the
        generator's phase stays continuous when the robot starts again); rotors at speed 0
        for a rotor gait."""
        if self.rotors is not None:
            return Gait.of_rotors(self.rotors, 0.0)
        return Gait(0.0, 0.0, self.omega, self.x_phase, self.y_phase)

    def excitation(self) -> Excitation:
        """The model's exciter for this gait (a rotor gait: the unbalanced exciter with its
        start command at the gait's speed, the rotors starting at rest)."""
        if self.rotors is not None:
            return Excitation(model="unbalanced",
                              unbalanced=dataclasses.replace(self.rotors, speed=self.omega))
        return Excitation(AxisExcitation(self.x_amplitude, self.omega, self.x_phase, 0.0),
                          AxisExcitation(self.y_amplitude, self.omega, self.y_phase, 0.0))

    def parameters(self) -> dict[str, float]:
        """The sim's ROS parameter names (the dotted file names) and values of this gait,
        every excitation entry (one atomic set); a rotor gait's is its rotor speed command
        (the sweep's ``excitation.unbalanced.speed``: a rotor gait is never set as a
        parameter, the rotors are commanded on ``commands``)."""
        if self.rotors is not None:
            return {"excitation.unbalanced.speed": float(self.omega)}
        values = {"x_amplitude": self.x_amplitude, "y_amplitude": self.y_amplitude,
                  "x_omega": self.omega, "y_omega": self.omega, "x_phase": self.x_phase,
                  "y_phase": self.y_phase, "x_offset": 0.0, "y_offset": 0.0}
        return {EXCITATION_NAMES[name][0]: float(v) for name, v in values.items()}

    @classmethod
    def held(cls, params: Params) -> "Gait":
        """What a controller holds the robot of ``params`` with before it has a plan: the
        stop gait (no force, no offset) at the generator's frequency, so the phase goes on
        where the map's gait starts; the rotors at 0 with the unbalanced exciter."""
        ex = params.excitation
        if ex.model == "unbalanced":
            return cls.of_rotors(ex.unbalanced, 0.0)
        x, y = ex.x, ex.y
        return cls(0.0, 0.0, x.omega if x.amplitude != 0.0 or y.amplitude == 0.0 else y.omega)

    @classmethod
    def from_params(cls, params: Params) -> "Gait":
        """The gait of a parameter set's generator; ValueError if it is not one gait (two
        frequencies or an offset); the rotor gait of its start command with the unbalanced
        exciter."""
        if params.excitation.model == "unbalanced":
            u = params.excitation.unbalanced
            if u.speed < 0.0:
                raise ValueError(f"a rotor gait turns the rotors forward, got "
                                 f"excitation.unbalanced.speed = {u.speed!r} rad/s")
            return cls.of_rotors(dataclasses.replace(u, speed=0.0), u.speed)
        x, y = params.excitation.x, params.excitation.y
        if x.offset != 0.0 or y.offset != 0.0:
            raise ValueError(f"a gait has no offsets, got {x.offset!r} N / {y.offset!r} N")
        omega = x.omega if x.amplitude != 0.0 else y.omega
        if x.amplitude != 0.0 and y.amplitude != 0.0 and x.omega != y.omega:
            raise ValueError(f"a gait has one frequency, got x_omega = {x.omega!r} and "
                             f"y_omega = {y.omega!r} rad/s")
        return cls(abs(x.amplitude), abs(y.amplitude), omega,
                   wrap_angle(x.phase + (math.pi if x.amplitude < 0.0 else 0.0)),
                   wrap_angle(y.phase + (math.pi if y.amplitude < 0.0 else 0.0)))


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


__all__ = ["Gait", "wrap_angle"]
