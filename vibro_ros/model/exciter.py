"""The unbalanced exciter: rotors carrying an eccentric mass, driven by a speed-controlled motor.

``excitation.model = "unbalanced"`` replaces the ideal generator (``"force"``, the paper's
model) by one rotor, or two counter-rotating rotors, each with unbalance ``m*e`` [kg*m].
Rotor i turns by its angle ``alpha_i`` (positive in its own sense of rotation, 0 at the
reset); its eccentric mass sits at ``theta_i = direction + d_i*alpha_i`` from the forward axis
(paper axes: x forward, y up), with ``d_1 = +1`` (counter-clockwise seen from +z of ROS,
i.e. from the robot's left side) and ``d_2 = -1``. The force on the body is the reaction of the
mass's acceleration about its axle::

    F_i = m*e * (w^2*cos(theta) + d*dw*sin(theta),  w^2*sin(theta) - d*dw*cos(theta))

With two rotors at one speed the sideways parts cancel and the force acts along the line
``direction`` with amplitude ``2*m*e*w^2`` (the directed vibrators of vibratory conveyors);
the rotors' phase offset (both start at ``direction``, mirror images about that line) is
what points the force.

The motor: the speed follows its command ``w_c`` with the first-order law
``dw/dt = (w_c - w)/time_constant``, the acceleration clipped to ``max_acceleration``; the
command is limited to ``max_speed``. The rotor's motion is independent of the body's (an
"ideal" energy source: the body's vibration does not load the motor), so with a command held
over a period the law is solved in closed form (:func:`rotor_motion`): the kernel's force
follows the rotor's angle exactly inside each period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.jit import jit
from vibro_ros.model.layout import (AMAX, ME, RDIR, ROT_A1, ROT_A2, ROT_T0, ROT_W1, ROT_W2, ROTORS,
                                    TAU, WC1, WC2)

EXCITER_MODELS = ("force", "unbalanced")
# (lower, upper, lower inclusive, description) of the unbalanced exciter's fields; the upper
# bound is excluded (direction's pi included). Every bound is finite, far beyond any real
# device yet inside what the model integrates exactly: rotor speeds as the generator's omega
# (1e4 rad/s: the rotor angle w*t stays an exact angle over any run), an unbalance of 100 kg
# at 1 m, a motor reaching 1e4 rad/s in 0.1 ms (1e8 rad/s^2) or a time constant of 1000 s.
# The force they make is bounded again by force_limit (validate_unbalanced).
MAX_ROTOR_SPEED = 1e4    # [rad/s], as EXCITATION_RANGES' omega
UNBALANCED_RANGES: dict[str, tuple[float, float, bool, str]] = {
    "unbalance": (0.0, 100.0, True, "unbalance m*e of each rotor [kg*m]"),
    "direction": (-math.pi, math.pi, True, "line of the rotors' force from the forward axis, "
                                           "upward positive [rad]"),
    "time_constant": (0.0, 1e3, False, "the motor's speed time constant [s]"),
    "max_speed": (0.0, MAX_ROTOR_SPEED, False, "largest rotor speed command |w| [rad/s]"),
    "max_acceleration": (0.0, 1e8, False, "largest rotor acceleration |dw/dt| [rad/s^2]"),
    "speed": (-MAX_ROTOR_SPEED, MAX_ROTOR_SPEED, False,
              "rotor speed command at the start [rad/s], |speed| <= max_speed; the rotors "
              "start at rest"),
}
ROTOR_COUNTS = (1, 2)


@dataclass(frozen=True)
class Unbalanced:
    """The unbalanced exciter's device data (validated by :class:`Params`).

    Defaults are config/unbalanced.yaml's device (see there for where the numbers come from).

    Attributes
    ----------
    rotors : int
        1 (one rotor: a rotating force) or 2 (counter-rotating pair: a directed force).
    unbalance : float
        m*e of each rotor [kg*m].
    direction : float
        Angle of the rotors' common force line from the forward axis, upward positive [rad].
    time_constant : float
        The motor's first-order speed time constant [s], > 0.
    max_speed : float
        Largest |rotor speed command| [rad/s].
    max_acceleration : float
        Largest |rotor acceleration| [rad/s^2].
    speed : float
        Rotor speed command at the start [rad/s]; the rotors start at rest.
    """

    rotors: int = 2
    unbalance: float = 0.0786
    direction: float = math.pi / 4
    time_constant: float = 0.15
    max_speed: float = 60.0
    max_acceleration: float = 400.0
    speed: float = 0.0

    def amplitude(self, speed: float) -> float:
        """Force amplitude [N] of all rotors turning steadily at ``speed`` [rad/s] with their
        masses aligned (rotors * m*e * w^2)."""
        return self.rotors * self.unbalance * speed * speed


@dataclass(frozen=True)
class AxisExcitation:
    """One axis of the built-in periodic force: ``amplitude*sin(omega*t + phase) + offset``.

    Attributes
    ----------
    amplitude : float
        Amplitude [N].
    omega : float
        Angular frequency [rad/s], >= 0.
    phase : float
        Phase at t = 0 [rad].
    offset : float
        Constant part [N].
    """

    amplitude: float = 0.0
    omega: float = 0.0
    phase: float = 0.0
    offset: float = 0.0

    def force(self, t: float) -> float:
        """The force at a time.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        float
            amplitude*sin(omega*t + phase) + offset [N].
        """
        return self.amplitude * math.sin(self.omega * t + self.phase) + self.offset


@dataclass(frozen=True)
class Excitation:
    """The built-in exciter acting on the body (paper axes).

    Attributes
    ----------
    x : AxisExcitation
        The ideal generator's forward component F1x (model "force").
    y : AxisExcitation
        The ideal generator's upward component F1y (model "force").
    model : str
        "force": the ideal generator ``x``, ``y`` (the paper's model); "unbalanced": the
        rotors of ``unbalanced`` instead (:mod:`vibro_ros.model.exciter`).
    unbalanced : Unbalanced
        The unbalanced exciter's device data (used with model "unbalanced").
    """

    x: AxisExcitation = field(default_factory=AxisExcitation)
    y: AxisExcitation = field(default_factory=AxisExcitation)
    model: str = "force"
    unbalanced: Unbalanced = field(default_factory=Unbalanced)

    def force(self, t: float) -> tuple[float, float]:
        """The generator's force at a time.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        tuple of float, shape (2,)
            (F1x, F1y) [N], paper axes, of the ideal generator (model "force").
        """
        return self.x.force(t), self.y.force(t)


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"parameter {name!r} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"parameter {name!r} must be finite, got {value!r}")
    return value


def validate_unbalanced(u: Unbalanced, force_limit: float | None) -> None:
    """Check ``u`` (numbers made floats in place); ConfigError naming the field.

    ``force_limit`` [N]: the largest force the model integrates (params.force_limit), checked
    where the rotors drive the model (None: they do not)."""
    if isinstance(u.rotors, bool) or u.rotors not in ROTOR_COUNTS:
        raise ConfigError(f"parameter 'excitation.unbalanced.rotors' must be 1 or 2, got {u.rotors!r}")
    object.__setattr__(u, "rotors", int(u.rotors))
    for name, (lower, upper, inclusive, what) in UNBALANCED_RANGES.items():
        full = f"excitation.unbalanced.{name}"
        value = _number(full, getattr(u, name))
        below = value < lower if inclusive else value <= lower
        if below or value > upper or (value == upper and not math.isinf(upper)
                                      and name != "direction"):
            bracket = "[" if inclusive else "("
            raise ConfigError(f"parameter {full!r} ({what}) = {value!r} is outside the allowed "
                              f"range {bracket}{lower:g}, {upper:g}{']' if name == 'direction' else ')'}")
        object.__setattr__(u, name, value)
    if abs(u.speed) > u.max_speed:
        raise ConfigError(f"parameter 'excitation.unbalanced.speed' = {u.speed!r} rad/s exceeds "
                          f"max_speed = {u.max_speed!r} rad/s")
    if force_limit is None:
        return
    peak = u.rotors * u.unbalance * math.hypot(u.max_speed ** 2, u.max_acceleration)
    if peak > force_limit:
        raise ConfigError(f"excitation.unbalanced: rotors*m*e*|(w^2, dw/dt)| at the limits = "
                          f"{peak:.6g} N exceeds {force_limit:.6g} N, more than the model can "
                          "integrate (1000 body weights)")


@jit
def rotor_motion(w0, wc, tau, amax, dt):
    """A rotor's motion ``dt`` [s] after it turned at ``w0`` [rad/s] with the command ``wc``
    held: (angle turned [rad], speed [rad/s], acceleration [rad/s^2]), in closed form.

    dw/dt = clip((wc - w)/tau, -amax, amax): a ramp at amax while the speed error exceeds
    amax*tau, then the exponential approach."""
    err = wc - w0
    sgn = 1.0 if err >= 0.0 else -1.0
    knee = tau * amax
    angle = 0.0
    if abs(err) > knee:
        ramp = (abs(err) - knee) / amax
        if dt <= ramp:
            return w0 * dt + 0.5 * sgn * amax * dt * dt, w0 + sgn * amax * dt, sgn * amax
        angle = w0 * ramp + 0.5 * sgn * amax * ramp * ramp
        w0 = wc - sgn * knee
        dt = dt - ramp
    decay = math.exp(-dt / tau)
    lag = w0 - wc
    # -expm1: (1 - exp(-dt/tau)) without cancellation for dt << tau.
    angle += wc * dt - lag * tau * math.expm1(-dt / tau)
    return angle, wc + lag * decay, -lag * decay / tau


@jit
def rotor_force(me, direction, sense, alpha, w, dw):
    """(fx, fy) [N] on the body of one rotor of unbalance ``me`` [kg*m] at angle ``alpha``
    [rad], speed ``w`` [rad/s] and acceleration ``dw`` [rad/s^2] turning in ``sense`` (+1/-1)."""
    theta = direction + sense * alpha
    c, s = math.cos(theta), math.sin(theta)
    w2 = w * w
    return me * (w2 * c + sense * dw * s), me * (w2 * s - sense * dw * c)


@jit
def rotors_force(P, A, dt):
    """(fx, fy) [N] of the lane's rotors ``dt`` [s] after A[ROT_T0] (their state there in A,
    their commands in P)."""
    me, direction, tau, amax = P[ME], P[RDIR], P[TAU], P[AMAX]
    turned, w, dw = rotor_motion(A[ROT_W1], P[WC1], tau, amax, dt)
    fx, fy = rotor_force(me, direction, 1.0, A[ROT_A1] + turned, w, dw)
    if P[ROTORS] == 2.0:
        turned, w, dw = rotor_motion(A[ROT_W2], P[WC2], tau, amax, dt)
        gx, gy = rotor_force(me, direction, -1.0, A[ROT_A2] + turned, w, dw)
        fx += gx
        fy += gy
    return fx, fy


@jit
def advance_rotors(P, A, t_end):
    """Move the rotors' state in A from A[ROT_T0] to ``t_end`` [s] (the period's end), angles
    wrapped to [0, 2*pi)."""
    dt = t_end - A[ROT_T0]
    for i in range(int(P[ROTORS])):
        a, w = ROT_A1 + 2 * i, ROT_W1 + 2 * i
        turned, speed, _ = rotor_motion(A[w], P[WC1 + i], P[TAU], P[AMAX], dt)
        A[a] = (A[a] + turned) % TWO_PI
        A[w] = speed
    A[ROT_T0] = t_end


TWO_PI = 2.0 * math.pi

__all__ = ["AxisExcitation", "EXCITER_MODELS", "Excitation", "UNBALANCED_RANGES", "Unbalanced",
           "advance_rotors", "rotor_force", "rotor_motion", "rotors_force", "validate_unbalanced"]
