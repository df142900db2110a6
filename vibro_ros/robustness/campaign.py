"""The robustness campaign: many seeded runs of random command programs on one scenario.

Each run (:func:`run_one`) draws a command program and a built-in excitation from its seed
(:mod:`.programs`), advances the :class:`~vibro_ros.model.stepper.Stepper` from rest in chunks
of periods, each period with the program's force at its start (held over the period as the
node holds a command), checks every period end, and records what a device
must never do: a model failure, a non-finite value, the feet below the ground, the body
sunk into the floor beyond its contact's yield, a leg past its end stop, an energy ledger
that does not close. :func:`campaign` runs them in parallel processes and
:data:`CRITERIA` are the limits the summary checks.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.motion_check import leg_stop_lengths
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper, state_from_row
from vibro_ros.robustness.programs import ExcitationBox, random_excitation, random_program

# Limits of the campaign (docs/validation.md states them with the results).
FEET_PENETRATION_LIMIT = 1e-6   # [m] feet below the ground: touchdown is located to 1e-10 s
BODY_PENETRATION_SHARE = 0.1    # body sunk below the floor by more than this share of body_clearance
STOP_OVERRUN_SHARE = 0.1        # a leg past its stop by more than this share of its rest length
ENERGY_RESIDUAL_LIMIT = 1e-4    # relative energy residual at any sample (the ledger closes to 0.01 %)
ENERGY_SAMPLE = 100             # periods between energy-ledger samples
CHUNK = 1000                    # periods per Stepper.advance call


@dataclass(frozen=True)
class Failure:
    """A run that stopped: the exception's ``kind`` (class name), ``time`` [s], ``message``."""

    kind: str
    time: float
    message: str


@dataclass(frozen=True)
class RunRecord:
    """What one campaign run did (SI). ``failure``: None when the run completed.

    steps: periods completed; non_finite_at [s]: first period end with a non-finite state
    value (nan if none); feet_penetration, body_penetration [m]: deepest feet below the
    ground, body below the floor (y < -body_clearance); stop_overrun [-]: largest leg length
    past its end stop, as a share of that leg's rest length; energy_residual [-]: largest
    relative residual of the energy ledger over the samples; flight_share, floor_share,
    stop_share [-]: periods ending with the feet in flight / the body on the floor / a leg
    on a stop; travel [m]: final body x; program, excitation: what was run (one line each).
    """

    index: int
    seed: int
    failure: Failure | None
    steps: int
    non_finite_at: float
    feet_penetration: float
    body_penetration: float
    stop_overrun: float
    energy_residual: float
    flight_share: float
    floor_share: float
    stop_share: float
    travel: float
    program: str
    excitation: str


def draw(params: Params, seed: int, index: int, duration: float, max_force: float,
         box: ExcitationBox):
    """The (params with the run's excitation, command program) of run ``index`` of ``seed``."""
    rng = np.random.default_rng([seed, index])
    excitation = random_excitation(rng, box)
    return params.replace(excitation=excitation), random_program(rng, max_force, duration)


def run_one(params: Params, seed: int, index: int, duration: float = 20.0, period: float = 1e-3,
            max_force: float = 1000.0, box: ExcitationBox = ExcitationBox()) -> RunRecord:
    """Run ``index`` of campaign ``seed``: ``duration`` [s] at ``period`` [s] (see the module)."""
    p, program = draw(params, seed, index, duration, max_force, box)
    ex = p.excitation
    ex_text = (f"x {ex.x.amplitude:.0f} N {ex.x.omega:.1f} rad/s {ex.x.offset:+.0f} N, "
               f"y {ex.y.amplitude:.0f} N {ex.y.omega:.1f} rad/s {ex.y.offset:+.0f} N")
    n = int(round(duration / period))
    forces = np.array([program.force(k * period) for k in range(n)]).reshape(n, 2)
    geo = rest_geometry(p)
    (lo1, hi1), (lo2, hi2) = leg_stop_lengths(p)
    floor = -p.body_clearance
    feet_pen = body_pen = overrun = residual = 0.0
    flights = floor_n = stop_n = 0
    non_finite = math.nan
    failure = None
    done = 0
    travel = 0.0
    try:
        stepper = Stepper(p, period)
        while done < n:
            chunk = stepper.advance(min(CHUNK, n - done), forces[done:done + CHUNK])
            rows = len(chunk)
            if rows:
                bad = ~np.isfinite(chunk.data).all(axis=1)
                if bad.any():
                    non_finite = float(chunk["t"][np.argmax(bad)])
                    done += int(np.argmax(bad)) + 1
                    break
                y, l1, l2 = chunk["y"], chunk["leg1_length"], chunk["leg2_length"]
                feet_pen = max(feet_pen, float(-chunk["feet_z"].min()))
                depth = floor - y
                floor_n += int((depth >= 0.0).sum())
                body_pen = max(body_pen, float(depth.max()))
                flights += int((chunk["mode"] == int(Mode.FLIGHT)).sum())
                if p.stop_stiffness > 0.0:
                    worst = np.maximum(np.maximum(lo1 - l1, l1 - hi1) / geo.l10,
                                       np.maximum(lo2 - l2, l2 - hi2) / geo.l20)
                    stop_n += int((worst > 0.0).sum())
                    overrun = max(overrun, float(worst.max()))
                for i in range(ENERGY_SAMPLE - 1 - done % ENERGY_SAMPLE, rows, ENERGY_SAMPLE):
                    residual = max(residual, state_from_row(chunk.data[i]).energy.relative_residual())
                residual = max(residual, stepper.state.energy.relative_residual())
                travel = float(chunk["x"][-1])
                done += rows
            if not chunk.outcome.ok:
                o = chunk.outcome
                failure = Failure(o.kind, o.time, o.message)
                break
    except Exception as exc:   # noqa: BLE001 - any exception is a failure the campaign reports
        failure = Failure(type(exc).__name__, (done + 1) * period, str(exc))
    share = 1.0 / max(done, 1)
    return RunRecord(index, seed, failure, done, non_finite, max(feet_pen, 0.0),
                     max(body_pen, 0.0), max(overrun, 0.0), residual, flights * share,
                     floor_n * share, stop_n * share, travel, program.describe(), ex_text)


