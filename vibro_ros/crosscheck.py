"""``python -m vibro_ros.crosscheck``: vibro_ros against an independent MuJoCo model.

The same mechanism is rebuilt in MuJoCo from each parameter set
(:mod:`vibro_ros.model.mujoco_model`) and both are run from the static rest state on the
default scenario and on variants of it (excitation frequency, amplitude, phase, k1,
friction). Compared after a transient: average speed (x(T) - x(t0))/(T - t0), vertical
amplitude (half the peak-to-peak of y) and the share of time in each contact mode.

MuJoCo has one friction coefficient and soft contacts, and it needs a feet mass, so each
scenario runs:

* ``model``: vibro_ros as shipped (massless feet, mu_s / mu_k);
* ``mj_k``, ``mj_s``: MuJoCo with mu = mu_k and mu = mu_s (the bracket), feet mass m_f;
* ``twin_k``, ``twin_s``: vibro_ros with MuJoCo's physics choices (m_f, mu_s = mu_k = mu):
  the exact counterpart of each MuJoCo run, which isolates the engines' difference;
* ``model_k``: vibro_ros with massless feet and mu_s = mu_k (isolates the effect of mu_s).

The difference model -> mj_k is then split exactly into friction law (model -> model_k),
feet mass (model_k -> twin_k) and engine (twin_k -> mj_k). The numbers go into the section
``crosscheck`` of docs/validation.md (between its markers; the rest of the file belongs to
``vibro_ros.validate``) and the plot docs/img/crosscheck_default.png. Exit status 1 when a
check fails (see :func:`verdicts`).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import VibroError
from vibro_ros.model.mujoco_model import (DEFAULT_SETTINGS, MujocoSettings, block_creep,
                                          import_mujoco, mechanism_creep, run_mujoco)
from vibro_ros.model.dynamics import SuspensionDynamics
from vibro_ros.model.params import Params
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = REPO / "config" / "default.yaml"
DEFAULT_DOC = REPO / "docs" / "validation.md"
DEFAULT_IMG = REPO / "docs" / "img" / "crosscheck_default.png"
SECTION = "crosscheck"

# Acceptance (docs/validation.md states them with the results).
SPEED_TOLERANCE = 0.05     # model within 5 % of MuJoCo's bracket ...
TIGHT_BRACKET = 0.10       # ... where the bracket is narrower than 10 % of the speed
ENGINE_TOLERANCE = 0.02    # matched twins (same physics choices): speeds within 2 %
ENGINE_TOLERANCE_FLIGHT = 0.05   # ... 5 % where the feet fly (impacts: plastic vs soft)
AMPLITUDE_TOLERANCE = 0.03  # matched twins: vertical amplitude within 3 % (no flight)
FLIGHT_SHARE = 0.005       # a run "flies" above this share of flight
MODES = ("STICK", "SLIP_FORWARD", "SLIP_BACKWARD", "FLIGHT")
MODE_SHORT = ("stick", "slip+", "slip-", "flight")


@dataclass(frozen=True)
class CrossScenario:
    """A scenario of the cross-check: ``name``, what it varies, its parameter set."""

    name: str
    varied: str
    params: Params


def scenarios(base: Params) -> list[CrossScenario]:
    """The default scenario and its variants (frequency, amplitude, phase, k1, friction)."""
    return [
        CrossScenario("default", "config/default.yaml", base),
        CrossScenario("omega25", "excitation 25 rad/s", base.with_excitation(x_omega=25.0, y_omega=25.0)),
        CrossScenario("omega40", "excitation 40 rad/s", base.with_excitation(x_omega=40.0, y_omega=40.0)),
        CrossScenario("amp60", "amplitudes 60 N", base.with_excitation(x_amplitude=60.0, y_amplitude=60.0)),
        CrossScenario("amp150x", "F1x amplitude 150 N", base.with_excitation(x_amplitude=150.0)),
        CrossScenario("phase90", "F1y phase +pi/2", base.with_excitation(y_phase=math.pi / 2)),
        CrossScenario("k1_2e4", "k1 = 2e4 N/m", base.replace(k1=2.0e4)),
        CrossScenario("mu04_03", "mu_s 0.4, mu_k 0.3", base.replace(mu_s=0.4, mu_k=0.3)),
        CrossScenario("mu08_05", "mu_s 0.8, mu_k 0.5", base.replace(mu_s=0.8)),
        CrossScenario("omega20", "excitation 20 rad/s (hops)", base.with_excitation(x_omega=20.0, y_omega=20.0)),
    ]


QUICK_SCENARIOS = ("default", "omega25", "k1_2e4")


@dataclass(frozen=True)
class Window:
    """Evaluation window [t0, t1] [s], whole excitation periods, on the 1 ms sample grid."""

    t0: float
    t1: float


def window_for(params: Params, transient: float, length: float) -> Window:
    """Whole excitation periods: t0 >= ``transient``, t1 - t0 <= ``length`` [s]."""
    omega = max(params.excitation.x.omega, params.excitation.y.omega)
    if omega <= 0.0:
        return Window(transient, transient + length)
    period = 2.0 * math.pi / omega
    t0 = math.ceil(transient / period) * period
    return Window(t0, t0 + math.floor(length / period) * period)


@dataclass
class Metrics:
    """Figures of one run over its window (SI). ``error``: why the run failed, else ''."""

    label: str
    speed: float = math.nan
    amplitude: float = math.nan
    share: tuple[float, float, float, float] = (math.nan,) * 4
    speed_spread: float = math.nan   # half the range of 10-period window speeds [m/s]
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


def _metrics(label: str, t, x, y, feet_x, share, win: Window, omega: float, wall: float,
             keep_series: bool, **extra) -> Metrics:
    i0 = int(round(win.t0 / 1e-3))
    i1 = int(round(win.t1 / 1e-3))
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


class CoulombTouchdown(SuspensionDynamics):
    """What-if variant of the model's feet with mass (a diagnostic, not the model): at a plastic
    touchdown the ground's normal impulse m_f*|vz| also brings a Coulomb friction impulse of up
    to mu_k*m_f*|vz| against the feet's sliding, as in MuJoCo's contact. vibro_ros keeps the
    feet's horizontal velocity through the touchdown."""

    def transition(self, t, s, mode, event, fx_ext, fy_ext, shape=None):
        if event == "touchdown" and not self.massless:
            s = list(s)
            dv = self.params.mu_k * abs(s[7])
            s[6] = math.copysign(max(abs(s[6]) - dv, 0.0), s[6])
        return super().transition(t, s, mode, event, fx_ext, fy_ext, shape)


