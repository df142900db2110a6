"""Stepping on request (``~/step``, StepSimulation, the SimulateSteps action), bounded and
cooperative: a request asks for at most ``MAX_STEPS`` physics steps, and its callback is a
coroutine that steps for at most ``SLICE`` of wall time, then gives the executor a turn, so
that parameters, the other services, commands and a stop signal are served while it steps.

A world (vibro_ros.ros.world) steps itself: ``world.step(count, deadline)`` advances up to
``count`` physics steps and returns how many it made, returning early once
``time.monotonic()`` passes ``deadline`` [s]; ``world.step_refusal()`` says why it may not
step now ('' when it may).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from vibro_ros.config import MAX_STEPS

SLICE = 0.02               # [s] wall: longest a request steps before the executor serves others
FEEDBACK_PERIOD = 0.1      # [s] wall between two feedbacks of a long SimulateSteps goal


class Turns:
    """``await turns.next()`` in a coroutine callback lets the executor serve everything that
    is ready, then resumes it: a zero-period timer (off until a turn is asked for; timers work
    with every rclpy executor, guard conditions not with the EventsExecutor) completes the
    future awaited.

    A stepping callback must be in ``turns.group`` (reentrant, as the timer's): rclpy runs no
    other callback of a mutually exclusive group (the node's default) while one of its
    callbacks is suspended, so a stepping service in the default group would hold back the
    parameter services, the other services and the timer that resumes it."""

    def __init__(self, node: Node) -> None:
        self._waiting: list[Future] = []
        self.group = ReentrantCallbackGroup()
        self._timer = node.create_timer(0.0, self._release, callback_group=self.group,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._timer.cancel()

    def _release(self) -> None:
        self._timer.cancel()
        waiting, self._waiting = self._waiting, []
        for future in waiting:
            future.set_result(None)

    def next(self) -> Future:
        future = Future()
        self._waiting.append(future)
        self._timer.reset()
        return future


class Now:
    """Turns that never give the executor a turn (``next()`` is done at once): a stepping
    coroutine run with them works to its end in one go (:func:`run_to_end`)."""

    group = None

    def next(self) -> Future:
        future = Future()
        future.set_result(None)
        return future


def run_to_end(coroutine):
    """The result of ``coroutine``, which must not suspend (it awaits only ``Now`` turns)."""
    try:
        coroutine.send(None)
    except StopIteration as stop:
        return stop.value
    coroutine.close()
    raise RuntimeError("a stepping coroutine run to its end was suspended")


def synchronous(service, method) -> None:
    """Let ``service`` call ``method(request, response, Now())`` and work to its end: for
    rclpy's EventsExecutor, which runs no coroutine service callbacks."""
    service.callback = lambda request, response: run_to_end(method(request, response, Now()))


@dataclass(frozen=True)
class Stepped:
    """The end of a stepping request: ``done`` physics steps made, ``stopped`` why it ended
    before ``requested`` ('' when it did not)."""

    requested: int
    done: int
    stopped: str = ""


def steps_refusal(steps: int) -> str:
    """Why a request for ``steps`` physics steps is refused ('' when it is not)."""
    if steps < 1:
        return f"steps must be >= 1, got {steps}"
    if steps > MAX_STEPS:
        return (f"steps {steps} exceeds the limit of {MAX_STEPS} physics steps per request "
                "(split it into several requests, or set the simulation playing)")
    return ""


async def step(world, steps: int, turns: Turns, *,
               cancelled: Callable[[], bool] = lambda: False,
               progress: Callable[[int], None] | None = None) -> Stepped:
    """Step ``world`` (paused) by ``steps`` physics steps, a slice at a time. Ends early when
    ``cancelled()`` turns true or the world may no longer step (set playing or stopped
    meanwhile, or at the end of a --duration run); ``progress(done)`` after every slice."""
    done = 0
    while done < steps:
        if cancelled():
            return Stepped(steps, done, f"canceled after {done} of {steps} steps")
        refusal = world.step_refusal()
        if refusal:
            return Stepped(steps, done, f"stopped after {done} of {steps} steps: {refusal}")
        made = world.step(steps - done, time.monotonic() + SLICE)
        done += made
        if progress is not None:
            progress(done)
        if made == 0:
            return Stepped(steps, done, f"stopped after {done} of {steps} steps: sim time "
                                        "reached the end of the run (--duration)")
        if done < steps:
            await turns.next()
    return Stepped(steps, done)
