"""The cross-check's reports: the terminal table (:func:`format_table`), the generated
Markdown section of docs/validation.md (:func:`format_section`, with a sentence per scenario)
and the default scenario's plot (:func:`plot`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vibro_ros.crosscheck.compute import Results, ScenarioResult
from vibro_ros.crosscheck.mjcf import import_mujoco
from vibro_ros.crosscheck.runs import BLOCKS, FLIGHT_SHARE, Metrics
from vibro_ros.crosscheck.scenarios import REGIME_NAMES
from vibro_ros.crosscheck.verdicts import (AMPLITUDE_AGREEMENT, AMPLITUDE_TOLERANCE,
                                           ENGINE_TOLERANCE, ENGINE_TOLERANCE_IMPACT, NOISE_SIGMAS,
                                           SHARE_TOLERANCE, SPEED_TOLERANCE, TERMS, TIGHT_BRACKET,
                                           Verdict, largest, rel, verdicts)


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


def _rung(tc: float, dt: float) -> str:
    """A rung of MuJoCo's convergence ladder in words: contact time constant / step."""
    return f"{1000 * tc:g} / {1000 * dt:g} ms"


def _terms_text(terms) -> str:
    return " + ".join(f"{k} {_pct(x, 2)}" for k, x in zip(TERMS, terms))


def _where_in_bracket(v: float, at_k: float, at_s: float) -> str:
    """Where ``v`` lies between the mu_k and mu_s ends of a bracket (computed, in words)."""
    if at_s == at_k:
        return "at both ends (the bracket has no width)"
    f = (v - at_k) / (at_s - at_k)
    if 0.0 <= f <= 1.0:
        nearer = "mu_k" if f < 0.5 else "mu_s" if f > 0.5 else "neither"
        return f"{f:.0%} of the way from the mu_k end to the mu_s end (nearer the {nearer} end)"
    return f"outside it, beyond the {'mu_k' if f < 0.0 else 'mu_s'} end"


