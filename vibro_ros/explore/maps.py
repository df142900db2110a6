"""The runs behind docs/exploration.md: four speed maps and one optimisation, and the counting
of the lanes that stopped by the kind of reason."""

from __future__ import annotations

import math
import sys

from vibro_ros.sweep import Progress, parse_axis, sweep

REVERSE = -1e-3      # [m/s] mean speed below this counts as walking backward
STILL = 1e-3         # [m/s] |mean speed| below this counts as standing still

# name -> (axes, (duration, transient) [s]); quick mode coarsens each axis 4x, shorter runs.
MAPS = {
    "resonance": (["omega=4:120:117"], (6.0, 2.0), (3.0, 1.0)),
    "phase": (["omega=4:60:29", "phase_shift=-pi:pi:37"], (4.0, 1.5), (2.5, 1.0)),
    "force": (["force_angle=0:pi:37", "force=20:400:20"], (4.0, 1.5), (2.5, 1.0)),
    "k1": (["k1=2e3:6e4:21:log", "omega=10:70:31"], (4.0, 1.5), (2.5, 1.0)),
}

CATEGORIES = ("no stable rest state (load-time check)", "the suspension bottomed out",
              "massless feet land with the legs pulling them up (no consistent contact)",
              "massless feet cannot lift off cleanly (they would hang below the ground)",
              "indeterminate slip of massless feet (Painleve)", "chattering (too many switches "
              "in one period)", "invalid parameter combination", "other")
MASSLESS = CATEGORIES[2:6]  # the limits of the massless-feet idealization


def axis_spec(spec: str, quick: bool) -> str:
    """``spec`` as given, or coarsened 4x in quick mode."""
    if quick and spec.count(":") >= 2:
        name, rhs = spec.split("=")
        a, b, n, *log = rhs.split(":")
        spec = f"{name}={a}:{b}:{max(3, int(n) // 4)}" + "".join(":" + x for x in log)
    return spec


def run_maps(base, quick: bool, progress: bool) -> dict:
    """The sweeps of the report: name -> SweepResult (its ``spec``: the axes as run)."""
    out = {}
    for name, (axes, full, short) in MAPS.items():
        duration, transient = short if quick else full
        specs = [axis_spec(a, quick) for a in axes]
        bar = Progress(f"explore {name}", enabled=progress)
        out[name] = sweep(base, [parse_axis(s) for s in specs], duration, transient, progress=bar)
    return out


def specs(quick: bool) -> dict[str, str]:
    """The ``-p`` options of each map as run (for the report)."""
    return {name: " ".join(f"-p {axis_spec(a, quick)}" for a in axes)
            for name, (axes, _, _) in MAPS.items()}


def run_optimum(base, quick: bool, progress: bool) -> dict:
    """The fastest excitation under the paper's force budget, feet on the ground."""
    from vibro_ros.optimize import Bound, optimize
    budget = math.hypot(base.excitation.x.amplitude, base.excitation.y.amplitude)
    bounds = [Bound("omega", 15.0, 60.0), Bound("phase_shift", -math.pi, math.pi),
              Bound("force", 20.0, 300.0), Bound("force_angle", 0.0, math.pi / 2)]
    duration, transient = (2.5, 1.0) if quick else (4.0, 1.5)
    popsize, maxiter = (3, 2) if quick else (8, 15)
    log = (lambda line: print(f"explore optimum: {line}", file=sys.stderr)) if progress else None
    opt = optimize(base, bounds, duration=duration, transient=transient, budget=budget * 1.0001,
                   no_detach=True, popsize=popsize, maxiter=maxiter, seed=0, log=log)
    return {"opt": opt, "bounds": bounds, "budget": budget, "duration": duration,
            "transient": transient, "popsize": popsize, "maxiter": maxiter}


def category(status: str) -> str:
    """The kind of reason a lane stopped (for counting)."""
    for key, cat in (("no stable rest state", 0), ("bottomed out", 1), ("pulling the feet up", 2),
                     ("would hang", 3), ("Painleve", 4), ("chattering", 5),
                     ("invalid parameters", 6)):
        if key in status:
            return CATEGORIES[cat]
    return CATEGORIES[-1]


def reasons(result) -> dict[str, int]:
    """Invalid lanes of a sweep counted by kind."""
    out: dict[str, int] = {}
    for st, ok in zip(result["status"], result["valid"]):
        if not ok:
            out[category(st)] = out.get(category(st), 0) + 1
    return out


def massless_stops(counts: dict[str, int]) -> int:
    """How many of the counted stops are limits of the massless-feet idealization."""
    return sum(n for k, n in counts.items() if k in MASSLESS)


def counts_text(d: dict[str, int]) -> str:
    return "; ".join(f"{n} × {k}" for k, n in sorted(d.items(), key=lambda kv: -kv[1])) or "none"
