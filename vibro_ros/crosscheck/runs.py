"""The runs of the cross-check and their figures: vibro_ros's Stepper and the MuJoCo twin,
each from rest over a :class:`~vibro_ros.crosscheck.scenarios.Window`, and the process pool
that runs many of them (:func:`run_specs`)."""

from __future__ import annotations

import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from vibro_ros.crosscheck.mjcf import DEFAULT_SETTINGS, FLIGHT, MujocoSettings
from vibro_ros.crosscheck.mujoco_run import run_mujoco
from vibro_ros.crosscheck.probes import block_creep, mechanism_creep
from vibro_ros.crosscheck.scenarios import Window
from vibro_ros.exceptions import VibroError
from vibro_ros.model.motion_check import leg_stop_lengths, on_stop
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

FLIGHT_SHARE = 0.005       # a run "flies" above this share of flight
BLOCKS = 10                # the window's blocks for the statistical error of its averages


@dataclass
class Metrics:
    """Figures of one run over its window (SI). ``error``: why the run failed, else ''."""

    label: str
    speed: float = math.nan
    amplitude: float = math.nan
    share: tuple[float, float, float, float] = (math.nan,) * 4
    speed_spread: float = math.nan   # half the range of 10-period window speeds [m/s]
    stop_share: float = math.nan     # share of steps with a leg past an end stop
    floor_share: float = math.nan    # share of steps with the body's bottom on the floor
    flight: float = math.nan         # share of steps with the feet > flight_gap above the ground
    speed_se: float = math.nan       # standard error of ``speed`` from BLOCKS block averages [m/s]
    flight_se: float = math.nan      # the same for the flight share (1 ms samples)
    dropout: float = 0.0             # MuJoCo: share of micro-bounce steps
    penetration: float = 0.0         # MuJoCo: feet penetration at rest [m]
    wall: float = 0.0
    error: str = ""
    inconsistent: int = 0            # vibro_ros: steps in a slip mode whose feet move the other way
    series: dict = field(default_factory=dict)   # last seconds of t, x, y, feet_x (plots)

    @property
    def ok(self) -> bool:
        return not self.error

    @property
    def flies(self) -> bool:
        return self.ok and self.share[3] > FLIGHT_SHARE

    @property
    def impacts(self) -> bool:
        """Flight, a leg on its stops or the body on the floor for more than FLIGHT_SHARE of
        the time: the regimes where impacts and unilateral contacts shape the motion."""
        return self.flies or (self.ok and max(self.stop_share, self.floor_share) > FLIGHT_SHARE)


def block_errors(t, x, airborne, i0: int, i1: int) -> tuple[float, float]:
    """Standard errors of the mean speed [m/s] and of the flight share over samples i0..i1,
    from BLOCKS equal blocks (sd of the block averages / sqrt(BLOCKS)): how far a chaotic
    motion's window average can move from one run to the next."""
    edges = np.linspace(i0, i1, BLOCKS + 1).round().astype(int)
    speeds = [(x[b] - x[a]) / (t[b] - t[a]) for a, b in zip(edges[:-1], edges[1:])]
    flights = [float(np.mean(airborne[a + 1:b + 1])) for a, b in zip(edges[:-1], edges[1:])]
    root = math.sqrt(BLOCKS)
    return float(np.std(speeds, ddof=1)) / root, float(np.std(flights, ddof=1)) / root


def _metrics(label: str, t, x, y, feet_x, share, win: Window, omega: float, wall: float,
             keep_series: bool, airborne=None, **extra) -> Metrics:
    i0 = int(round(win.t0 / 1e-3))
    i1 = int(round(win.t1 / 1e-3))
    if airborne is not None:
        extra["speed_se"], extra["flight_se"] = block_errors(t, x, airborne, i0, i1)
    speed = (x[i1] - x[i0]) / (t[i1] - t[i0])
    amplitude = 0.5 * float(np.ptp(y[i0:i1 + 1]))
    spread = math.nan
    if omega > 0:
        n = int(round(10 * 2 * math.pi / omega / 1e-3))
        w = [(x[j + n] - x[j]) / (t[j + n] - t[j]) for j in range(i0, i1 - n + 1, n)]
        if len(w) > 1:
            spread = 0.5 * (max(w) - min(w))
    series = {}
    if keep_series:
        j0 = max(i0, i1 - 1500)
        series = {"t": t[j0:i1 + 1].copy(), "x": x[j0:i1 + 1].copy(), "y": y[j0:i1 + 1].copy(),
                  "feet_x": feet_x[j0:i1 + 1].copy()}
    return Metrics(label, float(speed), amplitude, tuple(float(s) for s in share), spread,
                   wall=wall, series=series, **extra)


def twin_period(params: Params) -> float:
    """Stepper period for feet of mass m_f: 1 ms, divided until h*sqrt((k1+k2)/m_f) <= 0.5
    (RK4 then resolves the feet's own oscillation; needed only for light feet)."""
    if params.foot_mass <= 0.0:
        return 1e-3
    omega = math.sqrt((params.k1 + params.k2) / params.foot_mass)
    return 1e-3 / max(1, math.ceil(1e-3 * omega / 0.5))


