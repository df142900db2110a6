"""``vibro-fit BAG --config SCENARIO --fit k1,c2,mu_s,mu_k``: the model's parameters from a
recorded run.

Reads the bag's measured motion (odometry, the tracked pose, the IMU: ``--use``) and commands
(wrench, rotor speeds), fits the named parameters so that the model, run from rest under the
recorded commands, reproduces the recorded motion (weighted least
squares, multi-start; docs/fitting.md), and reports each value with its 95 % interval, the
correlations, the parameters the log cannot identify (kept at the scenario's value), the
residual and the held-out part (by default the last 20 %) as the fitted model predicts it.

Writes, all or nothing (temporary files renamed into place at the end): ``-o`` the fitted
scenario (a ROS 2 params file that ``vibro-sim --ros-args --params-file`` and every vibro_ros
tool load), and next to it the JSON report (``.json``) and the figure of measured against
fitted motion (``.png``). Exit status: 0 fitted; 1 not converged (the report and figure are
written, no scenario); 2 bad input (one line on stderr, nothing written).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from vibro_ros.exceptions import ConfigError, VibroError


class ProgressLine:
    """A progress line on stderr for long fits: redrawn in place on a terminal, at most one
    line every ``every`` seconds otherwise."""

    def __init__(self, enabled: bool = True, every: float = 5.0, stream=None) -> None:
        self.enabled, self.every = enabled, every
        self.stream = stream or sys.stderr
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.start = self._last = time.monotonic()

    def __call__(self, text: str) -> None:
        now = time.monotonic()
        if not self.enabled or (now - self._last < (0.2 if self.tty else self.every)):
            return
        self._last = now
        line = f"vibro-fit: {text}, {now - self.start:.1f} s"
        self.stream.write(f"\r{line:<78}" if self.tty else line + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


def write_all(files: dict[str, bytes | str]) -> None:
    """Write every file to a temporary name in its directory, then rename them into place:
    an error before the renames leaves nothing behind."""
    temps = []
    try:
        for path, content in files.items():
            d = os.path.dirname(os.path.abspath(path))
            fd, tmp = tempfile.mkstemp(prefix=".vibro-fit-", dir=d)
            temps.append((tmp, path))
            with os.fdopen(fd, "wb") as fh:
                fh.write(content.encode() if isinstance(content, str) else content)
        for tmp, path in temps:
            os.replace(tmp, path)
    except BaseException:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vibro-fit", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("bag", help="rosbag2 bag directory (or one .mcap file)")
    parser.add_argument("--config", required=True, help="scenario file the robot ran (start values "
                        "and everything not fitted), e.g. config/default.yaml")
    parser.add_argument("--fit", required=True, metavar="NAMES", help="comma-separated parameters to fit, "
                        "e.g. k1,k2,c2,mu_s,mu_k")
    parser.add_argument("--holdout", type=float, default=0.2, help="fraction of the log at its end "
                        "left out of the fit and predicted (0.2)")
    parser.add_argument("--starts", type=int, default=4, help="multi-start: starting points (4)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random starts (0)")
    parser.add_argument("--max-evaluations", type=int, default=60, help="objective evaluations per "
                        "least-squares run (60); a run stopped there has not converged")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="threads for the model runs (all cores)")
    parser.add_argument("--period", type=float, default=None, help="physics period [s] (the scenario's)")
    parser.add_argument("--namespace", default="", help="namespace of the topics (e.g. /robot1)")
    parser.add_argument("--odom", default="odom", help="odometry topic (odom)")
    parser.add_argument("--wrench", default="wrench", help="wrench command topic (wrench)")
    parser.add_argument("--pose", default="tracked_pose", help="tracked pose topic (tracked_pose)")
    parser.add_argument("--imu", default="imu", help="IMU topic (imu)")
    parser.add_argument("--rotor-commands", default="commands", help="rotor speed command topic (commands)")
    parser.add_argument("--use", default="odom,pose,imu", help="measured motion to fit: any of odom "
                        "(the sim's ground truth), pose, imu, comma-separated (all present)")
    parser.add_argument("--origin", type=float, default=None, help="stamp [s] at which the model "
                        "starts from rest (default: 0 for sim-time stamps, else one sample before the first)")
    parser.add_argument("-o", "--output", default="fitted.yaml", metavar="FILE",
                        help="fitted scenario file (fitted.yaml); the report and figure go next "
                        "to it (.json, .png)")
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run the starts on this Dask scheduler")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument("--allow-unstable", action="store_true",
                        help="accept a scenario without a stable rest state")
    return parser


def main(argv: list[str] | None = None) -> int:
    from vibro_ros.cli import check_writable, fail, json_text, physics_period, scenario_or_exit

    args = build_parser().parse_args(argv)
    ns = argparse.Namespace(config=args.config, allow_unstable=args.allow_unstable)
    scenario = scenario_or_exit(ns)
    out = Path(args.output)
    stem = out.with_suffix("")
    json_path, png_path = Path(f"{stem}.json"), Path(f"{stem}.png")
    client = None
    try:   # every check before the fit: bad input never costs a fit
        from vibro_ros.fit.bag import read_log
        from vibro_ros.fit.names import parse_free
        from vibro_ros.fit.pipeline import FitOptions, fit
        from vibro_ros.model.geometry import rest_geometry
        free = parse_free(args.fit, scenario.params)
        period = physics_period(args.period, scenario)
        if min(args.starts, args.jobs, args.max_evaluations) < 1:
            raise ConfigError(f"--starts, --jobs and --max-evaluations must be >= 1, got "
                              f"{args.starts}, {args.jobs}, {args.max_evaluations}")
        for path, option in ((out, "--output"), (json_path, "--output (.json)"), (png_path, "--output (.png)")):
            check_writable(path, option)
        from vibro_ros.model.geometry import gravity_components
        log = read_log(args.bag, rest_height=rest_geometry(scenario.params).h, namespace=args.namespace,
                       odom=args.odom, wrench=args.wrench, pose=args.pose, imu=args.imu,
                       rotor=args.rotor_commands, use=tuple(u.strip() for u in args.use.split(",") if u.strip()),
                       gravity=gravity_components(scenario.params),
                       command_timeout=scenario.settings.command_timeout, origin=args.origin)
        if len(log.commands.rotor_t) and scenario.params.excitation.model != "unbalanced":
            raise ConfigError(f"the bag holds rotor speed commands ({args.rotor_commands}) but the "
                              f"scenario's excitation.model is {scenario.params.excitation.model!r}: "
                              "give the scenario the robot ran (excitation.model: unbalanced)")
        options = FitOptions(holdout=args.holdout, period=period, jobs=args.jobs, starts=args.starts,
                             seed=args.seed, max_evaluations=args.max_evaluations)
        from vibro_ros.fit.solve import check_log
        check_log(log, scenario.params, free, log.split_time(args.holdout))
        if args.scheduler:
            from vibro_ros.sweep import connect
            client = connect(args.scheduler)
        progress = ProgressLine(enabled=not args.quiet)
        report = fit(log, scenario.params, free, options, client=client, progress=progress)
        progress.done()
    except (VibroError, ValueError, OSError) as exc:
        fail(exc)
    finally:
        if client is not None:
            client.close()
    from vibro_ros.fit.objective import simulate
    from vibro_ros.fit.report import plot
    from vibro_ros.optimize import scenario_document
    summary = report.to_dict()
    summary["scenario"] = scenario.source
    summary["out"] = str(out) if report.converged else None
    files: dict[str, bytes | str] = {str(json_path): json_text(summary, indent=2) + "\n"}
    with tempfile.TemporaryDirectory() as tmp:
        figure = os.path.join(tmp, "fit.png")
        plot(report, log, simulate(report.params, log, report.period), figure)
        files[str(png_path)] = Path(figure).read_bytes()
    if report.converged:
        comment = (f"Written by vibro-fit from {report.source} and {scenario.source}: "
                   f"{', '.join(report.free)} fitted.\n" + report.text())
        files[str(out)] = scenario_document(report.params, scenario, comment)
    try:
        write_all(files)
    except OSError as exc:
        fail(f"cannot save the result: {exc}", code=1)
    print(json_text(summary) if args.json else report.text())
    if not report.converged:
        print(f"saved {json_path} and {png_path} (no scenario: the fit did not converge)", file=sys.stderr)
        return 1
    print(f"saved {out}, {json_path} and {png_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
