"""Why the rotor program's 0.05 m/s step is hard: the device's fold, measured on the Stepper.

Writes the ``rotor_fold`` section of docs/speed_control.md (``--no-write``: print only)::

    python -m tools.control.fold

For config/unbalanced.yaml and the bench's cases (the map's friction, friction -20 % and
+20 %, the +5 deg incline), per target of the rotor program:

- the rotor speed whose steady walking speed is the target, and the rotor speeds of the
  ±10 % band's edges (bisection on the steady speed, all together: the rotor map's lanes, from
  rest at a fixed command, the mean speed over whole periods after ``SETTLE_IN`` s of
  ``SETTLE_IN`` + ``STEADY``, so that the build-up near the knee is over);
- the relative force correction a loop must hold there against the map's friction:
  (w / w_map)^2 - 1 (what the loop's integral learns, and carries to the next target);
- the program run by ``SpeedLoop`` (``run_schedule``, on the body, judged ±10 % within 5 s)
  twice: without feedback (kp = ki = 0) on a map of the exact rotor speeds, so that each step
  gets its exact rotor speed, applied as the loop applies every change; and as shipped, on
  the node's default map with the twin (the closed loop, as the tests run it).

No ROS; the Stepper at 1 ms, deterministic. About ten seconds.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]

from vibro_ros.config import load_scenario
from vibro_ros.control import Gait, Planner, SpeedLoop, SpeedMap, judge, program, run_schedule
from vibro_ros.control.schedule import ROTOR_HOLD, ROTOR_PROGRAM_SPEEDS, SETTLE_OFF, TOLERANCE
from vibro_ros.control.twin import SETTLE_IN, STEADY, rotor_speeds_for
from vibro_ros.model.ground import Ground
from vibro_ros.model.params import Params
from tools.reporting import write_section

SCENARIO = REPO / "config" / "unbalanced.yaml"
DOC = REPO / "docs" / "speed_control.md"
TARGETS = tuple(v for v in ROTOR_PROGRAM_SPEEDS if v > 0.0)
PERIOD = 1e-3


MAP = "map's friction"


def cases(params: Params) -> dict[str, Params]:
    def friction(k: float) -> Params:
        return params.replace(mu_s=params.mu_s * k, mu_k=params.mu_k * k)
    return {MAP: params, "friction -20 %": friction(0.8),
            "friction +20 %": friction(1.2),
            "incline +5 deg": params.replace(ground=Ground(math.radians(5.0)))}


def program_run(params: Params, speed_map: SpeedMap, **gains: float) -> list:
    """The rotor program run on ``params`` by ``SpeedLoop`` with ``speed_map``, judged."""
    steps = program(ROTOR_PROGRAM_SPEEDS, ROTOR_HOLD)
    end = len(steps) * ROTOR_HOLD
    run = run_schedule(params, SpeedLoop(Planner(speed_map), **gains), steps, end,
                       position="x", period=PERIOD)
    return judge(run.t, run.measured, steps, end, limit=SETTLE_OFF)


def exact_map(params: Params, omegas: dict[float, float], slow: float) -> SpeedMap:
    """A rotor map whose lanes are the exact rotor speed of each target (and 0 at rest): the
    planner's rotor speed for a target is then the exact one."""
    u = params.excitation.unbalanced
    points = sorted({0.0: 0.0, **{w: v for v, w in omegas.items()}}.items())
    n = len(points)
    return SpeedMap(tuple(Gait.of_rotors(u, w) for w, _ in points),
                    np.array([v for _, v in points]), np.zeros(n, bool), np.ones(n, bool),
                    "exact", slow_period=slow)


def settled(v) -> str:
    return f"{v.settled_after:.1f}" if math.isfinite(v.settled_after) else "never"


