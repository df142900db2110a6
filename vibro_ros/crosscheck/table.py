"""The cross-check's terminal output: the comparison table (:func:`format_table`) and a
sentence per scenario (:func:`explain`); the Markdown section of docs/validation.md and its
plot are written by the repository's ``python -m tools.crosscheck``."""

from __future__ import annotations

import math

from vibro_ros.crosscheck.compute import Results, ScenarioResult
from vibro_ros.crosscheck.runs import BLOCKS, Metrics
from vibro_ros.crosscheck.verdicts import (AMPLITUDE_AGREEMENT, NOISE_SIGMAS, SPEED_TOLERANCE,
                                           TERMS, Verdict, largest, rel, verdicts)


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
