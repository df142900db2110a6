"""The excitation lease: a commander that drives the sim by setting its generator over
parameters (the speed controller) is watched as a ``wrench`` command is (plain Python).

A wrench command is a stream: when it stops, the watchdog drops the force. A parameter set is
not: the generator keeps the last gait for ever, so a killed controller left the robot
walking (9.18 -> 9.89 m in 10 s with no controller). With the sim's ``excitation_lease``
setting > 0 [s of sim time], every accepted set of the excitation or of ``excitation_lease``
itself grants (or renews) a lease until ``excitation_lease`` of sim time from now; the
commander renews it well before then (the controller every quarter of it, a parameter set of
``excitation_lease`` alone). When it runs out the sim sets its safe gait, the generator off
(:data:`SAFE_GAIT`: amplitudes and offsets 0, as the watchdog's zero force), and its
diagnostics say so until a commander sets the excitation again. Setting ``excitation_lease``
to 0 ends the lease (the current gait stays, as any operator's ``ros2 param set``).

Sim time is the step count (integer), so the deadline is exact to the publish instant the
node checks it at (``check``, at every publish instant).
"""

from __future__ import annotations

from vibro_ros.ros.reports import LeaseState

LEASE_SETTING = "excitation_lease"
# The safe gait the sim returns to when a lease runs out: the generator off.
SAFE_GAIT = {f"excitation.{axis}.{field}": 0.0 for axis in ("x", "y")
             for field in ("amplitude", "offset")}


def grants(names: set[str]) -> bool:
    """Whether a set of these parameter names grants or renews the lease."""
    return LEASE_SETTING in names or any(n.startswith("excitation.") for n in names)


class ExcitationLease:
    """The lease of one sim at ``physics_rate`` [Hz] (see the module docstring)."""

    def __init__(self, physics_rate: float) -> None:
        self.physics_rate = physics_rate
        self.seconds = 0.0                  # [s] of the lease held (0: none)
        self.expiry: int | None = None      # step count at which it runs out
        self.expiries = 0
        self.expired_at: float | None = None   # [s] sim time, while the safe gait stands

    def granted(self, seconds: float, steps: int) -> None:
        """A commander's set at step count ``steps`` with ``excitation_lease`` = ``seconds``
        (0: the lease ends, the gait stays)."""
        self.seconds = seconds
        self.expiry = steps + max(1, round(seconds * self.physics_rate)) if seconds > 0 else None
        self.expired_at = None

    def due(self, steps: int) -> bool:
        """True once the lease has run out at step count ``steps``."""
        return self.expiry is not None and steps >= self.expiry

    def expire(self, steps: int) -> None:
        """The lease ran out: count it; the caller sets SAFE_GAIT (and the setting to 0)."""
        self.expiries += 1
        self.expired_at = steps / self.physics_rate
        self.expiry = None
        self.seconds = 0.0

    def state(self, steps: int) -> LeaseState:
        remaining = None if self.expiry is None else (self.expiry - steps) / self.physics_rate
        return LeaseState(self.seconds, remaining, self.expiries, self.expired_at)