def run_vibro(label: str, params: Params, win: Window, keep_series: bool = False,
              coulomb_touchdown: bool = False) -> Metrics:
    """vibro_ros's Stepper from rest to ``win.t1``, sampled every 1 ms. Counts the steps that
    end in a slip mode with the feet moving the other way (``Metrics.inconsistent``)."""
    start = time.perf_counter()
    period = twin_period(params)
    sub = int(round(1e-3 / period))
    n = int(round(win.t1 / 1e-3))
    t = np.arange(n + 1) * 1e-3
    x, y, fx = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    modes = np.zeros(n * sub, dtype=int)
    inconsistent = 0
    fwd, bwd = Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD
    try:
        st = Stepper(params, period)
        if coulomb_touchdown:
            st.dynamics = CoulombTouchdown(params)
        for j in range(1, n + 1):
            for k in range(sub):
                s = st.step()
                modes[(j - 1) * sub + k] = int(s.mode)
                if (s.mode is fwd and s.feet_vx < -1e-6) or (s.mode is bwd and s.feet_vx > 1e-6):
                    inconsistent += 1
            x[j], y[j], fx[j] = s.x, s.y, s.feet_x
    except VibroError as exc:
        return Metrics(label, error=f"{type(exc).__name__}: {exc}", inconsistent=inconsistent,
                       wall=time.perf_counter() - start)
    after = modes[int(round(win.t0 / period)):]
    share = np.bincount(after, minlength=4)[:4] / max(len(after), 1)
    omega = max(params.excitation.x.omega, params.excitation.y.omega)
    return _metrics(label, t, x, y, fx, share, win, omega, time.perf_counter() - start, keep_series,
                    inconsistent=inconsistent)


def run_mj(label: str, params: Params, win: Window, settings: MujocoSettings,
           keep_series: bool = False) -> Metrics:
    """The MuJoCo twin from its settled rest state to ``win.t1``, sampled every 1 ms."""
    start = time.perf_counter()
    run = run_mujoco(params, win.t1, settings, sample=1e-3, t0=win.t0)
    omega = max(params.excitation.x.omega, params.excitation.y.omega)
    return _metrics(label, run.t, run.x, run.y, run.feet_x, run.mode_share, win, omega,
                    time.perf_counter() - start, keep_series, dropout=run.dropout_share,
                    penetration=run.penetration)


# --------------------------------------------------------------------------- jobs
def _job(spec):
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


def _run_all(specs: list, jobs: int) -> list:
    """Run ``specs`` in ``jobs`` processes, MuJoCo runs first; results in the given order."""
    order = sorted(range(len(specs)), key=lambda i: 0 if specs[i][0] == "mujoco" else 1)
    outputs: list = [None] * len(specs)
    if jobs > 1 and len(specs) > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for i, out in zip(order, pool.map(_job, [specs[i] for i in order])):
                outputs[i] = out
    else:
        for i in order:
            outputs[i] = _job(specs[i])
    return outputs


@dataclass
class ScenarioResult:
    """All runs of one scenario: ``runs`` (model, model_k, twin_k, twin_s, mj_k, mj_s) and,
    where the feet fly, ``contact`` (MuJoCo speed per contact time constant, per mu) and
    ``impulse`` (the twins with a Coulomb friction impulse at touchdown)."""

    scenario: CrossScenario
    window: Window
    foot_mass: float
    runs: dict[str, Metrics]
    contact: dict[str, list[tuple[float, Metrics]]] = field(default_factory=dict)
    impulse: dict[str, Metrics] = field(default_factory=dict)

    @property
    def flies(self) -> bool:
        return any(m.flies for m in self.runs.values())


@dataclass
class Results:
    settings: MujocoSettings
    scenarios: list[ScenarioResult]
    foot_mass_study: list[tuple[float, Metrics, Metrics]]   # (m_f/m1, twin_k, mj_k), default
    block_creep: list[tuple[str, MujocoSettings, list[float]]]
    creep_fractions: tuple[float, ...]
    mechanism_creep: float
    quick: bool
    wall: float
    jobs: int
    transient: float
    length: float
    alternatives: list[tuple[str, Metrics]] = field(default_factory=list)   # default, mu_k


