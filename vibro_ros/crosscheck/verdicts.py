"""The acceptance rules of the cross-check and the checks of each scenario (:func:`verdict`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from vibro_ros.crosscheck.compute import Results, ScenarioResult
from vibro_ros.crosscheck.runs import Metrics

# Acceptance (docs/validation.md states them with the results).
SPEED_TOLERANCE = 0.05     # model within 5 % of MuJoCo's bracket ...
TIGHT_BRACKET = 0.10       # ... where the bracket is narrower than 10 % of the speed
AMPLITUDE_AGREEMENT = 0.05  # "agrees" also needs the model's amplitude within 5 % of MuJoCo's
ENGINE_TOLERANCE = 0.02    # matched twins (same physics choices): speeds within 2 %
ENGINE_TOLERANCE_IMPACT = 0.05   # ... 5 % where impacts shape the motion (plastic vs soft)
AMPLITUDE_TOLERANCE = 0.03  # matched twins: vertical amplitude within 3 % (no impacts)
SHARE_TOLERANCE = 0.03     # matched twins: flight / stop / floor shares within 3 points (impacts)
NOISE_SIGMAS = 2.0         # ... or within this many statistical errors of the two runs (chaos)
SHARES = (("flight", lambda m: m.flight), ("stop", lambda m: m.stop_share),
          ("floor", lambda m: m.floor_share))
TERMS = ("friction law", "feet mass", "engine")


@dataclass(frozen=True)
class Verdict:
    """Checks of one scenario. Speed terms are shares of the model's speed, amplitude terms
    of the model's amplitude; the three terms of each add up to MuJoCo(mu_k) - model."""

    name: str
    bracket: tuple[float, float]
    width: float            # (hi - lo) / |v_model|
    distance: float         # distance of v_model from the bracket / |v_model| (0 inside)
    tight: bool
    amp_bracket: tuple[float, float]   # MuJoCo's amplitudes at mu_k and mu_s [m], sorted
    amp_distance: float     # model amplitude outside that bracket / model amplitude (0 inside)
    engine_k: float         # mj_k / twin_k - 1
    engine_s: float         # mj_s / twin_s - 1
    amplitude_k: float      # amplitude mj_k / twin_k - 1
    speed_terms: tuple[float, float, float]   # friction law, feet mass, engine
    amp_terms: tuple[float, float, float]
    impacts: bool
    shares: tuple[tuple[str, float, float], ...]   # (name, twin_k, mj_k) for flight/stop/floor
    residual_k: float       # impacts: stiffest-contact MuJoCo speed vs twin_k
    residual_s: float
    noise: tuple[float, float]   # impacts: NOISE_SIGMAS x the statistical error of twin_k vs mj_k
                                 # (speed, as a share of twin_k's; flight share, in points / 100)
    failures: tuple[str, ...]

    @property
    def speed_ok(self) -> bool:
        return self.distance <= SPEED_TOLERANCE

    @property
    def amplitude_ok(self) -> bool:
        return self.amp_distance <= AMPLITUDE_AGREEMENT

    @property
    def resolved(self) -> bool:
        """False where the runs' statistical error of the speed exceeds the speed tolerance:
        the window cannot tell a 5 % difference from run-to-run scatter (chaotic impacts)."""
        return not self.noise[0] > SPEED_TOLERANCE

    @property
    def status(self) -> str:
        """FAIL; agrees (speed and amplitude); not resolved (noise); or what differs and the
        term that explains it."""
        if self.failures:
            return "FAIL"
        if self.speed_ok and self.amplitude_ok:
            return "agrees" if self.tight else "agrees (wide bracket)"
        if not self.resolved:
            return f"not resolved (noise ±{self.noise[0]:.0%} on speed)"
        parts = []
        if not self.speed_ok:
            parts.append(f"speed differs ({largest(self.speed_terms)})")
        if not self.amplitude_ok:
            parts.append(f"amplitude differs ({largest(self.amp_terms)})")
        return "; ".join(parts)


def largest(terms: tuple[float, float, float]) -> str:
    """Name of the largest of (friction law, feet mass, engine) terms."""
    return TERMS[max(range(3), key=lambda i: abs(terms[i]) if math.isfinite(terms[i]) else -1.0)]


def rel(a: float, b: float) -> float:
    """a / b - 1 (inf where b is 0)."""
    return a / b - 1.0 if b != 0.0 else math.inf


def _outside(v: float, lo: float, hi: float) -> float:
    scale = max(abs(v), 1e-12)
    return 0.0 if lo <= v <= hi else min(abs(v - lo), abs(v - hi)) / scale


def _terms(r: dict[str, Metrics], get, scale: float) -> tuple[float, float, float]:
    model, model_k, twin_k, mj_k = (get(r[k]) for k in ("model", "model_k", "twin_k", "mj_k"))
    return ((model_k - model) / scale, (twin_k - model_k) / scale, (mj_k - twin_k) / scale)


def noise(a: Metrics, b: Metrics) -> tuple[float, float]:
    """NOISE_SIGMAS x the combined statistical error of two runs: of their speed difference
    (as a share of ``a``'s speed) and of their flight-share difference (nan if unknown)."""
    sv = math.hypot(a.speed_se, b.speed_se) / max(abs(a.speed), 1e-12)
    return NOISE_SIGMAS * sv, NOISE_SIGMAS * math.hypot(a.flight_se, b.flight_se)