def run_vibro(label: str, params: Params, win: Window, keep_series: bool = False,
              command=None) -> Metrics:
    """vibro_ros's Stepper from rest to ``win.t1``, sampled every 1 ms; ``command``: an object
    whose ``force(t)`` [N] is applied over each 1 ms from its start. Counts the steps that
    end in a slip mode with the feet moving the other way (``Metrics.inconsistent``) and
    those with a leg past an end stop or the body on the floor."""
    start = time.perf_counter()
    period = twin_period(params)
    sub = int(round(1e-3 / period))
    n = int(round(win.t1 / 1e-3))
    t = np.arange(n + 1) * 1e-3
    x, y, fx = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    modes = np.zeros(n * sub, dtype=int)
    contacts = np.zeros((2, n * sub), dtype=bool)   # leg on a stop, body on the floor
    limits = leg_stop_lengths(params)
    floor = -params.body_clearance
    airborne = np.zeros(n * sub, dtype=bool)   # feet more than the flight gap above the ground
    gap = DEFAULT_SETTINGS.flight_gap
    inconsistent = 0
    fwd, bwd = Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD
    try:
        st = Stepper(params, period)
        for j in range(1, n + 1):
            force = (0.0, 0.0) if command is None else command.force((j - 1) * 1e-3)
            for k in range(sub):
                s = st.step(force)
                i = (j - 1) * sub + k
                modes[i] = int(s.mode)
                contacts[0, i] = on_stop(params, s.leg_lengths, limits)
                contacts[1, i] = s.y <= floor
                airborne[i] = s.feet_z > gap
                if (s.mode is fwd and s.feet_vx < -1e-6) or (s.mode is bwd and s.feet_vx > 1e-6):
                    inconsistent += 1
            x[j], y[j], fx[j] = s.x, s.y, s.feet_x
    except VibroError as exc:
        return Metrics(label, error=f"{type(exc).__name__}: {exc}", inconsistent=inconsistent,
                       wall=time.perf_counter() - start)
    i0 = int(round(win.t0 / period))
    after = modes[i0:]
    share = np.bincount(after, minlength=4)[:4] / max(len(after), 1)
    omega = max(params.excitation.x.omega, params.excitation.y.omega)
    sampled = np.concatenate(([False], airborne[sub - 1::sub]))   # at the 1 ms samples, as t
    return _metrics(label, t, x, y, fx, share, win, omega, time.perf_counter() - start, keep_series,
                    airborne=sampled, inconsistent=inconsistent, stop_share=float(contacts[0, i0:].mean()),
                    floor_share=float(contacts[1, i0:].mean()), flight=float(airborne[i0:].mean()))


def run_mj(label: str, params: Params, win: Window, settings: MujocoSettings,
           keep_series: bool = False, command=None) -> Metrics:
    """The MuJoCo twin from its settled rest state to ``win.t1``, sampled every 1 ms, with the
    same ``command`` as :func:`run_vibro`."""
    start = time.perf_counter()
    run = run_mujoco(params, win.t1, settings, sample=1e-3, t0=win.t0, command=command)
    omega = max(params.excitation.x.omega, params.excitation.y.omega)
    return _metrics(label, run.t, run.x, run.y, run.feet_x, run.mode_share, win, omega,
                    time.perf_counter() - start, keep_series, airborne=run.mode == FLIGHT,
                    dropout=run.dropout_share,
                    penetration=run.penetration, stop_share=run.stop_share,
                    floor_share=run.floor_share, flight=run.mode_share[3])


def _job(spec):
    """One run of ``spec`` = (kind, *arguments); kind: vibro, mujoco, block_creep, mechanism_creep."""
    kind, args = spec[0], spec[1:]
    if kind == "vibro":
        return run_vibro(*args)
    if kind == "mujoco":
        return run_mj(*args)
    if kind == "block_creep":
        settings, fractions, mass, mu, g = args
        return [block_creep(settings, mass, mu, g, f) for f in fractions]
    if kind == "mechanism_creep":
        params, settings, fraction = args
        return mechanism_creep(params, settings, fraction)
    raise ValueError(kind)


def run_specs(specs: list, jobs: int, log=None) -> list:
    """Run ``specs`` in ``jobs`` processes, MuJoCo runs first; results in the given order.
    ``log(line)``, if given, hears of every finished run (the whole takes minutes)."""
    order = sorted(range(len(specs)), key=lambda i: 0 if specs[i][0] == "mujoco" else 1)
    outputs: list = [None] * len(specs)
    start = time.perf_counter()

    def done(n: int, i: int) -> None:
        if log is not None:
            label = specs[i][1] if isinstance(specs[i][1], str) else specs[i][0]
            log(f"crosscheck: {n}/{len(specs)} runs done ({specs[i][0]} {label}), "
                f"{time.perf_counter() - start:.0f} s")
    if jobs > 1 and len(specs) > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for n, (i, out) in enumerate(zip(order, pool.map(_job, [specs[i] for i in order])), 1):
                outputs[i] = out
                done(n, i)
    else:
        for n, i in enumerate(order, 1):
            outputs[i] = _job(specs[i])
            done(n, i)
    return outputs