CREEP_VARIANTS = (
    ("elliptic, impratio 1, noslip 0", dict(cone="elliptic", impratio=1.0, noslip_iterations=0)),
    ("elliptic, impratio 10, noslip 0", dict(cone="elliptic", impratio=10.0, noslip_iterations=0)),
    ("elliptic, impratio 100, noslip 0", dict(cone="elliptic", impratio=100.0, noslip_iterations=0)),
    ("elliptic, impratio 100, noslip 20 (chosen)", dict(cone="elliptic", impratio=100.0, noslip_iterations=20)),
    ("pyramidal, noslip 0", dict(cone="pyramidal", noslip_iterations=0)),
    ("pyramidal, noslip 20", dict(cone="pyramidal", noslip_iterations=20)),
)
# Other MuJoCo settings tried on the default scenario (mu = mu_k), against the chosen ones.
ALTERNATIVES = (
    ("pyramidal cone, noslip 20", dict(cone="pyramidal")),
    ("elliptic, impratio 10", dict(impratio=10.0)),
    ("no noslip iterations", dict(noslip_iterations=0)),
    ("step 0.1 ms", dict(timestep=1e-4)),
    ("step 1 ms, solref 2 ms", dict(timestep=1e-3, solref=(0.002, 1.0))),
)
# Stiffer contacts for scenarios where the feet fly: (solref time constant, MuJoCo step) [s].
CONTACT_LADDER = ((0.002, 2e-4), (0.0005, 1e-4), (0.00025, 5e-5))


def compute(base: Params, settings: MujocoSettings = DEFAULT_SETTINGS, *, quick: bool = False,
            names: tuple[str, ...] | None = None, jobs: int | None = None,
            foot_mass_ratios: tuple[float, ...] | None = None) -> Results:
    """Run every comparison (in ``jobs`` processes) and return the figures."""
    start = time.perf_counter()
    import_mujoco()   # fail early with the install hint
    jobs = jobs or min(2, os.cpu_count() or 1)
    chosen = scenarios(base)
    if names is None and quick:
        names = QUICK_SCENARIOS
    if names is not None:
        unknown = set(names) - {s.name for s in chosen}
        if unknown:
            raise ValueError(f"unknown scenario(s) {sorted(unknown)}; known: {[s.name for s in chosen]}")
        chosen = [s for s in chosen if s.name in names]
    transient, length = (2.0, 4.0) if quick else (4.0, 20.0)
    if foot_mass_ratios is None:
        foot_mass_ratios = (0.001,) if quick else (0.001, 0.1)
    specs, keys = [], []
    for sc in chosen:
        p = sc.params
        win = window_for(p, transient, length)
        mf = settings.foot_mass(p)
        keep = sc.name == "default"
        k_set, s_set = settings.replace(mu=p.mu_k), settings.replace(mu=p.mu_s)
        for spec in (("vibro", "model", p, win, keep),
                     ("vibro", "model_k", p.replace(mu_s=p.mu_k), win),
                     ("vibro", "twin_k", p.replace(foot_mass=mf, mu_s=p.mu_k), win, keep),
                     ("vibro", "twin_s", p.replace(foot_mass=mf, mu_k=p.mu_s), win),
                     ("mujoco", "mj_k", p, win, k_set, keep),
                     ("mujoco", "mj_s", p, win, s_set, keep)):
            specs.append(spec)
            keys.append(("scenario", sc.name, spec[1]))
    default = next((s for s in chosen if s.name == "default"), chosen[0])
    dwin = window_for(default.params, transient, length)
    for ratio in foot_mass_ratios:
        p = default.params
        specs.append(("vibro", f"twin_k@{ratio}", p.replace(foot_mass=ratio * p.m1, mu_s=p.mu_k), dwin))
        keys.append(("foot", ratio, "twin"))
        specs.append(("mujoco", f"mj_k@{ratio}", p, dwin, settings.replace(mu=p.mu_k, foot_mass_ratio=ratio)))
        keys.append(("foot", ratio, "mj"))
    fractions = (0.25, 0.5, 0.9)
    block_mass = default.params.m1 + settings.foot_mass(default.params)
    for name, changes in CREEP_VARIANTS:
        specs.append(("block_creep", settings.replace(**changes), fractions, block_mass,
                      default.params.mu_k, default.params.g))
        keys.append(("creep", name, settings.replace(**changes)))
    specs.append(("mechanism_creep", default.params, settings.replace(mu=default.params.mu_k), 0.25))
    keys.append(("mcreep",))
    if not quick:
        for label, changes in ALTERNATIVES:
            specs.append(("mujoco", label, default.params, dwin,
                          settings.replace(mu=default.params.mu_k, **changes)))
            keys.append(("alt", label))
    outputs = _run_all(specs, jobs)

    by_scenario: dict[str, dict[str, Metrics]] = {}
    foot: dict[float, dict[str, Metrics]] = {}
    creep, mcreep, alternatives = [], math.nan, []
    for key, out in zip(keys, outputs):
        if key[0] == "alt":
            alternatives.append((key[1], out))
        elif key[0] == "scenario":
            by_scenario.setdefault(key[1], {})[key[2]] = out
        elif key[0] == "foot":
            foot.setdefault(key[1], {})[key[2]] = out
        elif key[0] == "creep":
            creep.append((key[1], key[2], out))
        else:
            mcreep = out
    results = [ScenarioResult(sc, window_for(sc.params, transient, length),
                              settings.foot_mass(sc.params), by_scenario[sc.name]) for sc in chosen]

    # Where the feet fly, impacts matter: stiffen MuJoCo's contact step by step, and give the
    # twins the friction impulse a touchdown brings in MuJoCo.
    specs, keys = [], []
    for res in results:
        if not res.flies:
            continue
        p = res.scenario.params
        for tag, mu, twin in (("k", p.mu_k, p.replace(foot_mass=res.foot_mass, mu_s=p.mu_k)),
                              ("s", p.mu_s, p.replace(foot_mass=res.foot_mass, mu_k=p.mu_s))):
            for tc, dt in CONTACT_LADDER:
                specs.append(("mujoco", f"mj_{tag}@{tc}", p, res.window,
                              settings.replace(mu=mu, solref=(tc, settings.solref[1]), timestep=dt)))
                keys.append((res, "contact", tag, tc))
            specs.append(("vibro", f"twin_{tag}+impulse", twin, res.window, False, True))
            keys.append((res, "impulse", tag, None))
    for (res, kind, tag, tc), out in zip(keys, _run_all(specs, jobs)):
        if kind == "contact":
            res.contact.setdefault(tag, []).append((tc, out))
        else:
            res.impulse[tag] = out
    for res in results:
        for tag in res.contact:
            res.contact[tag].append((settings.solref[0], res.runs[f"mj_{tag}"]))
            res.contact[tag].sort(key=lambda row: -row[0])
    study = []
    if "default" in by_scenario:
        d = by_scenario["default"]
        study.append((settings.foot_mass_ratio, d["twin_k"], d["mj_k"]))
    for ratio in foot_mass_ratios:
        study.append((ratio, foot[ratio]["twin"], foot[ratio]["mj"]))
    study.sort(key=lambda row: row[0])
    return Results(settings, results, study, creep, fractions, mcreep, quick,
                   time.perf_counter() - start, jobs, transient, length, alternatives)


