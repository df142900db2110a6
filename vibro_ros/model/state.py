"""Records the model returns: the contact mode, the energy ledger and the full state."""

from __future__ import annotations

import enum
from dataclasses import dataclass

# Energy [J] below which a ledger is taken as empty when forming relative residuals.
ENERGY_FLOOR = 1e-9


class Mode(enum.IntEnum):
    """Contact mode of the feet (the values are the ROS ``contact_mode`` codes)."""

    STICK = 0
    SLIP_FORWARD = 1   # feet slide forward (+x), friction acts backward
    SLIP_BACKWARD = 2  # feet slide backward (-x)
    FLIGHT = 3         # feet off the ground (or unloaded), no ground reaction


class StopState(enum.IntEnum):
    """A leg's end stops: clear, pressing on the short / long stop, or released from it (in
    the stop, but its spring-damper would pull, so it carries no force)."""

    CLEAR = 0
    SHORT = 1
    SHORT_RELEASED = 2
    LONG = 3
    LONG_RELEASED = 4


class BodyContact(enum.IntEnum):
    """The body's bottom on the floor: clear, pressing and sticking / sliding forward /
    sliding backward, or released (touching, but the floor's spring-damper would pull)."""

    CLEAR = 0
    STICK = 1
    SLIP_FORWARD = 2
    SLIP_BACKWARD = 3
    RELEASED = 4


@dataclass(frozen=True)
class EnergyLedger:
    """Energy account since the last reset [J]; all zero from rest.

    Attributes
    ----------
    work_in : float
        Work of the excitation F1 (generator + external force) on the body [J].
    kinetic, spring, gravity : float
        Current kinetic energy, spring potential (preload included: P*dL + k*dL^2/2 per leg)
        and gravity potential relative to rest [J].
    damper_loss, friction_loss : float
        Energy dissipated by the leg dampers and by sliding friction [J].
    impact_loss : float
        Energy lost at the discrete events of idealized massless feet (instant leg relaxation
        at lift-off, touchdown) or in plastic touchdown of massive feet [J].
    stop_loss, ground_loss : float
        Energy dissipated in the legs' end stops, and in the floor's contact damper under the
        body (its friction is in ``friction_loss``) [J].
    initial : float
        Stored energy (kinetic + spring + gravity) at the reset [J]: 0 from rest, the
        initial kinetic energy after a reset with a velocity.

    Notes
    -----
    ``residual`` = work_in - (stored - initial + dissipated) is zero for an exact solution:
    the audit is of the change since the reset. The dissipation totals never decrease.
    """

    work_in: float = 0.0
    kinetic: float = 0.0
    spring: float = 0.0
    gravity: float = 0.0
    damper_loss: float = 0.0
    friction_loss: float = 0.0
    impact_loss: float = 0.0
    stop_loss: float = 0.0
    ground_loss: float = 0.0
    initial: float = 0.0

    @property
    def stored(self) -> float:
        """Kinetic + spring + gravity energy [J]."""
        return self.kinetic + self.spring + self.gravity

    @property
    def dissipated(self) -> float:
        """Damper + friction + impact + stop + floor losses [J]."""
        return (self.damper_loss + self.friction_loss + self.impact_loss + self.stop_loss
                + self.ground_loss)

    @property
    def residual(self) -> float:
        """work_in - (stored - initial) - dissipated [J]: what the integration lost or made up."""
        return self.work_in - (self.stored - self.initial) - self.dissipated

    def relative_residual(self) -> float:
        """|residual| relative to the largest energy flow in the ledger [-].

        The scale is floored at ``ENERGY_FLOOR`` [J] so that rounding in a ledger of ~1e-16 J
        does not count as an error.

        Returns
        -------
        float
            |residual| / max(|work_in|, dissipated, |kinetic|, |spring|, |gravity|,
            |initial|, floor).
        """
        scale = max(abs(self.work_in), self.dissipated, abs(self.kinetic), abs(self.spring),
                    abs(self.gravity), abs(self.initial), ENERGY_FLOOR)
        return abs(self.residual) / scale


@dataclass(frozen=True)
class State:
    """Everything the model knows after a step (SI units, paper axes: x forward, y up).

    Attributes
    ----------
    t : float
        Simulated time [s].
    x, y : float
        Body mass centre relative to rest [m].
    vx, vy : float
        Body velocity [m/s].
    ax, ay : float
        Body acceleration [m/s^2].
    feet_x, feet_z : float
        Feet position along and above the ground [m].
    feet_vx : float
        Slip velocity of the feet [m/s] (exactly 0 in STICK).
    mode : Mode
        Contact mode of the feet.
    normal_force, friction_force : float
        Ground reaction on the feet [N]: N up and T forward.
    friction_utilization : float
        |T| / (mu_s * N) [-] (0 in flight).
    leg_lengths : tuple of float, shape (2,)
        (L1 A-D, L2 B-D) [m].
    leg_forces : tuple of float, shape (2,)
        Axial forces (S1, S2) [N], compression positive.
    applied_force : tuple of float, shape (2,)
        Total force F1 = (fx, fy) applied on the body [N]: the generator (``Params.excitation``)
        plus the external force (record/CSV columns excitation_x, excitation_y).
    external_force : tuple of float, shape (2,)
        The commanded part of ``applied_force`` (fx, fy) [N].
    energy : EnergyLedger
        The energy account since the reset [J].
    events : int
        Mode switches during the step that produced this state.
    feet_vz : float
        Vertical velocity of the feet [m/s].
    body_normal_force, body_friction_force : float
        The floor's reaction on the body's bottom [N] (up, forward; 0 when clear).
    body_contact : BodyContact
        State of the body's floor contact.
    leg_stops : tuple of StopState, shape (2,)
        End-stop states of leg 1 and leg 2.
    rotor_angle : tuple of float
        The unbalanced exciter's rotor angles [rad] in [0, 2*pi), each positive in its own
        sense of rotation, 0 at the reset (one per rotor; () with the ideal generator).
    rotor_speed : tuple of float
        The rotors' speeds [rad/s], positive in their own sense (as ``rotor_angle``).
    """

    t: float
    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float
    feet_x: float
    feet_z: float
    feet_vx: float
    mode: Mode
    normal_force: float
    friction_force: float
    friction_utilization: float
    leg_lengths: tuple[float, float]
    leg_forces: tuple[float, float]
    applied_force: tuple[float, float]
    external_force: tuple[float, float]
    energy: EnergyLedger
    events: int = 0
    feet_vz: float = 0.0
    body_normal_force: float = 0.0
    body_friction_force: float = 0.0
    body_contact: BodyContact = BodyContact.CLEAR
    leg_stops: tuple[StopState, StopState] = (StopState.CLEAR, StopState.CLEAR)
    rotor_angle: tuple[float, ...] = ()
    rotor_speed: tuple[float, ...] = ()
