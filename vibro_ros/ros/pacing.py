"""Wall-clock pacing and run statistics of the sim node (plain Python, no ROS).

Sim time is an integer count of physics steps, so it never drifts and stays monotonic.
:class:`Pacer` maps the wall clock (``time.monotonic``, seconds) to the step the physics
should have reached: ``anchor_steps + (wall - anchor_wall) * real_time_factor * rate``.
:class:`RunStats` counts what the diagnostics report.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from vibro_ros.model.state import Mode

# The physics may run this far ahead of the wall clock [steps], so that a timer firing a few
# microseconds early (or floating-point rounding) does not push a publish to the next tick.
LEAD_STEPS = 0.25
# Longest backlog the node catches up on [s of sim time]. Beyond it (the process was stopped,
# the machine suspended) the backlog is dropped and counted as ``dropped_time``.
MAX_CATCH_UP = 1.0
LATENCY_BIN = 1e-4           # publish-latency histogram bin [s]
LATENCY_BINS = 1000          # 0 .. 100 ms; the last bin holds everything later (see latency_max)
N_MODES = len(Mode)


class Pacer:
    """Target step count for a wall time at ``rate`` [Hz] and ``real_time_factor`` (> 0)."""

    def __init__(self, rate: float, real_time_factor: float, wall: float, steps: int = 0) -> None:
        self.rate = rate
        self.real_time_factor = real_time_factor
        self.anchor(wall, steps)

    def anchor(self, wall: float, steps: int) -> None:
        """Step ``steps`` is due at wall time ``wall`` [s]."""
        self.anchor_wall = wall
        self.anchor_steps = steps

    @property
    def steps_per_second(self) -> float:
        """Steps per wall second."""
        return self.rate * self.real_time_factor

    def target(self, wall: float) -> int:
        """The step count due at ``wall`` [s]."""
        return self.anchor_steps + math.floor((wall - self.anchor_wall) * self.steps_per_second
                                              + LEAD_STEPS)

    def drop_backlog(self, target: int, steps: int, limit: int) -> int:
        """Give up the backlog beyond ``limit`` steps (the process was stopped or starved):
        re-anchor so that the step count due now is at most ``steps + limit``. Returns the
        steps given up (0 when ``target - steps <= limit``)."""
        excess = target - steps - limit
        if excess <= 0:
            return 0
        self.anchor_steps -= excess
        return excess

    def due(self, steps: int) -> float:
        """Wall time [s] at which step count ``steps`` is due."""
        return self.anchor_wall + (steps - self.anchor_steps) / self.steps_per_second


@dataclass
class Window:
    """Counters at the start of a reporting window (diagnostics or status log)."""

    wall: float = 0.0
    cpu: float = 0.0
    steps: int = 0
    distance: float = 0.0
    modes: list[int] = field(default_factory=lambda: [0] * N_MODES)
    latencies: list[float] = field(default_factory=list)
    overruns: int = 0
    rejected: int = 0


@dataclass
class RunStats:
    """Everything the node counts, since it started (sim time keeps counting across resets).

    steps: physics steps; mode_steps: steps spent in each contact mode (indexed by Mode);
    overruns: ticks that ended with the physics still behind the wall clock's target step (the
    tick's work budget ran out first: a missed deadline); dropped_time: sim seconds of backlog given up (see MAX_CATCH_UP);
    publishes / late_publishes: publish instants, and those later than ``late_after`` [s]
    of wall time after they were due; latency_hist: histogram of that latency;
    commands: wrench messages received; rejected: refused ones by reason kind;
    watchdog_timeouts: commands dropped by the watchdog; refused_parameters: parameter
    sets refused at run time; resets: ~/reset calls; model_failures: times the model
    failed; auto_resets: failures reset by auto_reset; distance: travel [m] before the
    last reset (the current run adds the model's x); latency_max: the latest publish [s].
    """

    steps: int = 0
    mode_steps: list[int] = field(default_factory=lambda: [0] * N_MODES)
    overruns: int = 0
    dropped_time: float = 0.0
    publishes: int = 0
    late_publishes: int = 0
    latency_hist: list[int] = field(default_factory=lambda: [0] * LATENCY_BINS)
    commands: int = 0
    rejected: dict[str, int] = field(default_factory=dict)
    watchdog_timeouts: int = 0
    refused_parameters: int = 0
    resets: int = 0
    model_failures: int = 0
    auto_resets: int = 0
    distance: float = 0.0
    latency_max: float = 0.0
    start_wall: float = field(default_factory=time.monotonic)
    start_cpu: float = field(default_factory=time.process_time)

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())

    def reject(self, kind: str) -> int:
        """Count a rejected command of ``kind``; return the total rejected."""
        self.rejected[kind] = self.rejected.get(kind, 0) + 1
        return self.rejected_total

    def latency(self, seconds: float, late_after: float, window: Window) -> None:
        """Record one publish that happened ``seconds`` after it was due."""
        self.publishes += 1
        if seconds > late_after:
            self.late_publishes += 1
        self.latency_hist[min(max(int(seconds / LATENCY_BIN), 0), LATENCY_BINS - 1)] += 1
        self.latency_max = max(self.latency_max, seconds)
        window.latencies.append(seconds)

    def latency_quantile(self, q: float) -> float:
        """Upper edge [s] of the histogram bin holding quantile ``q`` of all publish latencies;
        in the last bin (beyond the histogram's LATENCY_BINS * LATENCY_BIN) the latest latency
        seen, an upper bound."""
        total = sum(self.latency_hist)
        if total == 0:
            return 0.0
        need = q * total
        seen = 0
        for i, count in enumerate(self.latency_hist):
            seen += count
            if seen >= need:
                return (i + 1) * LATENCY_BIN if i < LATENCY_BINS - 1 else self.latency_max
        return self.latency_max

    def window(self, distance: float) -> Window:
        """A snapshot to measure the next window against."""
        return Window(wall=time.monotonic(), cpu=time.process_time(), steps=self.steps,
                      distance=distance, modes=list(self.mode_steps), overruns=self.overruns,
                      rejected=self.rejected_total)


class Throttle:
    """Lets a repeated log message through at most once per ``period`` [s of wall time] per
    key. rclpy's own ``throttle_duration_sec`` inspects the caller's frame (and stats its
    file) on every call, suppressed or not: about 0.7 ms each here, which a flood of refused
    commands would spend in the executor thread."""

    def __init__(self, period: float) -> None:
        self.period = period
        self._next: dict[str, float] = {}

    def ready(self, key: str) -> bool:
        """True (and the next one held back for ``period``) when ``key`` may be logged now."""
        now = time.monotonic()
        if now < self._next.get(key, -math.inf):
            return False
        self._next[key] = now + self.period
        return True


def shares(modes_now: list[int], modes_then: list[int]) -> list[float]:
    """Fraction of steps in each mode between two snapshots (zeros when no step was made)."""
    diff = [a - b for a, b in zip(modes_now, modes_then)]
    total = sum(diff)
    return [d / total if total else 0.0 for d in diff]


def quantile(values: list[float], q: float) -> float:
    """Quantile ``q`` of ``values`` (nearest rank; 0 for no values)."""
    if not values:
        return 0.0
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]


def tick_period(publish_rate: float, real_time_factor: float, shortest: float,
                longest: float) -> float:
    """Wall period [s] of the pacing timer: the publish period in wall time, divided into
    equal parts no longer than ``longest`` (so that ticks stay aligned with publish instants),
    and at least ``shortest``."""
    period = 1.0 / (publish_rate * real_time_factor)
    if period > longest:
        period /= math.ceil(period / longest)
    return max(period, shortest)