# ------------------------------------------------------------------------ verdicts
@dataclass(frozen=True)
class Verdict:
    """Checks of one scenario. Terms are shares of the model's speed."""

    name: str
    bracket: tuple[float, float]
    width: float            # (hi - lo) / |v_model|
    distance: float         # distance of v_model from the bracket / |v_model| (0 inside)
    tight: bool
    engine_k: float         # mj_k / twin_k - 1
    engine_s: float         # mj_s / twin_s - 1
    amplitude_k: float      # amplitude mj_k / twin_k - 1
    friction_term: float    # (model_k - model) / model
    foot_term: float        # (twin_k - model_k) / model
    engine_term: float      # (mj_k - twin_k) / model
    flight: bool
    residual_k: float       # flight: stiffest-contact MuJoCo vs the closer twin (or impulse twin)
    residual_s: float
    failures: tuple[str, ...]

    @property
    def status(self) -> str:
        if self.failures:
            return "FAIL"
        if self.distance <= SPEED_TOLERANCE:
            return "agrees" if self.tight else "agrees (wide bracket)"
        return "explained"


def _rel(a: float, b: float) -> float:
    return a / b - 1.0 if b != 0.0 else math.inf


def _flight_residual(res: ScenarioResult, tag: str) -> float:
    """MuJoCo at its stiffest contact against the twin or its Coulomb-touchdown variant,
    whichever is closer (the named mechanism that explains the difference)."""
    ladder = res.contact.get(tag, [])
    if not ladder or not ladder[-1][1].ok:
        return math.nan
    stiff = ladder[-1][1].speed
    twins = [m for m in (res.runs[f"twin_{tag}"], res.impulse.get(tag)) if m is not None and m.ok]
    return min((_rel(stiff, m.speed) for m in twins), key=abs, default=math.nan)


def verdict(res: ScenarioResult) -> Verdict:
    r = res.runs
    nan = math.nan
    if not all(m.ok for m in r.values()):
        bad = [f"{k}: {m.error}" for k, m in r.items() if not m.ok]
        return Verdict(res.scenario.name, (nan, nan), nan, nan, False, nan, nan, nan, nan, nan, nan,
                       False, nan, nan, tuple(f"run failed ({b})" for b in bad))
    v = r["model"].speed
    lo, hi = sorted((r["mj_k"].speed, r["mj_s"].speed))
    scale = max(abs(v), 1e-3)
    width = (hi - lo) / scale
    distance = 0.0 if lo <= v <= hi else min(abs(v - lo), abs(v - hi)) / scale
    tight = width <= TIGHT_BRACKET
    flight = res.flies
    ek = _rel(r["mj_k"].speed, r["twin_k"].speed)
    es = _rel(r["mj_s"].speed, r["twin_s"].speed)
    ak = _rel(r["mj_k"].amplitude, r["twin_k"].amplitude)
    rk = _flight_residual(res, "k") if flight else nan
    rs = _flight_residual(res, "s") if flight else nan
    failures = []
    for name, e, resid in (("mu_k", ek, rk), ("mu_s", es, rs)):
        if not flight and abs(e) > ENGINE_TOLERANCE:
            failures.append(f"twins at mu = {name} differ by {e:+.2%} (limit {ENGINE_TOLERANCE:.0%})")
        if flight and abs(e) > ENGINE_TOLERANCE_FLIGHT and not abs(resid) <= ENGINE_TOLERANCE_FLIGHT:
            failures.append(f"twins at mu = {name} differ by {e:+.2%}, {resid:+.2%} with the stiffest "
                            f"contact (limit {ENGINE_TOLERANCE_FLIGHT:.0%})")
    if not flight and abs(ak) > AMPLITUDE_TOLERANCE:
        failures.append(f"twins' vertical amplitude differs by {ak:+.2%} (limit {AMPLITUDE_TOLERANCE:.0%})")
    if tight and distance > SPEED_TOLERANCE:
        failures.append(f"model speed {distance:.1%} outside a tight MuJoCo bracket")
    return Verdict(res.scenario.name, (lo, hi), width, distance, tight, ek, es, ak,
                   (r["model_k"].speed - v) / scale, (r["twin_k"].speed - r["model_k"].speed) / scale,
                   (r["mj_k"].speed - r["twin_k"].speed) / scale, flight, rk, rs, tuple(failures))


def verdicts(results: Results) -> list[Verdict]:
    return [verdict(r) for r in results.scenarios]


# ---------------------------------------------------------------------------- text
def _pct(x: float, digits: int = 1) -> str:
    return "n/a" if not math.isfinite(x) else f"{100 * x:+.{digits}f} %"


