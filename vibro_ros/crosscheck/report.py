"""The cross-check's reports: the terminal table (:func:`format_table`), the generated
Markdown section of docs/validation.md (:func:`format_section`, with a sentence per scenario)
and the default scenario's plot (:func:`plot`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vibro_ros.crosscheck.compute import Results, ScenarioResult
from vibro_ros.crosscheck.mjcf import import_mujoco
from vibro_ros.crosscheck.runs import FLIGHT_SHARE, Metrics
from vibro_ros.crosscheck.verdicts import (AMPLITUDE_TOLERANCE, ENGINE_TOLERANCE,
                                           ENGINE_TOLERANCE_FLIGHT, SPEED_TOLERANCE,
                                           TIGHT_BRACKET, Verdict, rel, verdicts)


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


def explain(res: ScenarioResult, v: Verdict) -> str:
    """Generated sentences per scenario: what the numbers say."""
    r = res.runs
    name = res.scenario.name
    if not all(m.ok for m in r.values()):
        return f"`{name}`: **check failed**: " + "; ".join(v.failures) + "."
    parts = []
    total = rel(r["mj_k"].speed, r["model"].speed)
    terms = {"friction law": v.friction_term, f"feet mass ({res.foot_mass:g} kg)": v.foot_term,
             "engine": v.engine_term}
    biggest = max(terms, key=lambda k: abs(terms[k]))
    parts.append(f"`{name}`: MuJoCo (mu_k) is {_pct(total, 2)} from the model = "
                 + " + ".join(f"{k} {_pct(x, 2)}" for k, x in terms.items())
                 + f"; the largest part is the {biggest.split(' (')[0]}.")
    am = rel(r["mj_k"].amplitude, r["model"].amplitude)
    if abs(am) > 0.05:
        parts.append(f"Vertical amplitude: MuJoCo {_pct(am, 1)} from the model; model_k "
                     f"{_pct(rel(r['model_k'].amplitude, r['model'].amplitude), 1)} (friction law), "
                     f"twin_k {_pct(rel(r['twin_k'].amplitude, r['model'].amplitude), 1)} (plus feet "
                     f"mass), MuJoCo vs twin_k {_pct(v.amplitude_k, 1)} (engine).")
    if not v.tight:
        parts.append(f"The bracket is wide ({v.width:.1%} of the speed): with mu = mu_s the feet "
                     f"also slide against mu_s (twin_s {r['twin_s'].speed:.4f} m/s); the model "
                     "breaks away at mu_s but slides against mu_k, so it sits near the mu_k end "
                     f"(model_k is {_pct(rel(r['model_k'].speed, r['model'].speed), 2)} from it).")
    if v.flight:
        fly = ", ".join(f"{k} {m.share[3]:.1%}" for k, m in r.items() if m.flies)
        parts.append(f"The feet fly ({fly} of the time): impacts matter.")
        for tag, mu in (("k", "mu_k"), ("s", "mu_s")):
            ladder = res.contact.get(tag, [])
            twin = r[f"twin_{tag}"]
            imp = res.impulse.get(tag)
            steps = ", ".join(f"{1000 * tc:g} ms {_pct(rel(m.speed, twin.speed), 1)}"
                              for tc, m in ladder if m.ok)
            sentence = (f"At mu = {mu}, MuJoCo against twin_{tag} by contact time constant: {steps}")
            if imp is not None and imp.ok:
                sentence += (f"; twin_{tag} with a Coulomb friction impulse at touchdown (which "
                             f"vibro_ros's feet with mass omit) is {_pct(rel(imp.speed, twin.speed), 1)} "
                             f"from twin_{tag}, and MuJoCo is {_pct(rel(r[f'mj_{tag}'].speed, imp.speed), 1)} "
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
           f"{mujoco.__version__} from each parameter set (`vibro_ros/crosscheck/mjcf.py`): body "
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
    out += [f"- {explain(res, v)}" for res, v in zip(results.scenarios, vs)]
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
        diff = _pct(rel(mj.speed, twin.speed), 2) if twin.ok and mj.ok else "n/a"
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
                out.append(f"| {label} | {m.speed:.4f} | {_pct(rel(m.speed, twin.speed), 2)} | "
                           f"{_pct(rel(m.amplitude, twin.amplitude), 2)} | {m.dropout:.1%} | {m.wall:.1f} |")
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