def explain(res: ScenarioResult, v: Verdict) -> str:
    """Generated sentences per scenario: what the numbers say (each one computed)."""
    r = res.runs
    name = res.scenario.name
    if not all(m.ok for m in r.values()):
        return f"`{name}`: **check failed**: " + "; ".join(v.failures) + "."
    parts = []
    total = rel(r["mj_k"].speed, r["model"].speed)
    parts.append(f"`{name}`: speed: MuJoCo (mu_k) is {_pct(total, 2)} from the model = "
                 f"{_terms_text(v.speed_terms)}; the largest part is the {largest(v.speed_terms)}; "
                 + ("the model is inside MuJoCo's bracket." if v.distance == 0.0 else
                    f"the model is {v.distance:.1%} outside MuJoCo's bracket "
                    f"({'within' if v.speed_ok else 'beyond'} the {SPEED_TOLERANCE:.0%} tolerance)."))
    a_lo, a_hi = v.amp_bracket
    parts.append(f"Amplitude: model {_mm(r['model'])} mm, MuJoCo {1000 * a_lo:.2f}..{1000 * a_hi:.2f} mm "
                 + ("(inside" if v.amp_distance == 0.0 else f"({v.amp_distance:.1%} outside")
                 + f"; {'within' if v.amplitude_ok else 'beyond'} {AMPLITUDE_AGREEMENT:.0%}); MuJoCo (mu_k) "
                 f"- model = {_terms_text(v.amp_terms)}, the largest part the {largest(v.amp_terms)}.")
    if not v.tight:
        parts.append(f"The speed bracket is wide ({v.width:.1%} of the speed); the model sits "
                     + _where_in_bracket(r["model"].speed, r["mj_k"].speed, r["mj_s"].speed) + ".")
    if v.impacts:
        shares = ", ".join(f"{n} {twin:.1%} / {mj:.1%}" for n, twin, mj in v.shares)
        parts.append(f"Time shares twin_k / MuJoCo (mu_k): {shares}.")
        if math.isfinite(v.noise[0]):
            parts.append(f"Statistical error of twin_k against MuJoCo (mu_k), {NOISE_SIGMAS:g} sigma from "
                         f"{BLOCKS} blocks of the window: speed ±{v.noise[0]:.1%}, flight share "
                         f"±{100 * v.noise[1]:.1f} points.")
        for tag, mu in (("k", "mu_k"), ("s", "mu_s")):
            ladder = res.contact.get(tag, [])
            twin = r[f"twin_{tag}"]
            steps = ", ".join(f"{_rung(tc, dt)} {_pct(rel(m.speed, twin.speed), 1)}"
                              for tc, dt, m in ladder if m.ok)
            if steps:
                parts.append(f"At mu = {mu}, MuJoCo's speed against twin_{tag} by contact time "
                             f"constant / step: {steps}.")
        ladder = [(tc, dt, m) for tc, dt, m in res.contact.get("k", []) if m.ok]
        if ladder:
            parts.append(f"Flight share at mu_k, twin_k {r['twin_k'].flight:.1%}, MuJoCo by contact time "
                         "constant / step: " + ", ".join(f"{_rung(tc, dt)} {m.flight:.1%}"
                                                         for tc, dt, m in ladder) + ".")
    spread = r["model"].speed_spread
    if math.isfinite(spread) and spread > 0.02 * abs(r["model"].speed):
        parts.append(f"Not periodic: 10-period averages of the model's speed range over "
                     f"±{spread:.4f} m/s, so a window average depends on where the window falls.")
    bad = [(k, m.inconsistent) for k, m in r.items() if m.inconsistent]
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
           f"Generated by `python -m vibro_ros.crosscheck --write{' --quick' if results.quick else ''}` "
           "(do not edit by hand). The same mechanism is rebuilt in MuJoCo "
           f"{mujoco.__version__} from each parameter set (`vibro_ros/crosscheck/mjcf.py`): body "
           "of mass m1 on slide joints x, z; feet with a small mass on slide joints x, z carrying a "
           "contact sphere; the legs are spatial tendons between hinge D and hinges A, B with "
           "stiffness k_i, damping c_i and spring length L_i0 + P_i/k_i (the preload; a leg with "
           "k_i = 0 gets it from a constant-force tendon actuator); each leg's end stops are two "
           "tendon actuators whose force k*(L_stop - L) - c*dL/dt, clamped to push only, is switched on "
           "while the leg is past its stop; the floor under the body is the model's contact law built "
           "from MuJoCo parts: an actuator on the body's vertical joint with force ground_stiffness*depth "
           "+ ground_damping*rate (never pulling) once the body is body_clearance below rest, and a dry "
           "friction constraint on its horizontal joint bounded by mu times that force (MuJoCo's own "
           "contact cannot carry that law: its normal force also cancels the other forces on the body, "
           "and its friction relaxes the sliding speed at the rate ground_damping/m1, too slowly to "
           "stop a body that slides onto the floor); stops and floor are switched from the state at the "
           "start of each MuJoCo step, as MuJoCo tests its contacts; F1 enters each step through "
           "`qfrc_applied` at the step's midpoint. MuJoCo settles under gravity first (the legs "
           "carry the weight at their rest lengths) and both models start at rest at t = 0.", "",
           "MuJoCo has one friction coefficient, soft contacts and needs a feet mass, so each "
           "scenario runs MuJoCo with mu = mu_k and mu = mu_s (the bracket), and vibro_ros also "
           "with MuJoCo's choices: same feet mass and mu_s = mu_k = mu (the *twins* twin_k, twin_s), "
           "which isolates the two engines' difference from the modelling choices, and with "
           "the scenario's own feet but mu_s = mu_k (model_k). vibro_ros: `Stepper` at 1 ms (for "
           "the twins: 1 ms divided until h*sqrt((k1+k2)/m_f) <= 0.5). External commands (the "
           "landing scenario's jumps) are held over each 1 ms from its start in both engines.", "",
           f"MuJoCo settings: {s.describe()}.", ""]
    device = [res for res in results.scenarios if res.scenario.name in REGIME_NAMES]
    if device:
        out += [f"The regimes {', '.join(res.scenario.name for res in device)} start from the device's "
                f"parameters (`--device`, feet of {device[0].scenario.params.foot_mass:g} kg, end stops "
                f"at {device[0].scenario.params.stop_min_ratio:g}..{device[0].scenario.params.stop_max_ratio:g} "
                "x rest length unless varied, floor "
                f"{1000 * device[0].scenario.params.body_clearance:g} mm below the body unless varied): "
                "there the model and MuJoCo have the same feet mass, so the feet-mass term is 0.", ""]
    out += [
           "### Results", "",
           f"Window: after a {results.transient:g} s transient, {results.length:g} s of whole "
           "excitation periods. Speeds in m/s, vertical amplitude A (half the peak-to-peak of y) in "
           "mm, modes in % of the time stick/slip+/slip-/flight.", "",
           "| scenario | varied | model v | MuJoCo v, mu=mu_k | MuJoCo v, mu=mu_s | bracket width | "
           "model outside bracket | A model / MuJoCo(mu_k) | A outside MuJoCo's | status | modes model | "
           "modes MuJoCo(mu_k) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for res, v in zip(results.scenarios, vs):
        r = res.runs
        out.append(f"| {res.scenario.name} | {res.scenario.varied} | {_v(r['model'])} | {_v(r['mj_k'])} | "
                   f"{_v(r['mj_s'])} | {_pct(v.width)} | {_pct(v.distance)} | "
                   f"{_mm(r['model'])} / {_mm(r['mj_k'])} | {_pct(v.amp_distance)} | {v.status} | "
                   f"{_shares(r['model'])} | {_shares(r['mj_k'])} |")
    out += ["", f"Status: *agrees* when the model's speed is within {SPEED_TOLERANCE:.0%} of MuJoCo's "
            f"bracket and its vertical amplitude within {AMPLITUDE_AGREEMENT:.0%} of MuJoCo's amplitudes "
            "at mu_k and mu_s (*wide bracket* when the speed bracket is wider than "
            f"{TIGHT_BRACKET:.0%}); otherwise it names what differs and the largest of the three terms "
            "below; *not resolved* where impacts make the motion so irregular that the two runs' "
            f"statistical error of the speed ({NOISE_SIGMAS:g} sigma) exceeds {SPEED_TOLERANCE:.0%}. "
            "Acceptance (FAIL otherwise): the model's speed within the tolerance (or the noise) where the "
            f"bracket is tight; the twins within {ENGINE_TOLERANCE:.0%} on speed and "
            f"{AMPLITUDE_TOLERANCE:.0%} on vertical amplitude; where impacts shape the motion (flight, "
            f"a leg on its stops or the body on the floor for more than {FLIGHT_SHARE:.1%} of the time), "
            f"speeds within {ENGINE_TOLERANCE_IMPACT:.0%} and the time shares of flight, stops and floor "
            f"within {100 * SHARE_TOLERANCE:.0f} points, with the chosen settings or at the finest rung of "
            f"MuJoCo's convergence ladder (below), or within {NOISE_SIGMAS:g} statistical errors of the two "
            f"runs (from {BLOCKS} blocks of the window: a chaotic motion's average moves from run to run). "
            "Flight is the same test in both engines: the feet more "
            f"than {1000 * s.flight_gap:g} mm above the ground.", "",
            "### Matched twins and where the differences come from", "",
            "model -> MuJoCo(mu_k), split exactly into friction law (model -> model_k), feet mass "
            "(model_k -> twin_k) and engine (twin_k -> MuJoCo), each as a share of the model's speed "
            "(and, in the sentences below, of its amplitude).", "",
            "| scenario | m_f [kg] | twin_k v | MuJoCo(mu_k) vs twin_k | twin_s v | MuJoCo(mu_s) vs twin_s | "
            "A model / model_k / twin_k / MuJoCo [mm] | friction law | feet mass | engine | total |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for res, v in zip(results.scenarios, vs):
        r = res.runs
        total = sum(v.speed_terms)
        amps = " / ".join(_mm(r[k]) for k in ("model", "model_k", "twin_k", "mj_k"))
        out.append(f"| {res.scenario.name} | {res.foot_mass:g} | {_v(r['twin_k'])} | {_pct(v.engine_k, 2)} | "
                   f"{_v(r['twin_s'])} | {_pct(v.engine_s, 2)} | {amps} | "
                   + " | ".join(_pct(x, 2) for x in v.speed_terms) + " | "
                   f"{_pct(total, 2)} |")
    out += ["", "What the numbers say, scenario by scenario:", ""]
    out += [f"- {explain(res, v)}" for res, v in zip(results.scenarios, vs)]
    flying = [res for res in results.scenarios if res.contact]
    if flying:
        out += _impact_tables(flying)
    drop = [res.runs["mj_k"].dropout for res in results.scenarios if res.runs["mj_k"].ok]
    calm = [abs(v.engine_k) for res, v in zip(results.scenarios, vs) if not res.impacts
            and math.isfinite(v.engine_k)]
    out += ["", "Contact modes: MuJoCo's mode is classified at every step: feet more than "
            f"{1000 * s.flight_gap:g} mm above the plane without normal force -> flight; |feet vx| < "
            f"{s.stick_velocity:g} m/s -> stick; else the slip direction. MuJoCo's feet contact carries "
            f"no force in {100 * min(drop, default=0):.0f}-{100 * max(drop, default=0):.0f} % of the "
            f"steps (mu = mu_k runs) with the feet within {1000 * s.flight_gap:g} mm of the plane; these "
            "steps count in their slip or stick mode, not as flight."
            + (f" In the scenarios without impacts the twins' speeds differ by at most {max(calm):.2%}."
               if calm else ""), ""]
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
    study = [(ratio, twin, mj) for ratio, twin, mj in results.foot_mass_study if twin.ok and mj.ok]
    if len(study) >= 2:
        (r0, t0, m0), (r1, t1, m1) = study[0], study[-1]
        same = (t1.speed - t0.speed) * (m1.speed - m0.speed) > 0.0
        out += ["", f"From m_f/m1 = {r0:g} to {r1:g} the twin's speed goes from {t0.speed:.4f} to "
                f"{t1.speed:.4f} m/s and MuJoCo's from {m0.speed:.4f} to {m1.speed:.4f} m/s "
                f"({'the same direction' if same else 'opposite directions'}); MuJoCo's penetration at "
                f"rest goes from {1000 * m0.penetration:.4f} to {1000 * m1.penetration:.4f} mm and its "
                f"difference from the twin from {_pct(rel(m0.speed, t0.speed), 2)} to "
                f"{_pct(rel(m1.speed, t1.speed), 2)}."]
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
    text = _creep_text(results, base)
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


def _impact_tables(flying: list[ScenarioResult]) -> list[str]:
    """Where impacts shape the motion: MuJoCo's speed with stiffer feet contacts, and the time
    shares of flight, stops and floor in each run."""
    ladder = [(tc, dt) for tc, dt, _ in flying[0].contact["k"]]
    head = " | ".join(f"MuJoCo {_rung(tc, dt)}" for tc, dt in ladder)
    out = ["", "Where impacts shape the motion, MuJoCo's convergence ladder (contact time constant / "
           "MuJoCo step; the chosen settings first): its step refined at the chosen contact, then a "
           "stiffer contact at a step as fine relative to it, against the twin. Speeds [m/s]:", "",
           f"| scenario | mu | {head} | twin |", "|---|---|" + "---|" * (len(ladder) + 1)]
    for res in flying:
        for tag, mu in (("k", res.scenario.params.mu_k), ("s", res.scenario.params.mu_s)):
            out.append(f"| {res.scenario.name} | {mu:g} | " + " | ".join(_v(m) for _, _, m in res.contact[tag])
                       + f" | {_v(res.runs['twin_' + tag])} |")

    def shares(m: Metrics | None) -> str:
        if m is None or not m.ok:
            return "n/a"
        return " / ".join(f"{100 * x:.1f}" for x in (m.flight, m.stop_share, m.floor_share))

    out += ["", "Time shares at mu = mu_k (flight / leg on a stop / body on the floor, % of the window):", "",
            f"| scenario | model | twin_k | {head} |", "|---|---|---|" + "---|" * len(ladder)]
    for res in flying:
        r = res.runs
        out.append(f"| {res.scenario.name} | {shares(r['model'])} | {shares(r['twin_k'])} | "
                   + " | ".join(shares(m) for _, _, m in res.contact["k"]) + " |")
    moved = [(res.scenario.name, res.contact["k"][0][2], res.contact["k"][-1][2], res.runs["twin_k"])
             for res in flying if res.runs["twin_k"].flies]
    moved = [(n, a, b, t) for n, a, b, t in moved if a.ok and b.ok and t.ok]
    if moved:
        first, last = ladder[0], ladder[-1]
        out += ["", f"Flight share, MuJoCo at {_rung(*first)} -> {_rung(*last)} against the twin: "
                + "; ".join(f"{n} {a.flight:.1%} -> {b.flight:.1%} (twin {t.flight:.1%}, "
                            f"{'closer' if abs(b.flight - t.flight) < abs(a.flight - t.flight) else 'not closer'})"
                            for n, a, b, t in moved) + "."]
    return out


def _creep_text(results: Results, base: ScenarioResult) -> str:
    """The sentences on MuJoCo's stick creep, computed from the block and mechanism runs."""
    ell = {n: v for n, _, v in results.block_creep}
    by_ratio = [(ratio, ell.get(f"elliptic, impratio {ratio:g}, noslip 0")) for ratio in (1, 10, 100)]
    by_ratio = [(ratio, c[0]) for ratio, c in by_ratio if c is not None and c[0] > 0.0]
    e0 = ell.get("elliptic, impratio 100, noslip 0")
    e20 = ell.get("elliptic, impratio 100, noslip 20 (chosen)")
    p20 = ell.get("pyramidal, noslip 20")
    text = ""
    if len(by_ratio) >= 2:
        (ra, ca), (rb, cb) = by_ratio[0], by_ratio[-1]
        text += (f"With the elliptic cone, from impratio {ra:g} to {rb:g} the block's creep at 25 % "
                 f"falls by a factor {ca / cb:.3g}. ")
    if e0 is not None and e20 is not None and all(
            abs(a - b) <= 1e-3 * max(abs(a), 1e-15) for a, b in zip(e0, e20)):
        text += "In this MuJoCo version the noslip iterations leave the elliptic cone's creep unchanged. "
    if p20 is not None:
        held = [f"{f:.0%}" for f, c in zip(results.creep_fractions, p20) if abs(c) < 1e-12]
        if held:
            text += "With the pyramidal cone they remove it at " + ", ".join(held) + " of the limit. "
    speeds = [abs(res.runs["model"].speed) for res in results.scenarios if res.runs["model"].ok]
    slowest = min((v for v in speeds if v > 1e-3), default=math.nan)
    chosen_block = e20[0] if e20 else math.nan
    m1, mf = base.scenario.params.m1, base.foot_mass
    text += (f"The block's {chosen_block:.2e} m/s at 25 % scaled by {m1 + mf:g} kg / {mf:g} kg (if "
             "MuJoCo's friction compliance scales with the inverse of the mass the contact moves: the "
             f"feet) gives {chosen_block * (m1 + mf) / mf:.2e} m/s, against the mechanism's measured "
             f"{results.mechanism_creep:.2e} m/s. With the chosen settings the mechanism's creep is "
             f"{results.mechanism_creep / slowest:.1e} of the slowest speed compared.")
    return text
