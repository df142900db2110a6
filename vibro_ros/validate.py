"""``vibro-validate`` (``python -m vibro_ros.validate``): the model's validation report.

Prints it; ``-o FILE`` writes it with its plots in img/ beside it, ``--write`` regenerates
the repository's docs/validation.md and its plots.

Everything in the report is computed here, from config/massless.yaml (the paper's
massless-feet model with k1 = 1e4 N/m), config/paper.yaml and config/default.yaml (the
device, :mod:`vibro_ros.validate_regimes`): the time histories of the paper's Fig. 2 and the
path of Fig. 3 for the massless scenario,
the paper's reported figures beside vibro_ros's with the reasons for each difference, the
stepper-versus-reference accuracy and convergence, the energy audit, and the analysis
verdict on the paper's exact set. Sections other scripts own (between ``<!-- name:begin -->``
and ``<!-- name:end -->`` markers, e.g. the MuJoCo cross-check) are kept as they are.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vibro_ros.cli import add_output, check_writable, fail, progress, tool_main, tool_parser
from vibro_ros.config import load_scenario
from vibro_ros.exceptions import SimulationError, VibroError
from vibro_ros.model.analysis import analyze, format_analysis
from vibro_ros.model.params import params_to_flat
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.simulate import Trajectory, simulate, summarize
from vibro_ros.model.stepper import Stepper
from vibro_ros import validate_regimes
from vibro_ros.reporting import keep_sections

ROOT = Path(__file__).resolve().parents[1]
WINDOW = 4.0  # [s] the paper's plotting window
POSITION_REQUIREMENT = 1e-4   # [m] stepper position error after WINDOW at 1 ms (MODEL.md)
SPEED_REQUIREMENT = 0.005     # relative average-speed error of the same run
UNSTABLE_RUN = 2.0            # [s] how long the paper's exact set is tried with allow_unstable

# The paper's reported figures (MODEL.md, last section): (quantity, value, unit, source).
PAPER_FIGURES = (
    ("max vertical displacement", 3e-3, "m", "Mathematica, MapleSim, SolidWorks"),
    ("max horizontal displacement per period", 26e-3, "m", "Mathematica"),
    ("max horizontal speed", 0.27, "m/s", "Mathematica"),
    ("max vertical speed", 0.058, "m/s", "Mathematica"),
    ("average speed", 0.11, "m/s", "Mathematica (MapleSim/SolidWorks: > 0.1)"),
    ("vertical acceleration amplitude", 4.4, "m/s^2", "Mathematica"),
    ("horizontal acceleration amplitude", 2.75, "m/s^2", "Mathematica"),
    ("distance in the first 4 s", 0.45, "m", "MapleSim"),
)


def advance_per_period(traj: Trajectory, omega: float) -> np.ndarray:
    """Forward advance of the body in each whole excitation period [m]."""
    t = traj["t"]
    marks = np.searchsorted(t, np.arange(0.0, t[-1] + 1e-12, 2 * math.pi / omega))
    return np.diff(traj["x"][marks[marks < len(t)]])


def paper_comparison(traj: Trajectory, omega: float) -> list[tuple[str, float, float, str]]:
    """vibro_ros's value of each reported quantity, over the first 4 s."""
    t, x, y = traj["t"], traj["x"], traj["y"]
    per_period = advance_per_period(traj, omega)
    ay, ax = traj["ay"], traj["ax"]
    ours = {
        "max vertical displacement": float(np.max(np.abs(y))),
        "max horizontal displacement per period": float(per_period.max()),
        "max horizontal speed": float(traj["vx"].max()),
        "max vertical speed": float(np.max(np.abs(traj["vy"]))),
        "average speed": float((x[-1] - x[0]) / (t[-1] - t[0])),
        "vertical acceleration amplitude": float(0.5 * (ay.max() - ay.min())),
        "horizontal acceleration amplitude": float(0.5 * (ax.max() - ax.min())),
        "distance in the first 4 s": float(x[-1] - x[0]),
    }
    return [(name, value, ours[name], unit) for name, value, unit, _ in PAPER_FIGURES]


def linear_response(params) -> dict[str, float]:
    """Amplitudes of the feet-held linearized suspension under the generator's harmonics:
    quasi-static (K^-1 F) and dynamic ((K - w^2 M + i w C)^-1 F), vertical component [m]."""
    a = analyze(params)
    ex = params.excitation
    w = ex.y.omega
    force = np.array([ex.x.amplitude * np.exp(1j * ex.x.phase), ex.y.amplitude * np.exp(1j * ex.y.phase)])
    static = np.linalg.solve(a.stiffness, force)
    dynamic = np.linalg.solve(a.stiffness - w * w * params.m1 * np.eye(2) + 1j * w * a.damping, force)
    return {"static_y": float(abs(static[1])), "dynamic_y": float(abs(dynamic[1])),
            "static_x": float(abs(static[0])), "dynamic_x": float(abs(dynamic[0])),
            "omega": w, "mode_omegas": [m.omega for m in a.modes]}


