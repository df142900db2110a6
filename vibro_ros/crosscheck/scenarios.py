"""What the cross-check runs: the scenarios, their evaluation windows, and the MuJoCo settings
variants (stick creep, alternative settings, stiffer contacts where the feet fly)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.model.exciter import Excitation, Unbalanced
from vibro_ros.model.params import Params


@dataclass(frozen=True)
class PulseTrain:
    """A command program: the force (fx, fy) [N] for ``width`` [s] at the start of every
    ``every`` [s], zero in between (a robot made to jump, fly and land again and again)."""

    fx: float
    fy: float
    width: float
    every: float

    def force(self, t: float) -> tuple[float, float]:
        """(fx, fy) [N] at time ``t`` [s]."""
        return (self.fx, self.fy) if (t % self.every) < self.width - 1e-12 else (0.0, 0.0)


@dataclass(frozen=True)
class CrossScenario:
    """A scenario of the cross-check: ``name``, what it varies, its parameter set and an
    optional external ``command`` (a :class:`PulseTrain`; None: no external force)."""

    name: str
    varied: str
    params: Params
    command: PulseTrain | None = None


def scenarios(base: Params) -> list[CrossScenario]:
    """The default scenario and its variants (frequency, amplitude, phase, k1, friction)."""
    return [
        CrossScenario("default", "config/massless.yaml", base),
        CrossScenario("omega25", "excitation 25 rad/s", base.with_excitation(x_omega=25.0, y_omega=25.0)),
        CrossScenario("omega40", "excitation 40 rad/s", base.with_excitation(x_omega=40.0, y_omega=40.0)),
        CrossScenario("amp60", "amplitudes 60 N", base.with_excitation(x_amplitude=60.0, y_amplitude=60.0)),
        CrossScenario("amp150x", "F1x amplitude 150 N", base.with_excitation(x_amplitude=150.0)),
        CrossScenario("phase90", "F1y phase +pi/2", base.with_excitation(y_phase=math.pi / 2)),
        CrossScenario("k1_2e4", "k1 = 2e4 N/m", base.replace(k1=2.0e4)),
        CrossScenario("mu04_03", "mu_s 0.4, mu_k 0.3", base.replace(mu_s=0.4, mu_k=0.3)),
        CrossScenario("mu08_05", "mu_s 0.8, mu_k 0.5", base.replace(mu_s=0.8)),
        CrossScenario("omega20", "excitation 20 rad/s (hops)", base.with_excitation(x_omega=20.0, y_omega=20.0)),
        *(CrossScenario(f"rotor{w:g}", f"unbalanced rotors at {w:g} rad/s", rotors(base, w))
          for w in ROTOR_SPEEDS),
    ]


ROTOR_SPEEDS = (25.0, 30.0, 40.0)   # [rad/s] of the rotor scenarios


def rotors(base: Params, speed: float) -> Params:
    """``base`` driven by config/unbalanced.yaml's pair of rotors at ``speed`` [rad/s] (from
    rest: they spin up within the transient)."""
    ex = base.excitation
    return base.replace(excitation=Excitation(ex.x, ex.y, "unbalanced", Unbalanced(speed=speed)))


REGIME_NAMES = ("hop", "landing", "jumps", "stops", "floor")


def regimes(base: Params) -> list[CrossScenario]:
    """The regimes of the total physics, each provoked from the default scenario: feet that
    hop, a robot that jumps and lands (on top of the excitation: chaotic; and from a robot
    left to ring down between jumps, excitation off), legs on their end stops, the body on
    the floor."""
    weight = (base.m1 + base.foot_mass) * base.g
    jump = PulseTrain(80.0, round(2.5 * weight), 0.1, 1.0)
    return [
        CrossScenario("hop", "F1y amplitude 1.5 x weight (feet hop)",
                      base.with_excitation(y_amplitude=round(1.5 * weight))),
        CrossScenario("landing", "jumps: 2.5 x weight up, 80 N forward, 0.1 s every 1 s",
                      base, jump),
        CrossScenario("jumps", "the landing jumps, excitation off",
                      base.with_excitation(x_amplitude=0.0, y_amplitude=0.0), jump),
        CrossScenario("stops", "end stops at 0.92 / 1.08 x rest length",
                      base.replace(stop_min_ratio=0.92, stop_max_ratio=1.08)),
        CrossScenario("floor", "body_clearance 12 mm (body bottoms out)",
                      base.replace(body_clearance=0.012)),
    ]


QUICK_SCENARIOS = ("default", "omega25", "k1_2e4", "rotor30")


@dataclass(frozen=True)
class Window:
    """Evaluation window [t0, t1] [s], whole excitation periods, on the 1 ms sample grid."""

    t0: float
    t1: float


def window_for(params: Params, transient: float, length: float,
               command: PulseTrain | None = None) -> Window:
    """Whole periods: t0 >= ``transient``, t1 - t0 <= ``length`` [s]; of the excitation, or of
    the ``command``'s pulses where the excitation is off (both amplitudes 0)."""
    ex = params.excitation
    omega = max(ex.x.omega, ex.y.omega)
    if ex.model == "unbalanced":
        omega = abs(ex.unbalanced.speed)
    if command is not None and ex.x.amplitude == 0.0 and ex.y.amplitude == 0.0:
        period = command.every
    elif omega <= 0.0:
        return Window(transient, transient + length)
    else:
        period = 2.0 * math.pi / omega
    t0 = math.ceil(transient / period) * period
    return Window(t0, t0 + math.floor(length / period) * period)


# Contact settings of the stick-creep block test: (label, MujocoSettings changes).
CREEP_VARIANTS = (
    ("elliptic, impratio 1, noslip 0", dict(cone="elliptic", impratio=1.0, noslip_iterations=0)),
    ("elliptic, impratio 10, noslip 0", dict(cone="elliptic", impratio=10.0, noslip_iterations=0)),
    ("elliptic, impratio 100, noslip 0", dict(cone="elliptic", impratio=100.0, noslip_iterations=0)),
    ("elliptic, impratio 100, noslip 20 (chosen)", dict(cone="elliptic", impratio=100.0, noslip_iterations=20)),
    ("pyramidal, noslip 0", dict(cone="pyramidal", noslip_iterations=0)),
    ("pyramidal, noslip 20", dict(cone="pyramidal", noslip_iterations=20)),
)
CREEP_FRACTIONS = (0.25, 0.5, 0.9)   # block push as a share of mu*m*g
# Other MuJoCo settings tried on the default scenario (mu = mu_k), against the chosen ones.
ALTERNATIVES = (
    ("pyramidal cone, noslip 20", dict(cone="pyramidal")),
    ("elliptic, impratio 10", dict(impratio=10.0)),
    ("no noslip iterations", dict(noslip_iterations=0)),
    ("step 0.1 ms", dict(timestep=1e-4)),
    ("step 1 ms, solref 2 ms", dict(timestep=1e-3, solref=(0.002, 1.0))),
)
# Where impacts shape the motion, MuJoCo converged step by step: (solref time constant, MuJoCo
# step) [s]; first the step at the chosen contact, then a stiffer contact at a step as fine
# relative to it. (At 0.2 ms a sliding foot's micro-bounces on its 1 ms contact exceed the
# 0.1 mm flight gap and count as flight; a ladder that stiffens the contact with a step in
# proportion keeps that artefact at every rung.)
CONTACT_LADDER = ((0.001, 1e-4), (0.001, 5e-5), (0.0005, 2.5e-5))