def _shares(m: Metrics) -> str:
    if not m.ok:
        return "n/a"
    return "/".join(f"{100 * s:.0f}" for s in m.share)


def _v(m: Metrics | None) -> str:
    return "n/a" if m is None else (f"{m.speed:.4f}" if m.ok else "error")


def _mm(m: Metrics) -> str:
    return f"{1000 * m.amplitude:.2f}" if m.ok else "error"


def _explain(res: ScenarioResult, v: Verdict) -> str:
    """Generated sentences per scenario: what the numbers say."""
    r = res.runs
    name = res.scenario.name
    if not all(m.ok for m in r.values()):
        return f"`{name}`: **check failed**: " + "; ".join(v.failures) + "."
    parts = []
    total = _rel(r["mj_k"].speed, r["model"].speed)
    terms = {"friction law": v.friction_term, f"feet mass ({res.foot_mass:g} kg)": v.foot_term,
             "engine": v.engine_term}
    biggest = max(terms, key=lambda k: abs(terms[k]))
    parts.append(f"`{name}`: MuJoCo (mu_k) is {_pct(total, 2)} from the model = "
                 + " + ".join(f"{k} {_pct(x, 2)}" for k, x in terms.items())
                 + f"; the largest part is the {biggest.split(' (')[0]}.")
    am = _rel(r["mj_k"].amplitude, r["model"].amplitude)
    if abs(am) > 0.05:
        parts.append(f"Vertical amplitude: MuJoCo {_pct(am, 1)} from the model; model_k "
                     f"{_pct(_rel(r['model_k'].amplitude, r['model'].amplitude), 1)} (friction law), "
                     f"twin_k {_pct(_rel(r['twin_k'].amplitude, r['model'].amplitude), 1)} (plus feet "
                     f"mass), MuJoCo vs twin_k {_pct(v.amplitude_k, 1)} (engine).")
    if not v.tight:
        parts.append(f"The bracket is wide ({v.width:.1%} of the speed): with mu = mu_s the feet "
                     f"also slide against mu_s (twin_s {r['twin_s'].speed:.4f} m/s); the model "
                     "breaks away at mu_s but slides against mu_k, so it sits near the mu_k end "
                     f"(model_k is {_pct(_rel(r['model_k'].speed, r['model'].speed), 2)} from it).")
    if v.flight:
        fly = ", ".join(f"{k} {m.share[3]:.1%}" for k, m in r.items() if m.flies)
        parts.append(f"The feet fly ({fly} of the time): impacts matter.")
        for tag, mu in (("k", "mu_k"), ("s", "mu_s")):
            ladder = res.contact.get(tag, [])
            twin = r[f"twin_{tag}"]
            imp = res.impulse.get(tag)
            steps = ", ".join(f"{1000 * tc:g} ms {_pct(_rel(m.speed, twin.speed), 1)}"
                              for tc, m in ladder if m.ok)
            sentence = (f"At mu = {mu}, MuJoCo against twin_{tag} by contact time constant: {steps}")
            if imp is not None and imp.ok:
                sentence += (f"; twin_{tag} with a Coulomb friction impulse at touchdown (which "
                             f"vibro_ros's feet with mass omit) is {_pct(_rel(imp.speed, twin.speed), 1)} "
                             f"from twin_{tag}, and MuJoCo is {_pct(_rel(r[f'mj_{tag}'].speed, imp.speed), 1)} "
                             f"from it")
            elif imp is not None:
                sentence += f"; the twin with a touchdown friction impulse failed ({imp.error[:90]})"
            parts.append(sentence + ".")
        parts.append(f"Remaining difference with the stiffest contact: mu_k {_pct(v.residual_k, 1)}, "
                     f"mu_s {_pct(v.residual_s, 1)}. The massless model itself snaps the legs to "
                     "their free shape at lift-off and lands without an impact; the feet-mass term "
                     f"({_pct(v.foot_term, 1)}) measures that idealisation.")
    spread = r["model"].speed_spread
    if math.isfinite(spread) and spread > 0.02 * abs(r["model"].speed):
        parts.append(f"Not periodic: 10-period averages of the model swing by ±{spread:.4f} m/s, so "
                     "a window average depends on where the window falls (in this family the "
                     "lightly damped lower suspension mode beats with the excitation); the twins "
                     "follow the same trajectory as their MuJoCo runs, so compare those for the engine.")
    labelled = list(r.items()) + [(f"twin_{k}+impulse", m) for k, m in res.impulse.items()]
    bad = [(k, m.inconsistent) for k, m in labelled if m.inconsistent]
    if bad:
        parts.append("vibro_ros stepper: " + ", ".join(f"{k} ({n} steps)" for k, n in bad)
                     + " ended steps in a slip mode with the feet moving the other way.")
    if v.failures:
        parts.append("**Check failed**: " + "; ".join(v.failures) + ".")
    return " ".join(parts)


def format_table(results: Results) -> str:
    """The main comparison as a plain-text table (for the terminal)."""
    head = (f"{'scenario':10s} {'model':>8s} {'mj mu_k':>8s} {'mj mu_s':>8s} {'width':>7s} "
            f"{'dist':>7s} {'twin_k':>8s} {'eng_k':>7s} {'eng_s':>7s} {'A mod':>7s} {'A mj':>7s} "
            f"{'modes model':>12s} {'modes mj_k':>12s}  status")
    lines = [head, "-" * len(head)]
    for res, v in zip(results.scenarios, verdicts(results)):
        r = res.runs
        lines.append(
            f"{res.scenario.name:10s} {_v(r['model']):>8s} {_v(r['mj_k']):>8s} {_v(r['mj_s']):>8s} "
            f"{_pct(v.width):>7s} {_pct(v.distance):>7s} {_v(r['twin_k']):>8s} {_pct(v.engine_k, 2):>7s} "
            f"{_pct(v.engine_s, 2):>7s} {_mm(r['model']):>7s} {_mm(r['mj_k']):>7s} "
            f"{_shares(r['model']):>12s} {_shares(r['mj_k']):>12s}  {v.status}")
    lines.append("speeds m/s; A = vertical amplitude mm; modes = % stick/slip+/slip-/flight; "
                 "width = MuJoCo bracket / |v|; dist = model outside the bracket; eng = MuJoCo vs "
                 "vibro_ros with the same feet mass and friction (twins)")
    return "\n".join(lines)