def convergence_table(params, duration: float = WINDOW) -> tuple[list[tuple], object, float]:
    start = time.perf_counter()
    ref = solve_reference(params, duration)
    ref_wall = time.perf_counter() - start
    rows = []
    for period in (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4):   # longer ones are sub-stepped (floor)
        start = time.perf_counter()
        run = simulate(params, duration, period=period)
        wall = time.perf_counter() - start
        err = math.hypot(run.final.x - ref.s[-1, 0], run.final.y - ref.s[-1, 1])
        speed_err = abs(run.final.x - ref.s[-1, 0]) / abs(ref.s[-1, 0])
        rows.append((period, err, speed_err, run.final.energy.relative_residual(), wall))
    return rows, ref, ref_wall


def differences(default, paper) -> str:
    """The parameters in which ``default`` differs from the paper's set, as text."""
    a, b = params_to_flat(default), params_to_flat(paper)
    changed = [f"{k} = {a[k]:g} instead of {b[k]:g}" if isinstance(a[k], float) else f"{k} = {a[k]}"
               for k in a if a[k] != b[k]]
    return "; ".join(changed) if changed else "no parameter differs"


def unstable_run(paper) -> tuple[float, float, str | None]:
    """Step the paper's exact set anyway (allow_unstable) for up to UNSTABLE_RUN s: the time
    reached [s], the largest body-feet drift [m] and the error that stopped it (None: none)."""
    stepper = Stepper(paper.replace(allow_unstable=True))
    drift = 0.0
    try:
        for _ in range(int(round(UNSTABLE_RUN / stepper.period))):
            s = stepper.step()
            drift = max(drift, math.hypot(s.x - s.feet_x, s.y))
    except SimulationError as exc:
        return stepper.time, drift, str(exc)
    return stepper.time, drift, None


def verdict(ok: bool) -> str:
    return "meets" if ok else "**misses**"


