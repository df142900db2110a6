"""The sim's stepping loop (plain Python, no ROS): the model between publish instants, the
held wrench command and its watchdog, and the fault state.

Sim time is the integer step count in :class:`~vibro_ros.ros.pacing.RunStats`. Work is done in
chunks of at most ``CHUNK_STEPS`` so that a caller's wall-clock ``deadline`` bounds every call
(the node stays responsive at any real-time factor and publish rate).

When the model fails (it raises, or its state turns non-finite) the loop keeps sim time
running and publishes the last good state at every publish instant, so /clock and the
topics never stop; the failure is kept as the model's typed outcome record
(:class:`~vibro_ros.model.Outcome`, with the node's sim time) until :meth:`Stepping.reset`,
or reset at once when ``auto_reset`` is on.

Where a robot is, along the ground, is the model's x plus ``offset`` [m]: a move
(simulation_interfaces' SetEntityState) or a spawn pose shifts the whole robot (body and feet)
without touching the model, whose dynamics on the flat, uniform ground do not depend on x.
"""

from __future__ import annotations

import math
import time
from typing import Callable

from vibro_ros.exceptions import SimulationError
from vibro_ros.model import Outcome
from vibro_ros.model.params import Params
from vibro_ros.model.state import State
from vibro_ros.model.stepper import Stepper
from vibro_ros.ros.pacing import RunStats

CHUNK_STEPS = 100          # physics steps between two looks at the wall-clock deadline


def publish_step(index: int, physics_rate: float, publish_rate: float) -> int:
    """Step count of publish instant ``index``: first step at or after index/publish_rate."""
    return math.ceil(index * physics_rate / publish_rate - 1e-9)


def stamp_ns(steps: int, ns_per_step: float) -> int:
    """Sim time [ns] of step count ``steps``."""
    return round(steps * ns_per_step)


def fault_text(fault: Outcome) -> str:
    """``touchdown at sim time 1.234 s: <the model's message>``."""
    return f"{fault.kind} at sim time {fault.time:.3f} s: {fault.message}"


def is_finite(state: State) -> bool:
    """Whether the state's positions, velocities and forces are all finite."""
    total = (state.x + state.y + state.vx + state.vy + state.feet_x + state.feet_z
             + state.normal_force + state.friction_force)
    return math.isfinite(total)


def warm_up(params: Params, period: float) -> None:
    """Step a throwaway copy of the model once. numba compiles the kernel (or loads it from its
    cache) at the first step, which takes seconds in a fresh install: done before the pacing
    starts, that time is not sim time the physics fell behind on and would drop."""
    try:
        Stepper(params, period).step((0.0, 0.0), record=False)
    except (SimulationError, ArithmeticError, ValueError):
        pass    # the real run meets the same failure and reports it as a fault


