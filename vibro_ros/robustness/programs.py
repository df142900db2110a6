"""Random command programs and excitations of the robustness campaign (seeded, reproducible).

A :class:`CommandProgram` is what a user could send on the sim's ``wrench`` topic: a sum of
components (constant pushes, steps, ramps, impulses, sinusoids), each along its own planar
direction, the total clipped to ``max_force`` in magnitude (the node rejects larger commands).
:func:`random_program` and :func:`random_excitation` draw them from a numpy Generator, so that
a run is fully determined by its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vibro_ros.model.params import AxisExcitation, Excitation

KINDS = ("constant", "step", "ramp", "impulse", "sinusoid")
MAX_COMPONENTS = 3           # components per program (1..3, summed)
FULL_FORCE_SHARE = 0.25      # share of components drawn at exactly max_force (the extremes)
IMPULSE_WIDTH = (0.001, 0.05)     # impulse duration range [s]
SINUSOID_OMEGA = (0.5, 200.0)     # sinusoid angular frequency range [rad/s]


@dataclass(frozen=True)
class Component:
    """One part of a command program. kind: one of KINDS; direction [rad] from the forward
    axis (paper x) towards up (paper y); magnitude [N]; t0 [s]: when it starts (constant: 0);
    t1 [s]: ramp end / impulse end (unused otherwise); omega [rad/s], phase [rad]: sinusoid."""

    kind: str
    direction: float
    magnitude: float
    t0: float = 0.0
    t1: float = 0.0
    omega: float = 0.0
    phase: float = 0.0

    def scale(self, t: float) -> float:
        """Signed magnitude [N] at time ``t`` [s]."""
        if self.kind == "constant":
            return self.magnitude
        if self.kind == "step":
            return self.magnitude if t >= self.t0 else 0.0
        if self.kind == "ramp":
            if t <= self.t0:
                return 0.0
            return self.magnitude * min(1.0, (t - self.t0) / (self.t1 - self.t0))
        if self.kind == "impulse":
            return self.magnitude if self.t0 <= t < self.t1 else 0.0
        if self.kind == "sinusoid":
            return self.magnitude * math.sin(self.omega * (t - self.t0) + self.phase) if t >= self.t0 else 0.0
        raise ValueError(f"unknown component kind {self.kind!r}; expected one of {KINDS}")


@dataclass(frozen=True)
class CommandProgram:
    """A planar force program: ``force(t)`` = sum of the components, clipped to ``max_force`` [N]."""

    components: tuple[Component, ...]
    max_force: float

    def force(self, t: float) -> tuple[float, float]:
        """(fx, fy) [N] at time ``t`` [s], paper axes, |F| <= max_force."""
        fx = fy = 0.0
        for c in self.components:
            a = c.scale(t)
            fx += a * math.cos(c.direction)
            fy += a * math.sin(c.direction)
        norm = math.hypot(fx, fy)
        if norm > self.max_force:
            shrink = self.max_force / norm
            fx, fy = fx * shrink, fy * shrink
        return fx, fy

    def describe(self) -> str:
        """One line: each component's kind, magnitude [N] and direction [deg]."""
        return " + ".join(f"{c.kind} {c.magnitude:.0f} N @ {math.degrees(c.direction):.0f} deg"
                          for c in self.components)


def random_program(rng: np.random.Generator, max_force: float, duration: float) -> CommandProgram:
    """1..MAX_COMPONENTS random components over ``duration`` [s], magnitudes up to
    ``max_force`` [N] (a FULL_FORCE_SHARE of them at exactly max_force), any direction."""
    components = []
    for _ in range(int(rng.integers(1, MAX_COMPONENTS + 1))):
        kind = KINDS[int(rng.integers(len(KINDS)))]
        direction = float(rng.uniform(-math.pi, math.pi))
        magnitude = max_force if rng.random() < FULL_FORCE_SHARE else float(rng.uniform(0.0, max_force))
        t0 = 0.0 if kind == "constant" else float(rng.uniform(0.0, duration))
        t1 = 0.0
        if kind == "ramp":
            t1 = t0 + float(rng.uniform(0.01, duration))
        elif kind == "impulse":
            t1 = t0 + float(rng.uniform(*IMPULSE_WIDTH))
        omega = float(rng.uniform(*SINUSOID_OMEGA)) if kind == "sinusoid" else 0.0
        phase = float(rng.uniform(-math.pi, math.pi)) if kind == "sinusoid" else 0.0
        components.append(Component(kind, direction, magnitude, t0, t1, omega, phase))
    return CommandProgram(tuple(components), float(max_force))


@dataclass(frozen=True)
class ExcitationBox:
    """Where the campaign draws the built-in generator from (per axis, uniform): amplitude
    [N], omega [rad/s], offset [N]; the phase is uniform in [-pi, pi). The declared ranges
    are open (amplitude and offset any real, omega >= 0), so the campaign states its box."""

    amplitude: tuple[float, float] = (0.0, 300.0)
    omega: tuple[float, float] = (0.0, 100.0)
    offset: tuple[float, float] = (-100.0, 100.0)


def random_excitation(rng: np.random.Generator, box: ExcitationBox = ExcitationBox()) -> Excitation:
    """A random built-in generator inside ``box``."""
    def axis() -> AxisExcitation:
        return AxisExcitation(amplitude=float(rng.uniform(*box.amplitude)),
                              omega=float(rng.uniform(*box.omega)),
                              phase=float(rng.uniform(-math.pi, math.pi)),
                              offset=float(rng.uniform(*box.offset)))
    return Excitation(axis(), axis())


__all__ = ["Component", "CommandProgram", "ExcitationBox", "KINDS", "random_program",
           "random_excitation"]
