"""The robot's speed map: the steady walking speed of each gait over the allowed excitation
ranges of a scenario, computed with the batch stepper or read from a ``vibro-sweep`` CSV.

With the ideal generator the map covers force families (:class:`ControlRanges`); with the
unbalanced exciter it is a *rotor map*: the walking speed over rotor speed commands
(:meth:`SpeedMap.compute_rotors`, or a sweep over ``excitation.unbalanced.speed``), each lane
from rest with the motor's lag in it (the rotors spin up from 0 to the command)."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vibro_ros.control.gait import Gait
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import Params
from vibro_ros.params_file import check_file
from vibro_ros.sweep.names import ALIASES, DERIVED, DIRECT, apply
from vibro_ros.sweep.runner import natural_frequencies, run_lanes
from vibro_ros.sweep.table import read_csv

# Default families, as fractions of the upper natural frequency omega2: the speed peaks
# below omega2 (docs/exploration.md, "Resonance") and falls off above it.
OMEGA_FRACTIONS = (0.6, 0.7, 0.8, 0.9)
# Force directions to the ground [rad] (F1x = F cos, F1y = F sin): walking needs a vertical
# part (it unloads the feet) and a horizontal part (it pushes them).
ANGLES = (math.radians(30.0), math.radians(50.0), math.radians(70.0))
# Phase of F1y minus phase of F1x [rad]: in phase, and the two quarter shifts, where
# backward gaits may appear.
PHASE_SHIFTS = (0.0, math.pi / 2, -math.pi / 2)
FORCES = 25          # force amplitudes per family, from 0 to the family's cap
DURATION = 3.0       # [s] per lane
TRANSIENT = 1.0      # [s] left out of the mean speed
ROTOR_SPEEDS = 121   # rotor speed commands of a rotor map, 0 to max_speed (0.5 rad/s apart
                     # for the 60 rad/s device: the speed's knee above stiction is ~2 rad/s wide)
# [s] per lane of a rotor map, and left out of its mean speed: near the knee above stiction
# the walking speed at a fixed rotor speed builds up over seconds after the spin-up (~0.5 s)
ROTOR_DURATION = 8.0
ROTOR_TRANSIENT = 4.0
ROTOR_SPEED_NAME = "excitation.unbalanced.speed"   # the sweep's name of the rotor command
MAX_SPEED_MAP_BYTES = 64 << 20   # [bytes] a larger speed map CSV is refused unread
# Columns of a vibro-sweep CSV that may vary between the lanes of a speed map: excitation only.
_EXCITATION_AXES = frozenset(n for n, (targets, _) in ALIASES.items()
                             if all(t.startswith("excitation.") for t in targets)) | \
    set(DERIVED) | {n for n in DIRECT if n.startswith("excitation.")}


@dataclass(frozen=True)
class ControlRanges:
    """The excitation a speed map covers: families (omega x direction x phase shift), each
    with ``forces`` force amplitudes from 0 to its cap.

    omegas [rad/s]; angles [rad]: force direction to the ground; phase_shifts [rad]: y_phase
    minus x_phase; max_force [N]: the largest force amplitude allowed. A family's cap is the
    smaller of max_force and the force whose vertical part equals the robot's weight
    ``weight`` [N] (beyond it the feet are unloaded every period: no use for a gait that
    stays on the ground, so the grid spends no lanes there).
    """

    omegas: tuple[float, ...]
    angles: tuple[float, ...]
    phase_shifts: tuple[float, ...]
    max_force: float
    weight: float
    forces: int = FORCES

    def __post_init__(self) -> None:
        for name in ("omegas", "angles", "phase_shifts"):
            values = tuple(float(v) for v in getattr(self, name))
            if not values or not all(math.isfinite(v) for v in values):
                raise ConfigError(f"ControlRanges.{name} must be finite numbers, got {values!r}")
            object.__setattr__(self, name, values)
        if not all(w > 0.0 for w in self.omegas):
            raise ConfigError(f"ControlRanges.omegas must be > 0 rad/s, got {self.omegas!r}")
        if not all(0.0 < a < math.pi for a in self.angles):
            raise ConfigError(f"ControlRanges.angles must be in (0, pi) rad, got {self.angles!r}")
        if not (math.isfinite(self.max_force) and self.max_force > 0.0):
            raise ConfigError(f"ControlRanges.max_force must be > 0 N, got {self.max_force!r}")
        if not (isinstance(self.forces, int) and self.forces >= 2):
            raise ConfigError(f"ControlRanges.forces must be a whole number >= 2, got {self.forces!r}")

    @classmethod
    def for_scenario(cls, params: Params, max_force: float, *, forces: int = FORCES,
                     omega_fractions=OMEGA_FRACTIONS, angles=ANGLES,
                     phase_shifts=PHASE_SHIFTS) -> "ControlRanges":
        """The default ranges of a scenario: ``omega_fractions`` of its upper natural frequency
        omega2, the given directions and phase shifts, force amplitudes up to ``max_force`` [N]
        (the sim's max_force setting)."""
        omega2 = 2.0 * math.pi * natural_frequencies(params)[1]
        if not math.isfinite(omega2):
            raise ConfigError("the scenario has no upper natural frequency (no stable rest "
                              "state): give ControlRanges.omegas explicitly")
        weight = (params.m1 + params.foot_mass) * params.g
        return cls(tuple(f * omega2 for f in omega_fractions), tuple(angles),
                   tuple(phase_shifts), float(max_force), weight, forces)

    def cap(self, angle: float) -> float:
        """The largest force amplitude [N] of the family with direction ``angle`` [rad]."""
        return min(self.max_force, self.weight / math.sin(angle))

    def gaits(self) -> list[Gait]:
        """Every gait of the grid, family by family, force amplitude fastest."""
        out = []
        for omega, angle, shift in itertools.product(self.omegas, self.angles, self.phase_shifts):
            for f in np.linspace(0.0, self.cap(angle), self.forces):
                out.append(Gait(float(f) * math.cos(angle), float(f) * math.sin(angle), omega,
                                0.0, shift))
        return out


def scenario_map(scenario) -> "SpeedMap":
    """The map the speed controller computes at start for a ``vibro_ros.config.Scenario``:
    the default control ranges, force amplitudes up to its sim's ``max_force``; with the
    unbalanced exciter its rotor map (:meth:`SpeedMap.compute_rotors`)."""
    if scenario.params.excitation.model == "unbalanced":
        return SpeedMap.compute_rotors(scenario.params)
    ranges = ControlRanges.for_scenario(scenario.params, scenario.settings.max_force)
    return SpeedMap.compute(scenario.params, ranges)


def slow_period(params: Params) -> float:
    """Period 2*pi/omega1 [s] of the lower natural mode of the body on held feet (NaN where
    it is not stiff)."""
    f1 = natural_frequencies(params)[0]
    return 1.0 / f1 if f1 > 0 else math.nan


@dataclass(frozen=True)
class SpeedMap:
    """Steady walking speed per gait.

    gaits : (n,) Gait;  mean_speed : (n,) [m/s] (docs/model.md, "Figures of a run"; NaN
    where not valid);  lifts_off : (n,) bool, the feet left the ground after the transient;
    valid : (n,) bool, the lane ran to the end;  source : where it came from;
    wall_time : seconds it took to compute (NaN when loaded);  duration, transient [s]:
    the run behind each lane (NaN when unknown);  status : per lane "ok" or why it stopped;
    slow_period : 2*pi/omega1 [s], the period of the scenario's lower natural mode (it rings
    in the walking speed; the feedback loop averages over it);  cpu_time : CPU seconds of the
    computation, all threads (wall_time is longer on a loaded machine, shorter with more cores).
    """

    gaits: tuple[Gait, ...]
    mean_speed: np.ndarray
    lifts_off: np.ndarray
    valid: np.ndarray
    source: str
    wall_time: float = math.nan
    duration: float = math.nan
    transient: float = math.nan
    status: tuple[str, ...] = field(default=())
    slow_period: float = math.nan
    cpu_time: float = math.nan

    def __len__(self) -> int:
        return len(self.gaits)

    @property
    def rotors(self):
        """The unbalanced exciter of a rotor map (every gait a rotor gait), else None."""
        devices = {g.rotors for g in self.gaits}
        return next(iter(devices)) if len(devices) == 1 else None

    @classmethod
    def compute_rotors(cls, params: Params, speeds=None, duration: float = ROTOR_DURATION,
                       transient: float = ROTOR_TRANSIENT, *, period: float = 1e-3) -> "SpeedMap":
        """The rotor map of ``params`` (its exciter must be ``unbalanced``): each rotor speed
        command of ``speeds`` [rad/s] (default ROTOR_SPEEDS from 0 to max_speed) run with the
        batch stepper from rest, the rotors spinning up under the motor model, for
        ``duration`` [s], the speed taken over whole periods after ``transient`` [s]."""
        ex = params.excitation
        if ex.model != "unbalanced":
            raise ConfigError(f"a rotor map needs excitation.model 'unbalanced', the scenario "
                              f"has {ex.model!r}")
        if speeds is None:
            speeds = np.linspace(0.0, ex.unbalanced.max_speed, ROTOR_SPEEDS)
        gaits = [Gait.of_rotors(ex.unbalanced, float(w)) for w in sorted(speeds)]
        lanes = [params.replace(excitation=dataclasses.replace(ex, unbalanced=g.excitation()
                                                               .unbalanced)) for g in gaits]
        return cls._run(params, gaits, lanes, duration, transient, period,
                        f"computed: {len(gaits)} rotor speeds x {duration:g} s")

    @classmethod
    def compute(cls, params: Params, ranges: ControlRanges, duration: float = DURATION,
                transient: float = TRANSIENT, *, period: float = 1e-3) -> "SpeedMap":
        """Run every gait of ``ranges`` on ``params`` with the batch stepper from rest
        (``duration`` [s], speed over whole periods after ``transient`` [s])."""
        gaits = ranges.gaits()
        lanes = [params.replace(excitation=g.excitation()) for g in gaits]
        return cls._run(params, gaits, lanes, duration, transient, period,
                        f"computed: {len(gaits)} gaits x {duration:g} s")

    @classmethod
    def _run(cls, params: Params, gaits: list[Gait], lanes: list[Params], duration: float,
             transient: float, period: float, source: str) -> "SpeedMap":
        """The map of ``gaits``, each run as its lane of ``lanes`` with the batch stepper
        from rest (timed: wall and CPU seconds)."""
        t0, c0 = time.perf_counter(), time.process_time()
        rows = run_lanes(lanes, duration, transient, period=period)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return cls(tuple(gaits), np.array([r["mean_speed"] for r in rows], float),
                   np.array([r["detached"] for r in rows], bool),
                   np.array([r["valid"] for r in rows], bool), source, wall, float(duration),
                   float(transient), tuple(r["status"] for r in rows), slow_period(params), cpu)

    @classmethod
    def load(cls, path: str | Path, params: Params) -> "SpeedMap":
        """A map from a ``vibro-sweep`` CSV (or :meth:`save`) swept over excitation
        parameters of ``params`` (the scenario the sweep ran on: it supplies every entry the
        CSV does not sweep). ConfigError naming what is wrong."""
        path = Path(path)
        check_file(path, "speed map", MAX_SPEED_MAP_BYTES)   # never /dev/zero into the parser
        try:
            cols = read_csv(str(path))
        except (OSError, ValueError, csv.Error) as exc:
            raise ConfigError(f"speed map {str(path)!r}: cannot read it: {exc}") from exc
        for need in ("mean_speed", "valid", "detached"):
            if need not in cols:
                raise ConfigError(f"speed map {str(path)!r}: no column {need!r} (a CSV written "
                                  "by vibro-sweep has it)")
        first = list(cols).index("lane") + 1 if "lane" in cols else 0
        names = [n for n in list(cols)[first:] if n not in ("f1_hz", "f2_hz")]
        swept = names[:names.index("valid")] if "valid" in names else []
        others = [n for n in swept if n not in _EXCITATION_AXES]
        if others:
            raise ConfigError(f"speed map {str(path)!r}: column(s) {others} are not excitation "
                              "parameters; a speed map varies only the excitation "
                              f"({', '.join(sorted(_EXCITATION_AXES))})")
        if not swept:
            raise ConfigError(f"speed map {str(path)!r}: no swept excitation column")
        rotor_cols = [n for n in swept if n.startswith("excitation.unbalanced.")]
        if rotor_cols and params.excitation.model != "unbalanced":
            raise ConfigError(f"speed map {str(path)!r}: a rotor map (column {rotor_cols[0]!r}) "
                              f"needs a scenario with excitation.model 'unbalanced', this one "
                              f"has {params.excitation.model!r}")
        gaits = []
        for i in range(len(cols["mean_speed"])):
            values = {n: float(cols[n][i]) for n in swept}
            try:
                gaits.append(Gait.from_params(apply(params, values)))
            except ValueError as exc:      # ConfigError is a ValueError too
                raise ConfigError(f"speed map {str(path)!r}, row {i + 1}: {exc}") from exc
        valid = np.asarray(cols["valid"], bool)
        speed = np.where(valid, np.asarray(cols["mean_speed"], float), np.nan)
        status = tuple(str(s) for s in cols.get("status", ["ok"] * len(gaits)))
        return cls(tuple(gaits), speed, np.asarray(cols["detached"], bool), valid,
                   f"loaded: {path.name}", status=status, slow_period=slow_period(params))

    def save(self, path: str | Path) -> None:
        """Write the map as a vibro-sweep-style CSV (x_amplitude, y_amplitude, omega, x_phase, y_phase,
        valid, status, mean_speed, detached; a rotor map: excitation.unbalanced.speed instead
        of the five generator columns), readable by :meth:`load`."""
        rotor = self.rotors is not None
        swept = [ROTOR_SPEED_NAME] if rotor else ["x_amplitude", "y_amplitude", "omega",
                                                  "x_phase", "y_phase"]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["lane", *swept, "valid", "status", "mean_speed", "detached"])
            for j, g in enumerate(self.gaits):
                status = self.status[j] if self.status else "ok"
                values = [g.omega] if rotor else [g.x_amplitude, g.y_amplitude, g.omega,
                                                  g.x_phase, g.y_phase]
                w.writerow([j, *map(repr, values), str(bool(self.valid[j])).lower(),
                            status, repr(float(self.mean_speed[j])),
                            str(bool(self.lifts_off[j])).lower()])


__all__ = ["ControlRanges", "SpeedMap", "scenario_map", "slow_period", "ROTOR_SPEEDS", "ROTOR_SPEED_NAME", "OMEGA_FRACTIONS", "ANGLES", "PHASE_SHIFTS", "FORCES",
           "DURATION", "TRANSIENT"]