def report(params: Params) -> str:
    u = params.excitation.unbalanced
    speed_map = SpeedMap.compute_rotors(params)
    fam = Planner(speed_map).family(max(TARGETS))
    verdicts = {}
    fold: dict[tuple[str, float], tuple[float, float, float, float]] = {}
    for name, p in cases(params).items():
        guess = np.array([fam.unit.scaled(fam.force_for(t)).omega for t in TARGETS])
        lo, hi = 0.85 * guess, np.minimum(1.25 * guess, u.max_speed)
        levels = (1 - TOLERANCE, 1.0, 1 + TOLERANCE)
        edges = rotor_speeds_for(p, np.concatenate([k * np.array(TARGETS) for k in levels]),
                                 np.tile(lo, 3), np.tile(hi, 3)).reshape(3, len(TARGETS))
        for j, target in enumerate(TARGETS):
            fold[name, target] = (*edges[:, j], guess[j])
        exact = exact_map(p, dict(zip(TARGETS, edges[1])), speed_map.slow_period)
        verdicts[name] = (program_run(p, exact, kp=0.0, ki=0.0),
                          program_run(p, speed_map, twin=params))
    base = {t: fold[MAP, t][1] for t in TARGETS}

    def inside(t: float) -> bool:       # the map's rotor speed within the band (map's friction)
        return fold[MAP, t][0] <= fold[MAP, t][3] <= fold[MAP, t][2]
    lines = [
        "| case | target [m/s] | the map's rotor speed [rad/s] | rotor speed [rad/s] "
        "| ±10 % band [rad/s] | band / rotor speed "
        "| force correction vs the map's friction | exact map, no feedback: in the band after [s] "
        "| closed loop: in the band after [s] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name in verdicts:
        ff, cl = verdicts[name]
        by_target = {a.target: (a, b) for a, b in zip(ff, cl)}
        for target in TARGETS:
            w_lo, w, w_hi, w_map = fold[name, target]
            a, b = by_target[target]
            lines.append(
                f"| {name} | {target:.2f} | {w_map:.3f} | {w:.3f} | {w_lo:.3f} .. {w_hi:.3f} | "
                f"{100 * (w_hi - w_lo) / w:.2f} % | {100 * ((w / base[target]) ** 2 - 1):+.2f} % | "
                f"{settled(a)} | {settled(b)} |")
    low, high = min(TARGETS), max(TARGETS)
    widths = {t: [fold[n, t][2] - fold[n, t][0] for n in verdicts] for t in TARGETS}
    # slope of the steady speed over the rotor speed across the band [m/s per rad/s]
    slopes = {t: [2 * TOLERANCE * t / w for w in widths[t]] for t in TARGETS}

    def carry_of(n: str) -> float:      # the correction's change from the high to the low step
        return (fold[n, low][1] / base[low]) ** 2 - (fold[n, high][1] / base[high]) ** 2
    carry_case = max(verdicts, key=lambda n: abs(carry_of(n)))
    carry = carry_of(carry_case)
    w_lo, w, w_hi, _ = fold[carry_case, low]
    carry_omega = 0.5 * abs(carry) * w     # d(omega)/omega = d(F)/(2 F)
    ff_low = [next(v for v in verdicts[n][0] if v.target == low) for n in verdicts]
    cl_all = [v for n in verdicts for v in verdicts[n][1] if v.target > 0]
    ff_all = [v for n in verdicts for v in verdicts[n][0] if v.target > 0]
    ff_met = sum(v.meets for v in ff_all)
    return "\n".join([
        "### Why the low steps are hard: the device's fold",
        "",
        f"`python -m tools.control.fold`: config/unbalanced.yaml on the Stepper (1 ms), no ROS. "
        f"The steady speed at a rotor speed is a rotor map lane's: from rest, the mean over whole "
        f"periods of the last {STEADY:g} s of {SETTLE_IN + STEADY:g} s; the rotor speeds by "
        f"bisection. \"The map's rotor speed\" is "
        f"what the planner commands for the target from the node's default rotor map "
        f"({len(speed_map)} rotor speeds), the loop's start. Both runs are the rotor program "
        f"({' -> '.join(f'{v:g}' for v in ROTOR_PROGRAM_SPEEDS)} m/s, {ROTOR_HOLD:g} s a step) "
        f"driven by `SpeedLoop`: \"exact map, no feedback\" with kp = ki = 0 on a map of this "
        f"table's rotor speeds, so that each step gets its exact rotor speed, applied as the "
        f"loop applies every change (an ideal feed-forward that knows the robot exactly); "
        f"\"closed loop\" as shipped, on the default map with the twin (the node's `rotor_twin`: "
        f"at the step down it fits friction and incline to the run so far, brakes, then holds "
        f"the twin's rotor speed), as test/control/test_twin.py runs it. Both judged as the "
        f"bench judges: ±10 % within {SETTLE_OFF:g} s.",
        "",
        *lines,
        "",
        f"- The ±10 % band at {low:g} m/s is {min(widths[low]):.3f} .. {max(widths[low]):.3f} "
        f"rad/s of rotor speed wide over the cases, against {min(widths[high]):.3f} .. "
        f"{max(widths[high]):.3f} rad/s at {high:g} m/s: across its band the speed rises "
        f"{min(slopes[low]):.2f} .. {max(slopes[low]):.2f} m/s per rad/s at {low:g} m/s, "
        f"{min(slopes[high]):.3f} .. {max(slopes[high]):.3f} at {high:g} m/s.",
        "- At the map's own friction the map's rotor speed is off the exact one by "
        + ", ".join(f"{fold[MAP, t][3] - fold[MAP, t][1]:+.3f} rad/s at {t:g} m/s "
                    f"({'inside' if inside(t) else 'outside'} the band)" for t in TARGETS)
        + f": {len(speed_map)} lanes from rest over 0 .. {u.max_speed:g} rad/s "
        + ("do not resolve the fold; at a step down the twin's rotor speed takes up the "
           "rest, elsewhere the loop's integral."
           if not all(inside(t) for t in TARGETS)
           else "resolve it."),
        f"- The force correction the robot needs at {low:g} m/s differs from the one at "
        f"{high:g} m/s (the step before it) by up to {100 * abs(carry):.2f} % of the force "
        f"({carry_case}), {carry_omega:.3f} rad/s of rotor speed at {low:g} m/s: "
        f"{carry_omega / (w_hi - w_lo):.1f} times the band's width there. Without a twin the "
        f"loop carries the correction it learned at {high:g} m/s into the {low:g} m/s step and "
        f"its integral works off the difference at the robot's own pace; with the twin the "
        f"step's correction is the twin's rotor speed.",
        f"- Given its exact rotor speed without feedback, the robot is in the band at {low:g} m/s "
        f"after " + ", ".join(f"{settled(v)} s" for v in ff_low) + f" ({', '.join(verdicts)}): "
        f"the robot's own settling there takes {min(v.settled_after for v in ff_low):.1f} .. "
        f"{max(v.settled_after for v in ff_low):.1f} s, within the {SETTLE_OFF:g} s limit in "
        f"{sum(v.meets for v in ff_low)} of {len(ff_low)} cases, without any error to correct. "
        f"Over all steps the ideal feed-forward meets "
        f"{ff_met} of {len(ff_all)}, the closed loop {sum(v.meets for v in cl_all)} of "
        f"{len(cl_all)} (targets above 0).",
    ])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    params = load_scenario(SCENARIO).params
    t0 = time.perf_counter()
    body = report(params)
    print(body)
    print(f"({time.perf_counter() - t0:.1f} s wall)", file=sys.stderr)
    if not args.no_write:
        write_section(DOC, "rotor_fold", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