class Stepping:
    """Steps ``stepper`` publish instant by publish instant (see the module docstring).

    Parameters
    ----------
    stepper : the model.
    stats : the node's counters; ``stats.steps`` is sim time in physics steps.
    physics_rate, publish_rate : [Hz] sim time.
    publish : ``publish(state, stamp_ns)`` at every publish instant.
    log : ``log(level, text)`` with level "info", "warning" or "error".
    """

    def __init__(self, stepper: Stepper, stats: RunStats, physics_rate: float,
                 publish_rate: float, publish: Callable[[State, int], None],
                 log: Callable[[str, str], None]) -> None:
        self.stepper = stepper
        self.stats = stats
        self.physics_rate = physics_rate
        self.publish_rate = publish_rate
        self.ns_per_step = 1e9 / physics_rate
        self._publish = publish
        self._log = log
        self.fault: Outcome | None = None   # kind, the node's sim time [s], message
        self.auto_reset = False
        self.last_state = stepper.state      # the last finite state (published while faulted)
        self.command: tuple[float, float] | None = None   # held external force (paper axes)
        self.command_expiry = 0              # step count at which the watchdog drops it
        self.rotor_expiry: int | None = None   # ... stops the rotors commanded (unbalanced)
        self.publish_index = 1               # publish instants: k/publish_rate, k >= 1
        self.next_publish = self.publish_step(1)
        self.stop_step: int | None = None
        self.on_stop: Callable[[], None] | None = None
        # The robot's sensors (ros/sensors_out.SensorOutputs): ``at(step, state)`` whenever
        # the step count reaches their ``next_step``, before that instant's publish.
        self.sensors = None
        self.origin = 0.0                    # [m] where a reset puts the robot (its spawn pose)
        self.offset = 0.0                    # [m] added to the model's x (and the feet's)

    # ------------------------------------------------------------------ time
    @property
    def sim_time(self) -> float:
        return self.stats.steps / self.physics_rate

    def stamp_ns(self) -> int:
        return stamp_ns(self.stats.steps, self.ns_per_step)

    def publish_step(self, index: int) -> int:
        """Step count of publish instant ``index``: first step at or after index/publish_rate."""
        return publish_step(index, self.physics_rate, self.publish_rate)

    def join(self, steps: int) -> None:
        """Start at step count ``steps`` (a robot spawned into a running fleet takes the fleet's
        time); its first publish instant is the fleet's next one."""
        self.stats.steps = steps
        index = max(1, math.floor(steps * self.publish_rate / self.physics_rate))
        while self.publish_step(index) <= steps:
            index += 1
        self.publish_index = index
        self.next_publish = self.publish_step(index)
        if self.sensors is not None:       # their samples, too, start from there
            self.sensors.suite.start_at(steps)

    # ------------------------------------------------------------------ place
    def placed(self, state: State) -> State:
        """``state`` shifted by ``offset`` along the ground (itself when the offset is 0)."""
        if self.offset == 0.0:
            return state
        moved = object.__new__(State)    # as stepper.state_from_row: no frozen __init__
        moved.__dict__.update(state.__dict__, x=state.x + self.offset,
                              feet_x=state.feet_x + self.offset)
        return moved

    def move_to(self, x: float) -> None:
        """Put the robot at ``x`` [m] along the ground from now on (its motion unchanged)."""
        self.offset = x - self.last_state.x

    # ------------------------------------------------------------------ commands
    def hold(self, external_force: tuple[float, float], timeout: float) -> None:
        """Apply ``external_force`` = (fx, fy) [N] (paper axes) until ``timeout`` [s] of sim
        time passes."""
        self.command = external_force
        self.command_expiry = self.stats.steps + max(1, round(timeout * self.physics_rate))

    def hold_rotors(self, speeds: tuple[float, ...], timeout: float) -> None:
        """Command the rotor speeds [rad/s] until ``timeout`` [s] of sim time passes."""
        self._command_rotors(speeds)
        self.rotor_expiry = self.stats.steps + max(1, round(timeout * self.physics_rate))

    def _command_rotors(self, speeds) -> None:
        """To the rotors, unless they are stuck (the sensors' fault keeps it for later)."""
        if self.sensors is not None and self.sensors.rotors_stuck:
            self.sensors.hold_rotor_command(speeds)
        else:
            self.stepper.set_rotor_speed(speeds)

    def _expire_rotors(self) -> None:
        self.rotor_expiry = None
        self._command_rotors(0.0)
        self.stats.watchdog_timeouts += 1
        self._log("info", "no rotor speed command for the command timeout of sim time: "
                          "rotors commanded to 0")

    def reset(self) -> Outcome | None:
        """The model back to rest, the command dropped (rotors: the configured speed); returns
        the fault it cleared."""
        self.stats.distance += self.last_state.x
        self.stepper.reset()
        self.last_state = self.stepper.state
        self.offset = self.origin
        self.command = None
        if self.rotor_expiry is not None:
            self.rotor_expiry = None
            self.stepper.set_excitation(self.stepper.params.excitation)
        if self.sensors is not None:
            self.sensors.after_reset()      # a stuck rotor stays stuck
        cleared, self.fault = self.fault, None
        return cleared

    # ------------------------------------------------------------------ stepping
    def advance_to(self, target: int, deadline: float | None = None) -> None:
        """Step up to step count ``target``, publishing at each publish instant; return
        early once ``time.monotonic()`` passes ``deadline`` [s] (checked every chunk)."""
        stats, stepper = self.stats, self.stepper
        if self.stop_step is not None:
            target = min(target, self.stop_step)
        counts = stats.mode_steps
        step = stepper.step
        sensors = self.sensors
        while stats.steps < target:
            if deadline is not None and time.monotonic() > deadline:
                break
            end = min(target, self.next_publish, stats.steps + CHUNK_STEPS)
            if sensors is not None and sensors.next_step < end:
                end = sensors.next_step
            if self.fault is not None:   # frozen: time runs on, the last state is published
                stats.steps = end
                self._published_at(end, self.last_state)
                continue
            force = self.command
            if force is not None:
                if stats.steps >= self.command_expiry:
                    self._expire_command()
                    force = None
                else:
                    end = min(end, self.command_expiry)
            force = force or (0.0, 0.0)
            if self.rotor_expiry is not None:
                if stats.steps >= self.rotor_expiry:
                    self._expire_rotors()
                else:
                    end = min(end, self.rotor_expiry)
            start = stepper.time
            try:
                for _ in range(end - stats.steps - 1):
                    step(force, record=False)
                    counts[stepper.mode] += 1
                state = step(force)
                if not is_finite(state):
                    raise FloatingPointError("the model's state is not finite "
                                             f"(x = {state.x!r}, y = {state.y!r} m)")
            except (SimulationError, ArithmeticError, ValueError) as exc:
                stats.steps += round((stepper.time - start) / stepper.period)
                self._fail(exc)
                continue
            counts[state.mode] += 1
            stats.steps = end
            self.last_state = state
            self._published_at(end, state)
        if self.stop_step is not None and stats.steps >= self.stop_step and self.on_stop:
            self.on_stop()

    def idle_to(self, target: int) -> None:
        """Let sim time run to step count ``target`` without stepping the model, publishing
        the last state at each publish instant: a paused robot of a fleet keeps the fleet's
        time (vibro_ros.ros.fleet)."""
        stats, sensors = self.stats, self.sensors
        while stats.steps < target:
            end = min(target, self.next_publish)
            if sensors is not None and sensors.next_step < end:
                end = sensors.next_step
            stats.steps = end
            self._published_at(end, self.last_state)

    def _published_at(self, end: int, state: State) -> None:
        sensors = self.sensors
        if sensors is not None and end == sensors.next_step:
            sensors.at(end, self.placed(state))
        if end == self.next_publish:
            self._publish(self.placed(state), self.stamp_ns())
            self.publish_index += 1
            self.next_publish = self.publish_step(self.publish_index)

    def _expire_command(self) -> None:
        self.command = None
        self.stats.watchdog_timeouts += 1
        self._log("info", "no wrench command for the command timeout of sim time: "
                          "external force back to zero")

    def _fail(self, exc: Exception) -> None:
        """The model reached a state it does not define (or left the finite numbers)."""
        model = getattr(exc, "outcome", None)   # the Stepper's record, kind "touchdown", ...
        kind = (model.kind if model is not None else
                "model_failure" if isinstance(exc, SimulationError) else "non_finite")
        self.fault = Outcome(kind, self.sim_time, str(exc))
        self.stats.model_failures += 1
        if self.auto_reset:
            self.reset()
            self.stats.auto_resets += 1
            self._log("error", f"model failure at sim time {self.sim_time:.3f} s: {exc}; "
                               f"auto_reset: back to rest ({self.stats.auto_resets} so far)")
        else:
            self._log("error", f"model failure at sim time {self.sim_time:.3f} s: {exc}; "
                               "/clock and the last state keep publishing; call ~/reset "
                               "(or set auto_reset) to restart from rest")