def _job(args) -> RunRecord:
    return run_one(*args)


@dataclass(frozen=True)
class CampaignResult:
    """All runs of :func:`campaign` and how they were made (``wall`` [s], ``jobs`` processes)."""

    params: Params
    records: tuple[RunRecord, ...]
    seed: int
    duration: float
    period: float
    max_force: float
    box: ExcitationBox
    wall: float
    jobs: int


def campaign(params: Params, runs: int = 1000, seed: int = 2026, duration: float = 20.0,
             period: float = 1e-3, max_force: float = 1000.0, box: ExcitationBox = ExcitationBox(),
             jobs: int | None = None, first: int = 0, log=None) -> CampaignResult:
    """Runs ``first`` .. ``first + runs - 1`` of campaign ``seed`` in ``jobs`` processes
    (default: up to 2) -> :class:`CampaignResult`; ``log(line)``: a progress line after
    every tenth of the runs."""
    if not (isinstance(runs, int) and runs >= 1):
        raise ValueError(f"runs must be a positive integer, got {runs!r}")
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (math.isfinite(max_force) and max_force > 0.0):
        raise ValueError(f"max_force must be a positive force [N], got {max_force!r}")
    jobs = jobs or min(2, os.cpu_count() or 1)
    start = time.perf_counter()
    tasks = [(params, seed, i, duration, period, max_force, box) for i in range(first, first + runs)]
    every = max(1, runs // 10)

    def told(done: list) -> None:
        if log is not None and (len(done) % every == 0 or len(done) == runs):
            log(f"robustness: {len(done)}/{runs} runs done, "
                f"{sum(x.failure is not None for x in done)} failed, "
                f"{time.perf_counter() - start:.0f} s")
    out: list = []
    if jobs > 1 and runs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for record in pool.map(_job, tasks, chunksize=max(1, runs // (8 * jobs))):
                out.append(record)
                told(out)
    else:
        for t in tasks:
            out.append(_job(t))
            told(out)
    records = tuple(out)
    return CampaignResult(params, records, seed, float(duration), float(period), float(max_force),
                          box, time.perf_counter() - start, jobs)


@dataclass(frozen=True)
class Criterion:
    """One check of the campaign: ``name``, the ``limit`` in words, the ``worst`` value in
    words, ``bad``: indices of the runs that miss it."""

    name: str
    limit: str
    worst: str
    bad: tuple[int, ...]

    @property
    def meets(self) -> bool:
        return not self.bad


def criteria(result: CampaignResult) -> list[Criterion]:
    """The campaign's checks, computed from its records."""
    r = result.records
    p = result.params
    body_limit = BODY_PENETRATION_SHARE * p.body_clearance

    def worst(values, fmt):
        finite = [v for v in values if math.isfinite(v)]
        if not finite:
            return "n/a"
        return f"{fmt(max(finite))} (99th percentile {fmt(float(np.percentile(finite, 99)))})"

    return [
        Criterion("model failures", "0 runs", f"{sum(x.failure is not None for x in r)} runs",
                  tuple(x.index for x in r if x.failure is not None)),
        Criterion("non-finite values", "0 runs", f"{sum(not math.isnan(x.non_finite_at) for x in r)} runs",
                  tuple(x.index for x in r if not math.isnan(x.non_finite_at))),
        Criterion("feet below the ground", f"<= {FEET_PENETRATION_LIMIT:.0e} m",
                  worst([x.feet_penetration for x in r], lambda v: f"{v:.2e} m"),
                  tuple(x.index for x in r if x.feet_penetration > FEET_PENETRATION_LIMIT)),
        Criterion("body into the floor", f"<= {1000 * body_limit:.1f} mm ({BODY_PENETRATION_SHARE:.0%} "
                  "of body_clearance)", worst([x.body_penetration for x in r], lambda v: f"{1000 * v:.2f} mm"),
                  tuple(x.index for x in r if x.body_penetration > body_limit)),
        Criterion("leg past its end stop", f"<= {STOP_OVERRUN_SHARE:.0%} of its rest length",
                  worst([x.stop_overrun for x in r], lambda v: f"{v:.2%}"),
                  tuple(x.index for x in r if x.stop_overrun > STOP_OVERRUN_SHARE)),
        Criterion("energy residual (relative)", f"<= {ENERGY_RESIDUAL_LIMIT:.0e}",
                  worst([x.energy_residual for x in r], lambda v: f"{v:.2e}"),
                  tuple(x.index for x in r if not x.energy_residual <= ENERGY_RESIDUAL_LIMIT)),
    ]


__all__ = ["RunRecord", "Failure", "CampaignResult", "Criterion", "run_one", "campaign",
           "criteria", "draw"]
