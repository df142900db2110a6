"""The PNGs of docs/exploration.md, drawn with vibro_ros.sweep.plot into ``img/``."""

from __future__ import annotations

import math
from pathlib import Path

from tools.explore.findings import Findings
from vibro_ros.sweep import plot


def _hline(y: float, label: str):
    def draw(ax):
        ax.axhline(y, color="k", ls=":", lw=0.9)
        ax.text(ax.get_xlim()[0], y, f" {label}", va="bottom", fontsize=8)
    return draw


def figures(base, maps, f: Findings, img: Path) -> dict[str, str]:
    """Draw the four maps into ``img``; name -> path relative to ``img``'s parent (the
    report's folder)."""
    img.mkdir(parents=True, exist_ok=True)
    m = f.modes
    ex = base.excitation
    amplitudes = (f"{ex.x.amplitude:g} N / {ex.y.amplitude:g} N"
                  + (", in phase" if ex.x.phase == ex.y.phase else ""))
    angle = math.atan2(ex.y.amplitude, ex.x.amplitude)
    out = {}
    path = img / "explore_resonance.png"
    plot(maps["resonance"], str(path), marks={"ω1": m.w1, "ω2": m.w2, "base": m.w0},
         title=f"Speed, vertical amplitude and flight vs excitation frequency ({amplitudes}); "
               f"dashed: natural frequencies ω1, ω2 and the base {m.w0:g} rad/s")
    out["resonance"] = path
    path = img / "explore_phase.png"
    plot(maps["phase"], str(path), overlay=_hline(m.w2, "ω2"),
         title=f"Phase shift of F1y against F1x vs frequency ({amplitudes}); black line: mean "
               "speed 0, white dashed: detachment boundary, dotted: ω2")
    out["phase"] = path

    def weight_and_base(ax):
        ax.axvline(f.force.weight, color="k", ls=":", lw=0.9)
        ax.text(f.force.weight, ax.get_ylim()[1], " m1·g", va="top", fontsize=8)
        _hline(angle, f"base ({math.degrees(angle):.0f}°)")(ax)
    path = img / "explore_force.png"
    plot(maps["force"], str(path), overlay=weight_and_base,
         title=f"Force amplitude and direction of (F1x, F1y) (in phase, {m.w0:g} rad/s); "
               "angle 0 = horizontal, π/2 = vertical, > π/2 = F1x against F1y")
    out["force"] = path
    k1s, w2 = f.stiffness.curve

    def curve(ax):
        ax.plot(w2, k1s, "k--", lw=1.2)
        ax.set_yscale("log")
        ax.text(w2[-1], k1s[-1], " ω2(k1)", fontsize=8, va="top")
    path = img / "explore_k1.png"
    plot(maps["k1"], str(path), overlay=curve,
         title=f"Leg-1 stiffness k1 vs frequency ({amplitudes}); dashed: the natural frequency ω2(k1)")
    out["k1"] = path
    return {k: str(Path(v).relative_to(img.parent)) for k, v in out.items()}
