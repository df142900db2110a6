"""A gait: one setting of the sim's built-in excitation generator (no offsets).

The generator drives the body with ``F1x = amplitude_x*sin(omega*t + phase_x)`` and
``F1y = amplitude_y*sin(omega*t + phase_y)`` (paper axes, t the sim time since its reset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.model.params import AxisExcitation, Excitation, Params


@dataclass(frozen=True)
class Gait:
    """One excitation setting.

    amplitude_x, amplitude_y : force amplitudes [N] (>= 0); both 0 is the stop gait
    omega : excitation frequency [rad/s], both axes
    phase_x, phase_y : phases [rad] of the two axes (offsets are 0)
    """

    amplitude_x: float
    amplitude_y: float
    omega: float
    phase_x: float = 0.0
    phase_y: float = 0.0

    @property
    def force(self) -> float:
        """Force amplitude [N]: the norm of (amplitude_x, amplitude_y)."""
        return math.hypot(self.amplitude_x, self.amplitude_y)

    @property
    def is_stop(self) -> bool:
        """True when the gait applies no force."""
        return self.amplitude_x == 0.0 and self.amplitude_y == 0.0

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
        return Gait(self.amplitude_x * k, self.amplitude_y * k, self.omega, self.phase_x,
                    self.phase_y)

    def stopped(self) -> "Gait":
        """The stop gait of this family: amplitudes 0, omega and phases kept (so that the
        generator's phase stays continuous when the robot starts again)."""
        return Gait(0.0, 0.0, self.omega, self.phase_x, self.phase_y)

    def excitation(self) -> Excitation:
        """The model's generator for this gait."""
        return Excitation(AxisExcitation(self.amplitude_x, self.omega, self.phase_x, 0.0),
                          AxisExcitation(self.amplitude_y, self.omega, self.phase_y, 0.0))

    def parameters(self) -> dict[str, float]:
        """The sim's ROS parameter names and values of this gait (one atomic set)."""
        out: dict[str, float] = {}
        for axis, ex in (("x", self.excitation().x), ("y", self.excitation().y)):
            for name in ("amplitude", "omega", "phase", "offset"):
                out[f"excitation.{axis}.{name}"] = float(getattr(ex, name))
        return out

    @classmethod
    def from_params(cls, params: Params) -> "Gait":
        """The gait of a parameter set's generator; ValueError if it is not one gait (two
        frequencies or an offset)."""
        x, y = params.excitation.x, params.excitation.y
        if x.offset != 0.0 or y.offset != 0.0:
            raise ValueError(f"a gait has no offsets, got {x.offset!r} N / {y.offset!r} N")
        omega = x.omega if x.amplitude != 0.0 else y.omega
        if x.amplitude != 0.0 and y.amplitude != 0.0 and x.omega != y.omega:
            raise ValueError(f"a gait has one frequency, got omega_x = {x.omega!r} and "
                             f"omega_y = {y.omega!r} rad/s")
        return cls(abs(x.amplitude), abs(y.amplitude), omega,
                   wrap_angle(x.phase + (math.pi if x.amplitude < 0.0 else 0.0)),
                   wrap_angle(y.phase + (math.pi if y.amplitude < 0.0 else 0.0)))


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


__all__ = ["Gait", "wrap_angle"]