def _within(diff: float, tolerance: float, noisy: float) -> bool:
    """|diff| within the tolerance or within the runs' noise (nan noise: the tolerance)."""
    return abs(diff) <= (max(tolerance, noisy) if math.isfinite(noisy) else tolerance)


def _stiffest(res: ScenarioResult, tag: str) -> Metrics | None:
    ladder = res.contact.get(tag, [])
    return ladder[-1][2] if ladder and ladder[-1][2].ok else None


def verdict(res: ScenarioResult) -> Verdict:
    """The checks of one scenario: the model against MuJoCo's bracket (speed and amplitude),
    the twins against each other (speed; amplitude without impacts; the time shares of
    flight, stops and floor where impacts shape the motion, also with the stiffest contact)."""
    r = res.runs
    nan = math.nan
    if not all(m.ok for m in r.values()):
        bad = [f"{k}: {m.error}" for k, m in r.items() if not m.ok]
        return Verdict(res.scenario.name, (nan, nan), nan, nan, False, (nan, nan), nan, nan, nan,
                       nan, (nan,) * 3, (nan,) * 3, False, (), nan, nan, (nan, nan),
                       tuple(f"run failed ({b})" for b in bad))
    v = r["model"].speed
    lo, hi = sorted((r["mj_k"].speed, r["mj_s"].speed))
    scale = max(abs(v), 1e-3)
    width = (hi - lo) / scale
    distance = 0.0 if lo <= v <= hi else min(abs(v - lo), abs(v - hi)) / scale
    tight = width <= TIGHT_BRACKET
    a_lo, a_hi = sorted((r["mj_k"].amplitude, r["mj_s"].amplitude))
    a_model = r["model"].amplitude
    impacts = res.impacts
    ek = rel(r["mj_k"].speed, r["twin_k"].speed)
    es = rel(r["mj_s"].speed, r["twin_s"].speed)
    ak = rel(r["mj_k"].amplitude, r["twin_k"].amplitude)
    stiff_k, stiff_s = _stiffest(res, "k"), _stiffest(res, "s")
    rk = rel(stiff_k.speed, r["twin_k"].speed) if impacts and stiff_k else nan
    rs = rel(stiff_s.speed, r["twin_s"].speed) if impacts and stiff_s else nan
    shares = tuple((name, get(r["twin_k"]), get(r["mj_k"])) for name, get in SHARES)
    noisy = noise(r["twin_k"], r["mj_k"]) if impacts else (nan, nan)
    failures = []
    for name, tag, e, resid in (("mu_k", "k", ek, rk), ("mu_s", "s", es, rs)):
        if not impacts and abs(e) > ENGINE_TOLERANCE:
            failures.append(f"twins at mu = {name} differ by {e:+.2%} (limit {ENGINE_TOLERANCE:.0%})")
        if not impacts:
            continue
        stiff = _stiffest(res, tag)
        n_chosen = noise(r[f"twin_{tag}"], r[f"mj_{tag}"])[0]
        n_stiff = noise(r[f"twin_{tag}"], stiff)[0] if stiff else nan
        if not _within(e, ENGINE_TOLERANCE_IMPACT, n_chosen) and \
                not _within(resid, ENGINE_TOLERANCE_IMPACT, n_stiff):
            failures.append(f"twins at mu = {name} differ by {e:+.2%}, {resid:+.2%} at the finest rung "
                            f"(limit {ENGINE_TOLERANCE_IMPACT:.0%}, or the runs' noise "
                            f"±{n_chosen:.1%}, ±{n_stiff:.1%})")
    if not impacts and abs(ak) > AMPLITUDE_TOLERANCE:
        failures.append(f"twins' vertical amplitude differs by {ak:+.2%} (limit {AMPLITUDE_TOLERANCE:.0%})")
    if impacts:
        for (name, get), (_, twin, mj) in zip(SHARES, shares):
            stiff = get(stiff_k) if stiff_k else nan
            flight = name == "flight"
            n_chosen = noisy[1] if flight else nan
            n_stiff = noise(r["twin_k"], stiff_k)[1] if flight and stiff_k else nan
            if not _within(mj - twin, SHARE_TOLERANCE, n_chosen) and \
                    not (math.isfinite(stiff) and _within(stiff - twin, SHARE_TOLERANCE, n_stiff)):
                failures.append(f"{name} share: twin_k {twin:.1%}, MuJoCo {mj:.1%}"
                                + (f" ({stiff:.1%} at the finest rung)" if stiff_k else "")
                                + f" (limit {100 * SHARE_TOLERANCE:.0f} points"
                                + (f" or the runs' noise ±{100 * n_chosen:.1f}" if flight else "") + ")")
    if tight and not _within(distance, SPEED_TOLERANCE, noisy[0]):
        failures.append(f"model speed {distance:.1%} outside a tight MuJoCo bracket")
    return Verdict(res.scenario.name, (lo, hi), width, distance, tight, (a_lo, a_hi),
                   _outside(a_model, a_lo, a_hi), ek, es, ak,
                   _terms(r, lambda m: m.speed, scale),
                   _terms(r, lambda m: m.amplitude, max(a_model, 1e-12)),
                   impacts, shares, rk, rs, noisy, tuple(failures))


def verdicts(results: Results) -> list[Verdict]:
    """:func:`verdict` of every scenario, in order."""
    return [verdict(r) for r in results.scenarios]
