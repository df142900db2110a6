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
    """Energy account since the last reset [J]; all zero at rest.

    work_in: work of the excitation F1 (generator + external) on the body.
    kinetic, spring, gravity: current kinetic energy, spring potential (preload included:
        P*dL + k*dL^2/2 per leg) and gravity potential relative to rest.
    damper_loss, friction_loss: energy dissipated by the dampers and by sliding friction.
    impact_loss: energy lost at the discrete events of idealized massless feet (instant leg
        relaxation at lift-off, touchdown) or in plastic touchdown of massive feet.
    stop_loss: energy dissipated in the legs' end stops; ground_loss: in the floor's contact
        damper under the body (its friction is in friction_loss).
    residual: work_in - (kinetic + spring + gravity + losses); zero for an exact solution.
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
        return self.work_in - self.stored - self.dissipated

    def relative_residual(self) -> float:
        """|residual| relative to the largest energy flow in the ledger, that scale floored at
        ``ENERGY_FLOOR`` so that rounding in a ledger of ~1e-16 J does not count as an error."""
        scale = max(abs(self.work_in), self.dissipated, abs(self.kinetic), abs(self.spring),
                    abs(self.gravity), ENERGY_FLOOR)
        return abs(self.residual) / scale


@dataclass(frozen=True)
class State:
    """Everything the model knows after a step (SI, paper axes: x forward, y up).

    t [s]; body mass centre x, y [m] relative to rest, vx, vy [m/s], ax, ay [m/s^2];
    feet_x, feet_z [m]: feet position along and above the ground; feet_vx [m/s]: slip velocity
    (exactly 0 in STICK); mode; normal_force N [N] (ground on feet, up) and friction_force T [N]
    (ground on feet, forward); friction_utilization |T|/(mu_s*N) (0 in flight);
    leg_lengths (L1 A-D, L2 B-D) [m] and leg_forces (S1, S2) [N], compression positive;
    applied_force: total force F1 applied on the body: the generator (``Params.excitation``) plus
    the external force [N] (record/CSV columns excitation_x, excitation_y); external_force:
    the commanded part [N];
    energy: the ledger; events: mode switches during the step that produced this state;
    feet_vz [m/s]: the feet's vertical velocity; body_normal_force, body_friction_force [N]:
    the floor's reaction on the body's bottom (up, forward; 0 when clear); body_contact
    (BodyContact) and leg_stops (StopState of leg 1, leg 2): the states of those contacts.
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