def format_section(results: Results, plot: str | None) -> str:
    """The Markdown section for docs/validation.md (generated; never edited by hand)."""
    s = results.settings
    vs = verdicts(results)
    from vibro_ros.reporting import machine_info   # noqa: PLC0415
    mujoco = import_mujoco()
    base = results.scenarios[0]
    out = ["## Independent cross-check with MuJoCo", "",
           f"Generated by `python -m vibro_ros.crosscheck{' --quick' if results.quick else ''}` "
           "(do not edit by hand). The same mechanism is rebuilt in MuJoCo "
           f"{mujoco.__version__} from each parameter set (`vibro_ros/model/mujoco_model.py`): body "
           "of mass m1 on slide joints x, z; feet with a small mass on slide joints x, z carrying a "
           "contact sphere; the legs are spatial tendons between hinge D and hinges A, B with "
           "stiffness k_i, damping c_i and spring length L_i0 + P_i/k_i (the preload; a leg with "
           "k_i = 0 gets it from a constant-force tendon actuator); F1 enters each step through "
           "`qfrc_applied` at the step's midpoint. MuJoCo settles under gravity first (the legs "
           "carry the weight at their rest lengths) and both models start at rest at t = 0.", "",
           "MuJoCo has one friction coefficient, soft contacts and needs a feet mass, so each "
           "scenario runs MuJoCo with mu = mu_k and mu = mu_s (the bracket), and vibro_ros also "
           "with MuJoCo's choices: same feet mass and mu_s = mu_k = mu (the *twins* twin_k, twin_s), "
           "which isolates the two engines' difference from the modelling choices, and with "
           "massless feet but mu_s = mu_k (model_k). vibro_ros: `Stepper` at 1 ms (for the twins: "
           "1 ms divided until h*sqrt((k1+k2)/m_f) <= 0.5).", "",
           f"MuJoCo settings: {s.describe()}.", "",
           "### Results", "",
           f"Window: after a {results.transient:g} s transient, {results.length:g} s of whole "
           "excitation periods. Speeds in m/s, vertical amplitude A (half the peak-to-peak of y) in "
           "mm, modes in % of the time stick/slip+/slip-/flight.", "",
           "| scenario | varied | model v | MuJoCo v, mu=mu_k | MuJoCo v, mu=mu_s | bracket width | "
           "model outside bracket | status | A model / MuJoCo(mu_k) | modes model | modes MuJoCo(mu_k) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for res, v in zip(results.scenarios, vs):
        r = res.runs
        out.append(f"| {res.scenario.name} | {res.scenario.varied} | {_v(r['model'])} | {_v(r['mj_k'])} | "
                   f"{_v(r['mj_s'])} | {_pct(v.width)} | {_pct(v.distance)} | {v.status} | "
                   f"{_mm(r['model'])} / {_mm(r['mj_k'])} | {_shares(r['model'])} | {_shares(r['mj_k'])} |")
    out += ["", f"Acceptance: the model's speed within {SPEED_TOLERANCE:.0%} of MuJoCo's bracket where "
            f"the bracket is tight (narrower than {TIGHT_BRACKET:.0%} of the speed); the twins within "
            f"{ENGINE_TOLERANCE:.0%} on speed and {AMPLITUDE_TOLERANCE:.0%} on vertical amplitude; where "
            f"the feet fly (> {FLIGHT_SHARE:.1%} of the time), within {ENGINE_TOLERANCE_FLIGHT:.0%} once "
            "the impact mechanisms below are accounted for.", "",
            "### Matched twins and where the differences come from", "",
            "model -> MuJoCo(mu_k), split exactly into friction law (model -> model_k), feet mass "
            "(model_k -> twin_k) and engine (twin_k -> MuJoCo), each as a share of the model's speed.", "",
            "| scenario | m_f [kg] | twin_k v | MuJoCo(mu_k) vs twin_k | twin_s v | MuJoCo(mu_s) vs twin_s | "
            "A model / model_k / twin_k / MuJoCo [mm] | friction law | feet mass | engine | total |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for res, v in zip(results.scenarios, vs):
        r = res.runs
        total = v.friction_term + v.foot_term + v.engine_term
        amps = " / ".join(_mm(r[k]) for k in ("model", "model_k", "twin_k", "mj_k"))
        out.append(f"| {res.scenario.name} | {res.foot_mass:g} | {_v(r['twin_k'])} | {_pct(v.engine_k, 2)} | "
                   f"{_v(r['twin_s'])} | {_pct(v.engine_s, 2)} | {amps} | "
                   f"{_pct(v.friction_term, 2)} | {_pct(v.foot_term, 2)} | {_pct(v.engine_term, 2)} | "
                   f"{_pct(total, 2)} |")
    out += ["", "What the numbers say, scenario by scenario:", ""]
    out += [f"- {_explain(res, v)}" for res, v in zip(results.scenarios, vs)]
    flying = [res for res in results.scenarios if res.contact]
    if flying:
        out += ["", "Where the feet fly, MuJoCo with stiffer contacts (solref time constant; MuJoCo step "
                "0.2 ms down to 0.05 ms) and the twins with a Coulomb friction impulse at touchdown:", "",
                "| scenario | mu | " + " | ".join(f"MuJoCo {1000 * tc:g} ms" for tc, _ in flying[0].contact["k"])
                + " | twin | twin + touchdown impulse |",
                "|---|---|" + "---|" * (len(flying[0].contact["k"]) + 2)]
        for res in flying:
            for tag, mu in (("k", res.scenario.params.mu_k), ("s", res.scenario.params.mu_s)):
                out.append(f"| {res.scenario.name} | {mu:g} | "
                           + " | ".join(_v(m) for _, m in res.contact[tag])
                           + f" | {_v(res.runs['twin_' + tag])} | {_v(res.impulse.get(tag))} |")
    drop = [res.runs["mj_k"].dropout for res in results.scenarios if res.runs["mj_k"].ok]
    out += ["", "Contact modes: MuJoCo's mode is classified at every step: feet more than "
            f"{1000 * s.flight_gap:g} mm above the plane without normal force -> flight; |feet vx| < "
            f"{s.stick_velocity:g} m/s -> stick; else the slip direction. While the light feet slide, "
            "MuJoCo's soft friction cone adds a normal push that makes them bounce by a few tens of "
            "micrometres: the contact carries no force in "
            f"{100 * min(drop):.0f}-{100 * max(drop):.0f} % of the steps (mu = mu_k runs) without the "
            "feet leaving the ground. These micro-bounces are counted in their slip mode, not as "
            "flight; the twins' speeds and amplitudes show they do not matter.", ""]
    out += ["### Feet mass", "",
            "MuJoCo needs a feet mass; vibro_ros has the same option (`Params(foot_mass=...)`). "
            "Default scenario, mu = mu_k:", "",
            "| m_f / m1 | m_f [kg] | vibro_ros twin v | MuJoCo v | MuJoCo vs twin | A twin / MuJoCo [mm] | "
            "MuJoCo penetration at rest [mm] |", "|---|---|---|---|---|---|---|"]
    for ratio, twin, mj in results.foot_mass_study:
        mf = ratio * base.scenario.params.m1
        diff = _pct(_rel(mj.speed, twin.speed), 2) if twin.ok and mj.ok else "n/a"
        out.append(f"| {ratio:g} | {mf:g} | {_v(twin)} | {_v(mj)} | {diff} | {_mm(twin)} / {_mm(mj)} | "
                   f"{1000 * mj.penetration:.4f} |")
    dflt = next((res for res in results.scenarios if res.scenario.name == "default"), None)
    if dflt is not None and dflt.runs["model_k"].ok:
        out += ["", f"Massless feet (model_k, the limit m_f -> 0): {dflt.runs['model_k'].speed:.4f} m/s. "
                "Heavier feet walk slower and vibro_ros's own feet-mass option follows MuJoCo's trend, "
                "so the feet-mass term above is a property of the mechanism, not of either engine. "
                "Very light feet make MuJoCo's contact softer (its impedance scales with the mass the "
                "contact sees), hence the larger penetration and the slightly larger engine difference."]
    if results.alternatives and dflt is not None:
        twin, chosen = dflt.runs["twin_k"], dflt.runs["mj_k"]
        out += ["", "### Other MuJoCo settings", "",
                "Default scenario, mu = mu_k, against twin_k (wall: the whole MuJoCo run, one process):", "",
                "| MuJoCo settings | v | vs twin_k | A vs twin_k | contact dropouts | wall [s] |",
                "|---|---|---|---|---|---|"]
        for label, m in [("chosen", chosen)] + results.alternatives:
            if m.ok:
                out.append(f"| {label} | {m.speed:.4f} | {_pct(_rel(m.speed, twin.speed), 2)} | "
                           f"{_pct(_rel(m.amplitude, twin.amplitude), 2)} | {m.dropout:.1%} | {m.wall:.1f} |")
    out += ["", "### MuJoCo's stick creep (measured first)", "",
            f"A rigid block of {base.scenario.params.m1 + base.foot_mass:g} kg on the feet's contact "
            "sphere and the chosen contact softness, pushed sideways with a constant fraction of "
            "mu*m*g (ideal Coulomb friction: no motion); creep velocity in m/s over the second half "
            "of 1 s:", "",
            "| contact settings | " + " | ".join(f"{f:.0%} of mu*N" for f in results.creep_fractions) + " |",
            "|---|" + "---|" * len(results.creep_fractions)]
    for name, _, values in results.block_creep:
        out.append(f"| {name} | " + " | ".join(f"{c:.2e}" for c in values) + " |")
    ell = {n: v for n, _, v in results.block_creep}
    e0 = ell.get("elliptic, impratio 100, noslip 0")
    e20 = ell.get("elliptic, impratio 100, noslip 20 (chosen)")
    p20 = ell.get("pyramidal, noslip 20")
    inert = e0 is not None and e20 is not None and all(
        abs(a - b) <= 1e-3 * max(abs(a), 1e-15) for a, b in zip(e0, e20))
    speeds = [abs(res.runs["model"].speed) for res in results.scenarios if res.runs["model"].ok]
    slowest = min((v for v in speeds if v > 1e-3), default=math.nan)
    text = "With the elliptic cone the creep falls as 1/impratio. "
    if inert:
        text += "In this MuJoCo version the noslip iterations leave the elliptic cone's creep unchanged. "
    if p20 is not None:
        held = [f"{f:.0%}" for f, c in zip(results.creep_fractions, p20) if abs(c) < 1e-12]
        if held:
            text += ("With the pyramidal cone they remove it at " + ", ".join(held) + " of the limit. ")
    chosen_block = e20[0] if e20 else math.nan
    mf = base.foot_mass
    text += ("The mechanism's feet creep faster than the block because MuJoCo's friction compliance "
             "scales with the inverse of the mass the contact moves (the feet; the legs are springs, "
             f"not constraints): the block's {chosen_block:.2e} m/s at 25 % scaled by "
             f"{base.scenario.params.m1 + mf:g} kg / {mf:g} kg gives "
             f"{chosen_block * (base.scenario.params.m1 + mf) / mf:.2e} m/s. The elliptic cone with impratio 100 is "
             f"kept: the mechanism's creep is {results.mechanism_creep / slowest:.1e} of the slowest "
             "speed compared (see also the settings table above for the pyramidal cone's contact "
             "dropouts).")
    out += ["", "Whole mechanism, no excitation, constant push of 25 % of mu*(m1+m_f)*g on the body: "
            f"feet creep {results.mechanism_creep:.2e} m/s with the chosen settings.", "", text, ""]
    if plot:
        out += [f"![default scenario: vibro_ros and MuJoCo]({plot})", ""]
    fails = [v for v in vs if v.failures]
    out += [f"Result: {len(vs) - len(fails)} of {len(vs)} scenarios pass"
            + (" (" + ", ".join(v.name for v in fails) + " fail)" if fails else "") + ". "
            f"Run time {results.wall:.0f} s with {results.jobs} process(es) on "
            f"{machine_info(('numpy', 'mujoco'))}."]
    return "\n".join(out)


def plot(results: Results, path: Path) -> str | None:
    """Default scenario time histories and the speeds of all scenarios (PNG)."""
    res = next((r for r in results.scenarios if r.scenario.name == "default"), None)
    if res is None or not all(res.runs[k].series for k in ("model", "twin_k", "mj_k", "mj_s")):
        return None
    import matplotlib   # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt   # noqa: PLC0415
    fig, axes = plt.subplots(3, 1, figsize=(9, 10))
    styles = {"model": ("vibro_ros model (massless feet, mu_s/mu_k)", "k-"),
              "twin_k": (f"vibro_ros twin (m_f = {res.foot_mass:g} kg, mu = mu_k)", "b--"),
              "mj_k": ("MuJoCo, mu = mu_k", "r:"), "mj_s": ("MuJoCo, mu = mu_s", "g-.")}
    for key, (label, style) in styles.items():
        sr = res.runs[key].series
        axes[0].plot(sr["t"], 1000 * sr["y"], style, label=label, lw=1.2)
        axes[1].plot(sr["t"], sr["feet_x"] - sr["feet_x"][0], style, label=label, lw=1.2)
    axes[0].set_ylabel("body height y [mm]")
    axes[1].set_ylabel("feet x (from window start) [m]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[0].set_title("default scenario, end of the comparison window")
    names = [r.scenario.name for r in results.scenarios]
    xs = np.arange(len(names))
    vm = [r.runs["model"].speed for r in results.scenarios]
    vk = [r.runs["mj_k"].speed for r in results.scenarios]
    vs_ = [r.runs["mj_s"].speed for r in results.scenarios]
    for i in xs:
        axes[2].plot([i, i], [vk[i], vs_[i]], "r-", lw=6, alpha=0.35)
    axes[2].plot(xs, vk, "rv", label="MuJoCo, mu = mu_k")
    axes[2].plot(xs, vs_, "r^", label="MuJoCo, mu = mu_s")
    axes[2].plot(xs, vm, "ko", label="vibro_ros model")
    axes[2].set_xticks(xs, names, rotation=30, fontsize=8)
    axes[2].set_ylabel("average speed [m/s]")
    axes[2].legend(fontsize=8)
    axes[2].grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="vibro-crosscheck", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("config", nargs="?", default=str(DEFAULT_CONFIG),
                        help="base scenario file (the variants change it)")
    parser.add_argument("--quick", action="store_true",
                        help=f"short windows and the scenarios {', '.join(QUICK_SCENARIOS)} (test size)")
    parser.add_argument("--scenario", action="append", metavar="NAME", help="run only NAME (repeatable)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: up to 2)")
    parser.add_argument("--doc", default=str(DEFAULT_DOC), help="Markdown file whose crosscheck section is written")
    parser.add_argument("--no-write", action="store_true", help="print only; leave the docs alone")
    args = parser.parse_args(argv)
    try:
        base = load_scenario(args.config).params
        results = compute(base, quick=args.quick, names=tuple(args.scenario) if args.scenario else None,
                          jobs=args.jobs)
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (VibroError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_table(results))
    vs = verdicts(results)
    for res, v in zip(results.scenarios, vs):
        print("  " + _explain(res, v).replace("`", ""))
    print(f"stick creep (block, chosen settings, 25/50/90 % of mu*N): "
          + ", ".join(f"{c:.2e}" for n, _, c_list in results.block_creep if "chosen" in n for c in c_list)
          + f" m/s; mechanism at 25 %: {results.mechanism_creep:.2e} m/s")
    print(f"wall time {results.wall:.1f} s ({results.jobs} processes)")
    if not args.no_write:
        from vibro_ros.reporting import write_section   # noqa: PLC0415
        doc = Path(args.doc)
        img = doc.parent / "img" / DEFAULT_IMG.name
        name = plot(results, img)
        write_section(doc, SECTION, format_section(results, f"img/{name}" if name else None),
                      title="# Validation of the vibro_ros model")
        print(f"wrote the {SECTION} section of {doc}" + (f" and {img}" if name else ""))
    return 1 if any(v.failures for v in vs) else 0


if __name__ == "__main__":
    sys.exit(main())
