"""``vibro-sweep CONFIG -p NAME=SPEC ...``: speed maps over a grid of parameters.

Every grid point (a "lane") is the base scenario with the swept parameters changed; all lanes
run at once in the batch stepper (vibro_ros.model.batch), in chunks, from rest for
``--duration`` seconds; the figures are measured after ``--transient``. Results go to a CSV
(one row per lane) and, for one or two swept parameters, to a PNG of the mean speed, the
vertical amplitude and the detachment (line plots, or heat maps).

SPEC: ``START:STOP:NUM`` (evenly spaced), ``START:STOP:NUM:log`` (geometric), or a list
``V1,V2,...``; values may use ``pi`` (``-pi:pi:25``). NAME: a model parameter as in
``params_to_flat`` (``k1``, ``mu_s``, ``excitation.x.omega``, ...) or an alias (see
``--list``): the excitation's ``x_omega``, ``y_amplitude``, ... (one axis) and ``omega``,
``amplitude``, ``phase``, ``offset`` (both axes) as in ``Params.with_excitation``, ``freq_hz``,
``phase_shift`` (phase of F1y minus phase of F1x), ``force``/``force_angle`` (amplitude norm
and direction of (F1x, F1y) amplitudes), ``c`` (c1 and c2).

A lane whose parameter combination is invalid (mu_k > mu_s, no stable rest state, a run the
model cannot continue) is reported in the CSV (``valid`` = False, ``status`` says why); bad
input (an unknown name, an empty range, a value outside its range) stops with an error that
names it. ``--scheduler ADDRESS`` runs the chunks on a Dask cluster; the results are the same
bits as a local run.
"""

from __future__ import annotations

import sys

import numpy as np

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail,
                           physics_period, positive_seconds, scenario_or_exit, tool_main,
                           tool_parser)
from vibro_ros.exceptions import VibroError
from vibro_ros.sweep.axes import check_axes, parse_axis
from vibro_ros.sweep.names import known_names, targets
from vibro_ros.sweep.plot import plot
from vibro_ros.sweep.progress import Progress
from vibro_ros.sweep.runner import CHUNK, check_run, connect, sweep
from vibro_ros.sweep.table import write_csv


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = tool_parser("vibro-sweep", __doc__, raw=True)
    add_scenario_argument(parser)
    parser.add_argument("-p", "--param", action="append", default=[], metavar="NAME=SPEC",
                        help="a swept parameter (repeat for a grid)")
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time per lane [s] (4)")
    parser.add_argument("--transient", type=float, default=1.0,
                        help="time before the figures are measured [s] (1)")
    parser.add_argument("--period", type=float, default=None,
                        help="physics period [s] (default: 1/physics_rate of the scenario)")
    add_output(parser, "results file, CSV (sweep.csv)", default="sweep.csv", old=("--csv",))
    parser.add_argument("--plot", default=None, help="PNG path (default: the CSV's name, .png)")
    parser.add_argument("--no-plot", action="store_true", help="write no PNG")
    parser.add_argument("--chunk", type=int, default=CHUNK, help=f"lanes per batch / Dask task ({CHUNK})")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run the chunks on this Dask scheduler")
    parser.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                        help="seconds to wait for the Dask scheduler (10)")
    parser.add_argument("--list", action="store_true", help="list the parameter names and exit")
    if "--list" in (sys.argv[1:] if argv is None else argv):   # needs no scenario
        for name in known_names():
            print(f"{name:28s} sets {', '.join(targets(name))}")
        return 0
    args = parser.parse_args(argv)
    scenario = scenario_or_exit(args)
    client = None
    try:   # every check before any work: a bad option never costs a sweep
        axes = [parse_axis(spec) for spec in args.param]
        check_axes(axes)
        period = physics_period(args.period, scenario)
        check_run(args.duration, args.transient, period, args.chunk)
        check_writable(args.output, "--output")
        plot_path = None if args.no_plot or len(axes) > 2 else (
            args.plot or args.output.rsplit(".", 1)[0] + ".png")
        if plot_path:
            check_writable(plot_path, "--plot")
        if args.scheduler:
            client = connect(args.scheduler, positive_seconds(args.connect_timeout,
                                                              "--connect-timeout"))
        result = sweep(scenario.params, axes, args.duration, args.transient, period=period,
                       chunk=args.chunk, client=client, progress=Progress(enabled=not args.quiet))
    except (VibroError, ValueError, OSError) as exc:
        fail(exc)
    finally:
        if client is not None:
            client.close()
    problems = []
    try:
        write_csv(result, args.output)
    except OSError as exc:
        problems.append(f"cannot write --output {args.output!r}: {exc.strerror or exc}")
    valid = result["valid"].astype(bool)
    print(f"{len(valid)} lanes ({int((~valid).sum())} invalid)"
          + ("" if problems else f" -> {args.output}"))
    if valid.any():
        speed = np.where(valid, result["mean_speed"], -np.inf)
        best = int(np.argmax(speed))
        point = ", ".join(f"{a.name} = {result[a.name][best]:.6g}" for a in axes)
        print(f"fastest: {speed[best]:.4f} m/s at {point}; detached in "
              f"{int(result['detached'][valid].sum())} of {int(valid.sum())} valid lanes")
    if len(axes) > 2 and not args.no_plot:
        print("no plot: more than two swept parameters (the CSV has them all)")
    elif plot_path:
        try:
            print(f"plot -> {plot(result, plot_path)}")
        except OSError as exc:
            problems.append(f"cannot write --plot {plot_path!r}: {exc.strerror or exc}")
    if problems:       # the figures above are printed; only these files are missing
        fail("; ".join(problems), code=1)
    return 0

if __name__ == "__main__":
    sys.exit(main())
