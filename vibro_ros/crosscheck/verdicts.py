"""The acceptance rules of the cross-check and the checks of each scenario (:func:`verdict`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.crosscheck.compute import Results, ScenarioResult

# Acceptance (docs/validation.md states them with the results).
SPEED_TOLERANCE = 0.05     # model within 5 % of MuJoCo's bracket ...
TIGHT_BRACKET = 0.10       # ... where the bracket is narrower than 10 % of the speed
ENGINE_TOLERANCE = 0.02    # matched twins (same physics choices): speeds within 2 %
ENGINE_TOLERANCE_FLIGHT = 0.05   # ... 5 % where the feet fly (impacts: plastic vs soft)
AMPLITUDE_TOLERANCE = 0.03  # matched twins: vertical amplitude within 3 % (no flight)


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


def rel(a: float, b: float) -> float:
    """a / b - 1 (inf where b is 0)."""
    return a / b - 1.0 if b != 0.0 else math.inf


def _flight_residual(res: ScenarioResult, tag: str) -> float:
    """MuJoCo at its stiffest contact against the twin or its Coulomb-touchdown variant,
    whichever is closer (the named mechanism that explains the difference)."""
    ladder = res.contact.get(tag, [])
    if not ladder or not ladder[-1][1].ok:
        return math.nan
    stiff = ladder[-1][1].speed
    twins = [m for m in (res.runs[f"twin_{tag}"], res.impulse.get(tag)) if m is not None and m.ok]
    return min((rel(stiff, m.speed) for m in twins), key=abs, default=math.nan)


def verdict(res: ScenarioResult) -> Verdict:
    """The checks of one scenario: the model against MuJoCo's bracket, the twins against each
    other (speed; amplitude where the feet do not fly; with the stiffest contact where they do)."""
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
    ek = rel(r["mj_k"].speed, r["twin_k"].speed)
    es = rel(r["mj_s"].speed, r["twin_s"].speed)
    ak = rel(r["mj_k"].amplitude, r["twin_k"].amplitude)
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
    """:func:`verdict` of every scenario, in order."""
    return [verdict(r) for r in results.scenarios]
