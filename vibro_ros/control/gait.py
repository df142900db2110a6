"""A gait: one setting of the sim's built-in excitation generator (no offsets).

The generator drives the body with ``F1x = x_amplitude*sin(omega*t + x_phase)`` and
``F1y = y_amplitude*sin(omega*t + y_phase)`` (paper axes, t the sim time since its reset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.model.params import EXCITATION_NAMES, AxisExcitation, Excitation, Params


@dataclass(frozen=True)
class Gait:
    """One excitation setting.

    x_amplitude, y_amplitude : force amplitudes [N] (>= 0); both 0 is the stop gait
    omega : excitation frequency [rad/s], both axes
    x_phase, y_phase : phases [rad] of the two axes (offsets are 0)
    """

    x_amplitude: float
    y_amplitude: float
    omega: float
    x_phase: float = 0.0
    y_phase: float = 0.0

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
        return Gait(self.x_amplitude * k, self.y_amplitude * k, self.omega, self.x_phase,
                    self.y_phase)

    def stopped(self) -> "Gait":
        """The stop gait of this family: amplitudes 0, omega and phases kept (so that the
        generator's phase stays continuous when the robot starts again)."""
        return Gait(0.0, 0.0, self.omega, self.x_phase, self.y_phase)

    def excitation(self) -> Excitation:
        """The model's generator for this gait."""
        return Excitation(AxisExcitation(self.x_amplitude, self.omega, self.x_phase, 0.0),
                          AxisExcitation(self.y_amplitude, self.omega, self.y_phase, 0.0))

    def parameters(self) -> dict[str, float]:
        """The sim's ROS parameter names (the dotted file names) and values of this gait,
        every excitation entry (one atomic set)."""
        values = {"x_amplitude": self.x_amplitude, "y_amplitude": self.y_amplitude,
                  "x_omega": self.omega, "y_omega": self.omega, "x_phase": self.x_phase,
                  "y_phase": self.y_phase, "x_offset": 0.0, "y_offset": 0.0}
        return {EXCITATION_NAMES[name][0]: float(v) for name, v in values.items()}

    @classmethod
    def from_params(cls, params: Params) -> "Gait":
        """The gait of a parameter set's generator; ValueError if it is not one gait (two
        frequencies or an offset)."""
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
