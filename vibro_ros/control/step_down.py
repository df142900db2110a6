"""A rotor loop's step down with its twin: the question, the brake and the hold (the state
:class:`~vibro_ros.control.loop.SpeedLoop` keeps for its ``twin``; docs/speed_control.md,
"Twin at a step down"). Pure: times [s] on the loop's clock, speeds [m/s], forces [N]."""

from __future__ import annotations

import math

from vibro_ros.control.twin import Recorder, TwinRequest

# Brake with BRAKE less force than the twin's rotor speed needs until the measured speed is
# within BRAKE_UNTIL times the target (at most BRAKE_MAX s), then hold the twin's. Near
# stiction the robot's own settling at its final rotor speed is slow; braking first is faster
# (docs/speed_control.md, the fold section's two columns). Chosen on the Stepper (brake
# 0.1 .. 0.2 rad/s below at 24.5 rad/s, until 1.1 .. 1.3 x the target).
BRAKE = 0.012
BRAKE_UNTIL = 1.2
BRAKE_MAX = 3.0


class StepDown:
    """One step down at a time: the run's :class:`~vibro_ros.control.twin.Recorder`, the
    step's target (None: no step down on), its question to the twin until taken, the brake
    and the twin's answer as a force; at other target changes a fit only (``prior``), so
    that the question's fit starts from it."""

    def __init__(self) -> None:
        self.recorder = Recorder()
        self.end()

    def end(self) -> None:
        """No step down on (a target change, a refused answer, a reset)."""
        self.target: float | None = None
        self.braking = False
        self.brake_start = -math.inf
        self.force: float | None = None
        self.request: TwinRequest | None = None
        self.prior: TwinRequest | None = None

    def ask_prior(self) -> None:
        """Another target change: a fit only of the run so far (if there is one since rest),
        the prior of the next step down's question."""
        history = self.recorder.history()
        self.prior = TwinRequest(None, history, 0.0) if history is not None else None

    def start(self, t: float, target: float, guess: float) -> None:
        """A step down to ``target`` at ``t``: ask the twin (the rotor speed ``guess``
        [rad/s] brackets its answer) and brake, if the recorder holds a history since rest."""
        history = self.recorder.history()
        if history is not None:
            self.target, self.braking, self.brake_start = target, True, t
            self.request, self.prior = TwinRequest(target, history, guess), None

    def take_request(self) -> TwinRequest | None:
        """The step down's question, else a fit only (once each; None if neither)."""
        if self.request is not None:
            request, self.request = self.request, None
        else:
            request, self.prior = self.prior, None
        return request

    def answer(self, t: float, force: float, measured: float | None) -> None:
        """The twin's rotor speed, as the ``force`` it gives, in at ``t``: still too fast, the
        brake goes on (or on again) for up to BRAKE_MAX from now, below the twin's rotor
        speed (a late answer finds the brake on the carried estimate run out, or nearly)."""
        self.force = force
        if measured is not None and abs(measured) > BRAKE_UNTIL * abs(self.target):
            self.braking, self.brake_start = True, t

    def brake_over(self, t: float, measured: float | None) -> bool:
        """The brake is on and has done: BRAKE_MAX past, or the speed near the target."""
        return self.braking and (t - self.brake_start >= BRAKE_MAX or (
            measured is not None and abs(measured) <= BRAKE_UNTIL * abs(self.target)))

    def brake_force(self, held: float) -> float:
        """[N] the brake's force: BRAKE below the twin's (``held``, the loop's own, until the
        answer is in)."""
        return (self.force if self.force is not None else held) * (1.0 - BRAKE)


__all__ = ["StepDown", "BRAKE", "BRAKE_UNTIL", "BRAKE_MAX"]
