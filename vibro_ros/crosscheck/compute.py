"""Every comparison of the cross-check (:func:`compute`) and the records it returns: per
scenario the six runs (model, model_k, twin_k, twin_s, mj_k, mj_s), where impacts shape the
motion (flight, end stops, body on the floor) MuJoCo with stiffer contacts, the feet-mass
study, the stick creep and the alternative MuJoCo settings."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

from vibro_ros.crosscheck.mjcf import DEFAULT_SETTINGS, MujocoSettings, import_mujoco
from vibro_ros.crosscheck.runs import Metrics, run_specs
from vibro_ros.crosscheck.scenarios import (ALTERNATIVES, CONTACT_LADDER, CREEP_FRACTIONS,
                                            CREEP_VARIANTS, QUICK_SCENARIOS, CrossScenario,
                                            Window, regimes, scenarios, window_for)
from vibro_ros.model.params import Params


@dataclass
class ScenarioResult:
    """All runs of one scenario: ``runs`` (model, model_k, twin_k, twin_s, mj_k, mj_s) and,
    where impacts shape the motion, ``contact`` (MuJoCo runs per feet-contact time constant,
    per mu: (solref time constant [s], MuJoCo step [s], Metrics), the chosen settings first,
    the finest last)."""

    scenario: CrossScenario
    window: Window
    foot_mass: float
    runs: dict[str, Metrics]
    contact: dict[str, list[tuple[float, float, Metrics]]] = field(default_factory=dict)

    @property
    def flies(self) -> bool:
        return any(m.flies for m in self.runs.values())

    @property
    def impacts(self) -> bool:
        return any(m.impacts for m in self.runs.values())


@dataclass
class Results:
    """What :func:`compute` returns (figures SI; ``wall`` [s]; ``transient``, ``length``: the
    window rule [s])."""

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



def compute(base: Params, settings: MujocoSettings = DEFAULT_SETTINGS, *, quick: bool = False,
            names: tuple[str, ...] | None = None, jobs: int | None = None,
            foot_mass_ratios: tuple[float, ...] | None = None,
            device: Params | None = None, log=None) -> Results:
    """Run every comparison (in ``jobs`` processes) and return the figures: the scenarios
    varied from ``base`` and, with ``device`` (the device's parameters, feet with mass), the
    regimes provoked from it (:func:`~vibro_ros.crosscheck.scenarios.regimes`). ``log(line)``:
    a progress line per finished run."""
    start = time.perf_counter()
    import_mujoco()   # fail early with the install hint
    jobs = jobs or min(2, os.cpu_count() or 1)
    chosen = scenarios(base) + (regimes(device) if device is not None else [])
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
        win = window_for(p, transient, length, sc.command)
        mf = settings.foot_mass(p)
        keep = sc.name == "default"
        cmd = sc.command
        k_set, s_set = settings.replace(mu=p.mu_k), settings.replace(mu=p.mu_s)
        for spec in (("vibro", "model", p, win, keep, cmd),
                     ("vibro", "model_k", p.replace(mu_s=p.mu_k), win, False, cmd),
                     ("vibro", "twin_k", p.replace(foot_mass=mf, mu_s=p.mu_k), win, keep, cmd),
                     ("vibro", "twin_s", p.replace(foot_mass=mf, mu_k=p.mu_s), win, False, cmd),
                     ("mujoco", "mj_k", p, win, k_set, keep, cmd),
                     ("mujoco", "mj_s", p, win, s_set, keep, cmd)):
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
    block_mass = default.params.m1 + settings.foot_mass(default.params)
    for name, changes in CREEP_VARIANTS:
        specs.append(("block_creep", settings.replace(**changes), CREEP_FRACTIONS, block_mass,
                      default.params.mu_k, default.params.g))
        keys.append(("creep", name, settings.replace(**changes)))
    specs.append(("mechanism_creep", default.params, settings.replace(mu=default.params.mu_k), 0.25))
    keys.append(("mcreep",))
    if not quick:
        for label, changes in ALTERNATIVES:
            specs.append(("mujoco", label, default.params, dwin,
                          settings.replace(mu=default.params.mu_k, **changes)))
            keys.append(("alt", label))
    outputs = run_specs(specs, jobs, log)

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
    results = [ScenarioResult(sc, window_for(sc.params, transient, length, sc.command),
                              settings.foot_mass(sc.params), by_scenario[sc.name]) for sc in chosen]

    # Where impacts shape the motion, converge MuJoCo: its step, then its soft feet contact
    # (the model's touchdown is a plastic impact).
    specs, keys = [], []
    for res in results:
        if not res.impacts:
            continue
        p = res.scenario.params
        for tag, mu in (("k", p.mu_k), ("s", p.mu_s)):
            for tc, dt in CONTACT_LADDER:
                specs.append(("mujoco", f"mj_{tag}@{tc}", p, res.window,
                              settings.replace(mu=mu, solref=(tc, settings.solref[1]), timestep=dt),
                              False, res.scenario.command))
                keys.append((res, tag, tc, dt))
    for (res, tag, tc, dt), out in zip(keys, run_specs(specs, jobs, log)):   # the ladder
        res.contact.setdefault(tag, []).append((tc, dt, out))
    for res in results:
        for tag in res.contact:
            res.contact[tag].append((settings.solref[0], settings.timestep, res.runs[f"mj_{tag}"]))
            res.contact[tag].sort(key=lambda row: (-row[0], -row[1]))
    study = []
    if "default" in by_scenario:
        d = by_scenario["default"]
        study.append((settings.foot_mass_ratio, d["twin_k"], d["mj_k"]))
    for ratio in foot_mass_ratios:
        study.append((ratio, foot[ratio]["twin"], foot[ratio]["mj"]))
    study.sort(key=lambda row: row[0])
    return Results(settings, results, study, creep, CREEP_FRACTIONS, mcreep, quick,
                   time.perf_counter() - start, jobs, transient, length, alternatives)