def plot_histories(traj: Trajectory, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    panels = (("x", "x [m]"), ("y", "y [m]"), ("vx", "vx [m/s]"), ("vy", "vy [m/s]"),
              ("ax", "ax [m/s²]"), ("ay", "ay [m/s²]"))
    for axis, (name, label) in zip(axes.flat, panels):
        axis.plot(traj["t"], traj[name], lw=0.8)
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    for axis in axes[-1]:
        axis.set_xlabel("t [s]")
    fig.suptitle("massless scenario: body mass centre, first 4 s (cf. the paper's Fig. 2)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_path(traj: Trajectory, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axis = plt.subplots(figsize=(9, 3.5))
    axis.plot(traj["x"], traj["y"] * 1e3, lw=0.8)
    axis.set_xlabel("x [m]")
    axis.set_ylabel("y [mm]")
    axis.grid(alpha=0.3)
    axis.set_title("path of the mass centre, first 4 s (cf. the paper's Fig. 3)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(img: Path, root: Path = ROOT) -> str:
    """The report's Markdown; its plots are written into ``img`` (the ``img/`` folder beside
    the report, which the Markdown links to)."""
    default = load_scenario(root / "config" / "massless.yaml").params   # the paper comparison
    device = load_scenario(root / "config" / "default.yaml").params
    paper = load_scenario(root / "config" / "paper.yaml").params
    traj = simulate(default, WINDOW)
    summary = summarize(traj)
    img.mkdir(parents=True, exist_ok=True)
    plot_histories(traj, img / "validation_histories.png")
    plot_path(traj, img / "validation_path.png")
    lin = linear_response(default)
    comparison = paper_comparison(traj, default.excitation.x.omega)
    conv, ref, ref_wall = convergence_table(default)
    a_default = analyze(default)
    accel_over_g = -traj["ay"].min() / default.g
    adv = advance_per_period(traj, default.excitation.x.omega)
    w, (w1, w2) = lin["omega"], lin["mode_omegas"]
    min_normal = float(np.min(traj["normal_force"][1:]))
    fy = default.excitation.y.amplitude
    y_max = summary.max_abs_y
    reasons = {
        "max vertical displacement":
            f"the quasi-static deflection under {fy:g} N is {fy / default.k2 * 1e3:.2g} mm on k2 "
            f"alone and {lin['static_y'] * 1e3:.2g} mm in the feet-held linear model. At {w:g} "
            f"rad/s the excitation sits "
            f"at {w / w2:.2f} of the upper natural frequency ({w2:.4g} rad/s), where the linear "
            f"dynamic amplitude is {lin['dynamic_y'] * 1e3:.3g} mm; the simulated max |y| is "
            f"{y_max * 1e3:.3g} mm ({y_max / lin['dynamic_y']:.2f} of the linear amplitude)",
        "max horizontal displacement per period":
            f"the advance per period ranges {adv.min() * 1e3:.3g} to {adv.max() * 1e3:.3g} mm (mean "
            f"{adv.mean() * 1e3:.3g} mm = average speed x period)"
            + (f": it varies from period to period in the first 4 s (the lower mode's damping ratio "
               f"is {a_default.modes[0].damping_ratio:.2g})" if adv.max() > 1.2 * adv.min() else ""),
        "max horizontal speed":
            f"the feet-held linear model's dynamic x amplitude times omega is "
            f"{lin['dynamic_x'] * w:.3g} m/s",
        "max vertical speed":
            f"the feet-held linear model's dynamic y amplitude times omega is "
            f"{lin['dynamic_y'] * w:.3g} m/s",
        "average speed":
            f"the default scenario differs from the paper's set ({differences(default, paper)}; the "
            "paper's set has no rest state, see below) and vibro_ros uses the exact normal force "
            "N = F_v instead of eq. 12 and relative leg geometry (MODEL.md items 2, 4)",
        "vertical acceleration amplitude":
            f"the linear dynamic y amplitude times omega^2 is {lin['dynamic_y'] * w * w:.3g} m/s^2; "
            f"the body's downward acceleration reaches {accel_over_g:.2f} g while the smallest "
            f"normal force is {min_normal:.3g} N"
            + (" (the feet stay loaded)" if min_normal > 0 else " (the feet unload)"),
        "horizontal acceleration amplitude":
            f"the linear dynamic x amplitude times omega^2 is {lin['dynamic_x'] * w * w:.3g} m/s^2",
        "distance in the first 4 s": "= average speed (above) x 4 s",
    }
    paper_verdict = analyze(paper).verdict
    paper_speed = dict((n, v) for n, v, _, _ in PAPER_FIGURES)["average speed"]
    agrees = [("the robot walks forward" if summary.average_speed > 0 else None),
              ("without detaching" if not summary.detached else None),
              (f"by stick-slip (the feet stick {summary.mode_share['STICK']:.0%} of the time)"
               if 0 < summary.mode_share["STICK"] < 1 else None),
              (f"at an average speed of the same order as the paper's {paper_speed:g} m/s "
               f"({summary.average_speed / paper_speed:.2f} times it)"
               if 1 / 3 <= summary.average_speed / paper_speed <= 3 else None)]
    agrees = [a for a in agrees if a]
    agreement = (f"What agrees with the paper: {', '.join(agrees)}." if agrees else
                 "None of the paper's qualitative findings (forward stick-slip walking in contact, "
                 "speed of its order) holds here.")
    t_fail, drift, failure = unstable_run(paper)
    unstable_text = (
        f"Run anyway (`allow_unstable: true`), the body drifts {drift * 100:.0f} cm from the feet "
        f"and the model stops at t = {t_fail:.3f} s: {failure.split(';')[0]}."
        if failure else
        f"Run anyway (`allow_unstable: true`), it completes {t_fail:g} s (largest body-feet drift "
        f"{drift * 100:.1f} cm).")
    lines = [
        "# Validation of the vibro_ros model",
        "",
        "Generated by `python -m vibro_ros.validate --write` (do not edit by hand). Scenario: "
        f"`config/massless.yaml` (the paper's massless-feet set with "
        f"{differences(default, paper)}), stepper at "
        "1 ms from rest.",
        "",
        "## Time histories and path (the paper's Figs. 2 and 3)",
        "",
        "![x, y, vx, vy, ax, ay over the first 4 s](img/validation_histories.png)",
        "",
        "![path of the mass centre](img/validation_path.png)",
        "",
        f"Over the first 4 s: average speed {summary.average_speed:.4f} m/s (`average_speed`: "
        f"x(4 s) / 4 s from rest, docs/model.md), distance {summary.distance:.4f} m, "
        f"max |y| {summary.max_abs_y * 1e3:.3f} mm; mode shares "
        + ", ".join(f"{k} {v:.1%}" for k, v in summary.mode_share.items())
        + f"; {summary.events} mode switches; no flight: {not summary.detached}.",
        "",
        "## The paper's reported figures beside vibro_ros's",
        "",
        "| quantity | paper | vibro_ros (massless) | ratio | why they differ |",
        "|---|---|---|---|---|",
    ]
    for name, theirs, value, unit in comparison:
        lines.append(f"| {name} | {theirs:g} {unit} | {value:.4g} {unit} | {value / theirs:.2f} | "
                     f"{reasons[name]} |")
    lines += [
        "",
        ("The paper's figures are for its exact parameter set, which has no stable rest state "
         "(below)" if not paper_verdict.ok else "The paper's figures are for its exact parameter set")
        + ", computed with its approximate equations (MODEL.md lists seven inconsistencies). They "
        "are a comparison, not a target: vibro_ros keeps the physics exact and reports the "
        "differences. " + agreement,
        "",
        "Linearized response of the feet-held suspension at the excitation frequency "
        f"({w:g} rad/s; natural frequencies {w1:.4g} and {w2:.4g} rad/s): quasi-static "
        f"amplitude x {lin['static_x'] * 1e3:.3g} mm, y {lin['static_y'] * 1e3:.3g} mm; dynamic "
        f"x {lin['dynamic_x'] * 1e3:.3g} mm, y {lin['dynamic_y'] * 1e3:.3g} mm.",
        "",
        "## Stepper against the reference solver",
        "",
        f"Reference: solve_ivp DOP853, rtol 1e-10, terminal events; {len(ref.events)} mode switches, "
        f"energy residual {ref.ledger.relative_residual():.2e} (relative), {ref.nfev} evaluations, "
        f"{ref_wall:.2f} s wall. Error of the stepper at t = 4 s:",
        "",
        "| period [ms] | position error [m] | average-speed error | energy residual | wall [s] | order |",
        "|---|---|---|---|---|---|",
    ]
    previous = None
    for period, err, speed_err, residual, wall in conv:
        order = "" if previous is None else f"{math.log2(previous / err):.2f}"
        lines.append(f"| {period * 1e3:g} | {err:.3e} | {speed_err:.2e} | {residual:.2e} | {wall:.3f} | {order} |")
        previous = err
    lines += [
        "",
        convergence_text(conv),
        "",
        "## Analysis of the massless scenario",
        "",
        "```",
        format_analysis(a_default),
        "```",
        "",
        "## Analysis verdict for the paper's exact parameter set",
        "",
        "```",
        format_analysis(analyze(paper)),
        "```",
        "",
        unstable_text,
        "",
        *validate_regimes.section(device),
        "## Independent cross-check",
        "",
        "<!-- crosscheck:begin -->",
        "Not generated yet: run `python -m vibro_ros.crosscheck`.",
        "<!-- crosscheck:end -->",
        "",
        "<!-- robustness:begin -->",
        "Not generated yet: run `python -m vibro_ros.robustness --soak 600`.",
        "<!-- robustness:end -->",
        "",
    ]
    return "\n".join(lines)


def convergence_text(conv) -> str:
    """What the convergence table shows: the observed orders and the 1 ms run against the
    requirements."""
    orders = [math.log2(a[1] / b[1]) for a, b in zip(conv, conv[1:])]
    at_1ms = next(row for row in conv if row[0] == 1e-3)
    _, err, speed_err, _, _ = at_1ms
    return (f"Halving the period divides the error by 2^{min(orders):.2f} to 2^{max(orders):.2f} "
            f"(classical RK4 is 4th order). At 1 ms the position error after 4 s is {err:.2e} m, "
            f"{POSITION_REQUIREMENT / err:.2g} times below the {POSITION_REQUIREMENT:g} m requirement "
            f"({verdict(err <= POSITION_REQUIREMENT)}), and the average-speed error {speed_err:.2e}, "
            f"against {SPEED_REQUIREMENT:.1%} ({verdict(speed_err <= SPEED_REQUIREMENT)}).")


@tool_main
def main(argv: list[str] | None = None) -> int:
    doc = ROOT / "docs" / "validation.md"
    parser = tool_parser("vibro-validate", __doc__.splitlines()[0])
    add_output(parser, "write the report to FILE (its plots go into img/ beside it; the "
                       "sections other tools own are kept)")
    parser.add_argument("--write", action="store_true",
                        help="regenerate the repository's docs/validation.md (and docs/img/)")
    args = parser.parse_args(argv)
    if args.write and args.output:
        parser.error("give --write or --output, not both")
    out = doc if args.write else Path(args.output) if args.output else None
    try:
        if out is not None:
            check_writable(out, "--output")
    except VibroError as exc:
        fail(exc)
    with tempfile.TemporaryDirectory() as scratch:   # print only: the plots go nowhere
        text = report((out.parent if out is not None else Path(scratch)) / "img")
    if out is None:
        sys.stdout.write(text)
        return 0
    old = out.read_text() if out.exists() else ""
    out.write_text(keep_sections(old, text))
    progress(args)(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
