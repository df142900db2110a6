"""The fit's acceptance campaign as a section of docs/fitting.md (``python -m tools.fit.campaign``).

Runs :func:`vibro_ros.fit.campaign.run_case` over the seeded cases of
:func:`vibro_ros.fit.campaign.cases` and prints the table and its summary; ``--write`` puts
them into the section ``fit_campaign_<source>`` of docs/fitting.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from tools.reporting import write_section
from vibro_ros.fit.campaign import FOOT_MASS_ERROR, FREE, SPEED_LIMIT, cases, run_case, summary
from vibro_ros.fit.pipeline import FitOptions
from vibro_ros.fit.synth import Noise

SECTION = "fit_campaign"          # its sections of docs/fitting.md: fit_campaign_<source>


def markdown(rows: list[dict], duration: float, noise: Noise, command: str, wall: float,
             source: str = "sensors") -> str:
    s = summary(rows)
    what = ("the robot's own sensors as the sim models them: the tracked pose (100 Hz, 0.5 mm "
            "white noise) and the IMU (200 Hz: white noise, bias instability, random walk, constant "
            "bias, quantization), no odometry" if source == "sensors" else
            f"the sim's odometry at 100 Hz with white noise added ({noise.position:g} m on x, y; "
            f"{noise.velocity:g} m/s on vx, vy)")
    lines = [f"`{command}` ({wall:.0f} s wall on the shared 2-core machine). Logs of {duration:g} s "
             f"made by the model from rest (the default excitation), measured by {what}; fitted "
             f"{', '.join(FREE)} from config/default.yaml's values, the last 20 % held out.", "",
             "| case | true / fitted [95 % interval] | all inside | all inside the simultaneous 95 % | not identifiable | held-out speed (error) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        cells = []
        for name, (true, value, lo, hi, ident) in r["values"].items():
            if ident:
                mark = "" if r["inside"][name] else " **outside**"
                cells.append(f"{name} {true:.4g} / {value:.4g} [{lo:.4g}, {hi:.4g}]{mark}")
        lines.append(f"| {r['label']} ({r['kind']}) | {'; '.join(cells)} | "
                     f"{'yes' if all(r['inside'].values()) else 'no'}{'' if r['converged'] else ' (not converged)'} | "
                     f"{'yes' if r['joint_inside'] else 'no'} | "
                     f"{', '.join(r['unidentifiable']) or 'none'} | "
                     f"{r['measured_speed']:.4f} m/s ({100 * r['speed_error']:+.2f} %) |")
    n, e = s["noise"], s["model error"]
    lines += ["",
              f"- Noise cases: every true value inside its simultaneous 95 % interval in **{n['joint_inside']} "
              f"of {n['cases']}** sets; inside every marginal 95 % interval in {n['all_inside']} of "
              f"{n['cases']} (for {len(FREE) - 1} parameters a calibrated marginal interval holds all of "
              f"them at once with probability 0.95^{len(FREE) - 1} = {0.95 ** (len(FREE) - 1):.2f}); "
              f"{n['inside']} of {n['intervals']} marginal intervals hold their true value "
              f"({100 * n['inside'] / max(n['intervals'], 1):.0f} %); per parameter: "
              + ", ".join(f"{k} {v}/{n['cases']}" for k, v in n["per_parameter"].items()
                          if k not in ("ground_stiffness",)) + ".",
              f"- Held-out average speed within {100 * SPEED_LIMIT:g} %: {n['speed_within']} of {n['cases']} "
              f"noise cases (worst {100 * n['worst_speed']:.2f} %), {e['speed_within']} of {e['cases']} "
              f"model-error cases (worst {100 * e['worst_speed']:.2f} %).",
              f"- Model-error cases (feet {100 * FOOT_MASS_ERROR:g} % heavier, unknown to the fit): every "
              f"true value inside the simultaneous intervals in {e['joint_inside']} of {e['cases']}, the "
              f"marginal ones in {e['all_inside']}; {e['inside']} of {e['intervals']} "
              "marginal intervals hold their true value: the parameters absorb the error the fit "
              "does not know about, while the held-out speed stays predicted.",
              "- ground_stiffness (the floor under the body) was reported not identifiable in "
              f"{sum('ground_stiffness' in r['unidentifiable'] for r in rows)} of {len(rows)} cases: these "
              "gaits never touch the floor."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.fit.campaign", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sets", type=int, default=10, help="random parameter sets with noise (10)")
    parser.add_argument("--error-sets", type=int, default=3, help="sets with a 2 %% model error (3)")
    parser.add_argument("--duration", type=float, default=20.0, help="log length [s] (20)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the sets (2026)")
    parser.add_argument("--starts", type=int, default=2, help="multi-start points per fit (2)")
    parser.add_argument("--source", choices=("sensors", "odom"), default="sensors",
                        help="what measures the motion (sensors: tracked pose and IMU)")
    parser.add_argument("--write", action="store_true", help="update docs/fitting.md")
    args = parser.parse_args(argv)
    start = time.monotonic()
    rows = []
    noise = Noise()
    for k, case in enumerate(cases(args.sets, args.error_sets, args.seed)):
        row = run_case(case, args.duration, seed=k, noise=noise, options=FitOptions(starts=args.starts),
                       source=args.source)
        rows.append(row)
        print(f"{case.label}: converged {row['converged']}, inside {row['inside']}, not identifiable "
              f"{row['unidentifiable']}, held-out speed {100 * row['speed_error']:+.2f} %, "
              f"{row['wall']:.1f} s", flush=True)
    command = "python -m tools.fit.campaign" + "".join(
        f" {a}" for a in (argv if argv is not None else sys.argv[1:]) if a != "--write")
    text = markdown(rows, args.duration, noise, command, time.monotonic() - start, args.source)
    print(text)
    if args.write:
        write_section(Path(__file__).resolve().parents[2] / "docs" / "fitting.md",
                      f"{SECTION}_{args.source}", text,
                      title="# Fitting the model to a recorded run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
