"""The speed-control bench with the unbalanced exciter (``bench_speed_control.py --exciter
unbalanced``): config/unbalanced.yaml's counter-rotating rotors, their speed the controller's
only actuator (rotor speed commands on ``commands``), over ROS at real-time factor 1.

The rotor map is computed once here (the node's computation, timed) and saved as CSV. Cases:
the map's friction, friction -20 % and +20 %, a friction zone (+20 %) that the robot enters
and leaves during the 0.15 m/s step (the exit after the limit), and a +5 deg incline (uphill). Each case runs twice: with the
controller closing its loop on the tracked pose (a lab's motion capture: noise, 10 ms
latency; what a real robot would have) and on odom (ground truth), the judge always measuring
the true speed (odom). The program is ROTOR_PROGRAM_SPEEDS (0 -> 0.10 -> 0.15 -> 0.05 -> 0
m/s: the 15-step bench's, its 0.20 m/s beyond this exciter's lift-off-free reach) at
``--segment`` s a step, then 0.10 m/s and silence (the command timeout). The sim starts with
its rotors' start command at 0 (``excitation.unbalanced.speed:=0``), so that the zone lies
where the program puts it; the controller holds the rotors at 0 itself from its start.

Measured speed: odom over whole periods of the rotor speed commanded at that time (nearest
the slow mode's period, as the loop's window), for a target of 0 over one period of the slow
mode, each sample's window that of the step judge counts it to (a sample at a step's start is
the step before's: ``step_of``); judged with vibro_ros.control.judge against +-10 % of the
target within the limit.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from vibro_ros.config import load_scenario
from vibro_ros.control import Planner, SpeedLoop, judge
from vibro_ros.control.estimator import whole_periods
from vibro_ros.control.schedule import ROTOR_HOLD, ROTOR_PROGRAM_SPEEDS, SETTLE_OFF, step_of

STEPS = ROTOR_PROGRAM_SPEEDS
# [s] the limit of every case: the rotors' spin-up and the speed's own build-up at a rotor
# speed take longer than the 3 s of the ideal generator at the map's friction
LIMIT = SETTLE_OFF
ZONE_FACTOR = 1.2            # the zone's friction over the scenario's
INCLINE = math.radians(5.0)
SOURCES = ("tracked_pose", "odom")


def zone(segment: float) -> tuple[float, float]:
    """The zone [x_min, x_max) [m] from the feet's start: the program's travel puts its
    entry a quarter into the 0.15 m/s step and its exit three quarters into it, after the
    limit (the robot must hold its speed across both edges)."""
    before = STEPS[1] * segment
    return (round(before + STEPS[2] * segment / 4, 3),
            round(before + STEPS[2] * segment * 3 / 4, 3))


def cases(bench, scenario: Path, segment: float) -> list[tuple[str, dict[str, str]]]:
    """(label, the sim's parameter overrides) per case."""
    p = load_scenario(scenario).params
    lo, hi = zone(segment)
    patch = [lo, hi, p.mu_s * ZONE_FACTOR, p.mu_k * ZONE_FACTOR]
    return [("map's friction", {}),
            ("friction -20 %", bench.friction(scenario, 0.8)),
            ("friction +20 %", bench.friction(scenario, 1.2)),
            (f"zone +20 % at {lo:g}-{hi:g} m", {"ground.zones": repr(patch)}),
            ("incline +5 deg", {"ground.incline": repr(INCLINE)})]


def judged(res: dict, loop: SpeedLoop) -> list:
    """The run's steps judged on odom over whole periods of the commanded rotor speed."""
    t, x = np.array(res["odom"]).T
    if res["rotor"]:
        tc, wc = np.array(res["rotor"]).T
        w = wc[np.clip(np.searchsorted(tc, t, side="right") - 1, 0, None)]
    else:
        w = np.zeros_like(t)
    steps = [(row["start"], row["target"]) for row in res["rows"]]
    targets = np.array([v for _, v in steps])
    which = step_of(steps, t)   # the step judge counts each sample to (its window too)
    window = np.array([loop.stop_window if targets[k] == 0.0 or wk <= 0.0
                       else whole_periods(2 * math.pi / wk, loop.span)
                       for k, wk in zip(which, w)])
    keep = t >= t[0] + window
    measured = (x[keep] - np.interp(t[keep] - window[keep], t, x)) / window[keep]
    res["measured"] = (t[keep], measured)
    return judge(t[keep], measured, steps, res["end"], limit=res["settle"])


def twin_note(res: dict) -> str:
    """The controller's last twin answer (its diagnostics), as a clause."""
    tw = res.get("twin", {})
    if "twin_friction_scale" not in tw:
        return "; no twin answer" + (f" ({tw['twin_error']})" if tw.get("twin_error") else "")
    return (f"; the twin (asked at the step down, {tw['twin_questions']} question): friction "
            f"x{float(tw['twin_friction_scale']):.4f}, incline "
            f"{math.degrees(float(tw['twin_incline'])):+.2f} deg, "
            + (f"a zone at {tw['twin_zone']} (travel [m], friction factor), "
               if tw.get("twin_zone") else "no zone, ") +
            f"travel residual "
            f"{1000 * float(tw['twin_rms']):.2f} mm, rotor speed "
            f"{float(tw['twin_rotor_speed']):.3f} rad/s for {float(tw['twin_target']):g} m/s, "
            f"answered after {float(tw['twin_seconds']):.2f} s (wall)")


def zone_crossings(res: dict) -> str:
    """When the feet entered and left the zone, as seconds into the program."""
    t, xf = np.array(res["feet"]).T
    xf = xf - xf[0]
    out = []
    for edge, what in zip(zone(res["segment"]), ("entered", "left")):
        hit = np.nonzero(xf >= edge)[0]
        if len(hit):
            since = t[hit[0]] - res["start"]
            step = min(int(since // res["segment"]), len(STEPS) - 1)
            out.append(f"{what} at {since:.1f} s (step {STEPS[step]:.2f} m/s)")
        else:
            out.append(f"not {what}")
    return ", ".join(out)


def plot(results: dict, segment: float, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_v, ax_w) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                     gridspec_kw={"height_ratios": [2, 1]})
    for (label, source), res in results.items():
        if source != SOURCES[0]:
            continue
        t, measured = res["measured"]
        ax_v.plot(t - res["start"], measured, lw=1, label=label)
        if res["rotor"]:
            tc, wc = np.array(res["rotor"]).T
            ax_w.step(tc - res["start"], wc, where="post", lw=1, label=label)
    edges = [k * segment for k in range(len(STEPS) + 1)]
    ax_v.plot([t for k in range(len(STEPS)) for t in (edges[k], edges[k + 1])],
              [v for v in STEPS for _ in (0, 1)], "k--", lw=1, label="target")
    ax_v.set_ylabel("measured speed (odom) [m/s]")
    ax_v.set_title(f"unbalanced exciter, the loop on the {SOURCES[0]}", fontsize=10)
    ax_w.set_ylabel("rotor speed command [rad/s]")
    ax_w.set_xlabel("sim time since the first step [s] (then 0.10 m/s and silence: the timeout)")
    ax_v.legend(loc="upper right", fontsize=8)
    for ax in (ax_v, ax_w):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def report(bench, results: dict, verdicts: dict, speed_map, planner: Planner, segment: float,
           image: str) -> str:
    lo, hi = planner.reachable
    lines = ["## Acceptance run over ROS with the unbalanced exciter (bench)", "",
             f"`python bench/bench_speed_control.py --exciter unbalanced --segment {segment:g}`: "
             "config/unbalanced.yaml (two counter-rotating rotors, the motor's lag in the "
             "plant), the sim at real-time factor 1 and `speed_controller` (use_sim_time, "
             "namespace /robot1, rotor speed commands on `commands`) as processes; machine: "
             f"{bench.machine_info()}. The rotor map ({len(speed_map)} rotor speeds, the node's "
             f"default) took {speed_map.wall_time:.1f} s to compute here; its lift-off-free, "
             f"monotone part reaches {lo:.3f} .. {hi:.3f} m/s. Program "
             f"{' -> '.join(f'{v:g}' for v in STEPS)} m/s, {segment:g} s a step, limit "
             f"{LIMIT:g} s in every case. Each case closes the loop on the tracked pose (what "
             "a real robot has) and, for comparison, on odom; the judge measures the true "
             "speed (odom over whole periods of the commanded rotor speed; for 0 over one "
             "period of the slow mode).", "",
             f"![speed steps with the unbalanced exciter]({image})", "",
             "| case | loop on | target [m/s] | in the band after [s] | worst after the limit "
             "[mm/s] | mean from the limit [m/s] | rotor speed [rad/s] | verdict |",
             "|---|---|---:|---:|---:|---:|---:|---|"]
    for (label, source), res in results.items():
        for row, v in zip(res["rows"], verdicts[label, source]):
            lines.append(f"| {label} | {source} | {row['target']:.2f} | {v.settled_after:.2f} | "
                         f"{1000 * v.worst:.1f} | {row['mean']:.4f} | {row['rotor']:.2f} | "
                         f"{'meets' if v.meets else 'misses'} |")
    lines.append("")
    for source in SOURCES:
        vs = [v for (_, s), vl in verdicts.items() if s == source for v in vl]
        if not vs:
            continue
        met = sum(v.meets for v in vs)
        by_target = {t: (sum(v.meets for v in vs if v.target == t),
                         sum(1 for v in vs if v.target == t)) for t in sorted(set(STEPS))}
        per = ", ".join(f"{t:.2f} m/s: {m} of {n}" for t, (m, n) in by_target.items())
        lines.append(f"- loop on the {source}: {met} of {len(vs)} steps meet their limit"
                     + ("" if met == len(vs) else " (the others **miss**)") + f"; by target: {per}.")
    for (label, source), res in results.items():
        stopped = abs(res["stopped"]) <= bench.ZERO_TOLERANCE
        zone = f"; zone {zone_crossings(res)}" if label.startswith("zone") else ""
        timeouts = ("1 command timeout: the final silence" if res["timeouts"] == 1 else
                    f"{res['timeouts']} command timeouts: the final silence and "
                    f"{res['timeouts'] - 1} more (the longest gap between this process's "
                    f"cmd_vel: {res['gap']:.2f} s of sim time, the controller's "
                    f"command_timeout {bench.COMMAND_TIMEOUT:g} s)")
        lines.append(
            f"- {label}, {source}: the command timeout {'stops' if stopped else '**does not stop**'}"
            f" the robot (feet {1000 * res['stopped']:+.2f} mm/s); {timeouts}; model failures "
            f"{res['failures']}; real-time factor {res['rtf']:.3f}{zone}{twin_note(res)}.")
    return "\n".join(lines) + "\n"


def main(args, bench) -> int:
    """``bench`` is bench_speed_control (its run_case, Bench, reporting)."""
    scenario = args.scenario or bench.REPO / "config" / "unbalanced.yaml"
    image_path = args.image or bench.REPO / "docs" / "img" / "speed_control_unbalanced.png"
    segment = args.segment if args.segment else ROTOR_HOLD
    if not segment > LIMIT + 0.5:
        raise SystemExit(f"bench_speed_control: --segment must exceed the limit {LIMIT:g} s by "
                         f"0.5 s, got {segment:g}")
    speed_map = bench.compute_speed_map(load_scenario(scenario))
    planner = Planner(speed_map)
    loop = SpeedLoop(planner)
    results, verdicts = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "rotor_map.csv"
        speed_map.save(csv)
        for label, overrides in cases(bench, scenario, segment):
            for source in SOURCES:
                print(f"bench_speed_control: {label}, loop on the {source} ...", flush=True)
                log = Path(tmp) / "nodes.log"
                sim = {"excitation.unbalanced.speed": "0.0",
                       "sensors.tracked_pose.enabled": "true", **overrides}
                try:
                    res = bench.run_case(scenario, csv, sim, LIMIT, segment, log, STEPS,
                                         {"position_source": source,
                                          "scenario": str(scenario)})
                except RuntimeError:
                    print(log.read_text(), file=sys.stderr)
                    raise
                res["segment"] = segment
                results[label, source] = res
                verdicts[label, source] = judged(res, loop)
    image = image_path if not args.no_write else Path(tempfile.gettempdir()) / image_path.name
    plot(results, segment, image)
    body = report(bench, results, verdicts, speed_map, planner, segment,
                  os.path.relpath(image_path, args.output.parent))
    print(body)
    if not args.no_write:
        bench.write_section(args.output, "speed-control-unbalanced", body,
                            title="# Speed control")
        print(f"bench_speed_control: wrote {image_path} and the 'speed-control-unbalanced' "
              f"section of {args.output}")
    return 0
