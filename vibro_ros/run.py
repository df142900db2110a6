"""``vibro-run CONFIG --duration T``: step a scenario headless, from rest or a given state.

Prints a summary (``--json``: one JSON object, strict: a figure that does not exist is null)
and optionally writes the time history as CSV (``-o FILE``; columns in
vibro_ros.model.simulate.COLUMNS, SI units, paper axes), streamed as the run goes: memory
stays constant at any duration.

  -p NAME=VALUE       change a parameter of the scenario (vibro-sweep's names: k1, mu_s,
                      excitation.x.omega, omega, phase_shift, force, ...), repeatable
  --initial NAME=V    start from a body offset x, y [m] or velocity vx, vy [m/s] (the feet at
                      rest), repeatable; default: the rest state
  --force FX,FY       a constant external force on the body [N] (forward, up), added to the
                      scenario's generator; or --force FILE.csv with the header t,fx,fy: each
                      row's force held from its time t [s] on (none before the first row)

Exit status: 0 done; 2 bad input, refused before the run (a bad file or option, a CSV that
cannot fit on its disk); 1 the run failed (the model reached a state it does not define, or a
non-finite one): the CSV holds every row up to the failure and the summary covers them; or
the CSV could not be written while running (the summary of the whole run is still printed).
"""

from __future__ import annotations

import csv
import math
import shutil
import sys
from pathlib import Path

import numpy as np

from vibro_ros.cli import (add_output, add_scenario_argument, check_writable, fail, json_text,
                           physics_period, positive_seconds, scenario_or_exit, tool_main,
                           tool_parser)
from vibro_ros.exceptions import VibroError
from vibro_ros.run_inputs import ForceProgram, force_program, initial_state, with_overrides
from vibro_ros.model.simulate import COLUMNS, RunFigures, RunSummary, chunk_rows, state_row
from vibro_ros.model.state import State
from vibro_ros.model.stepper import Stepper, state_from_row

BLOCK = 1000              # periods per advance, rows per write and per figures update
CSV_ROW_BYTES = 200       # a CSV row is at least this long (~470 bytes in motion, 150 at rest)
MAX_STEPS = 10 ** 12      # beyond this a run would not end in any reasonable time


class CsvSink:
    """Rows to a CSV file as they come; a write error is kept (``error``), not raised, so the
    run goes on and its summary is not lost."""

    def __init__(self, path: str) -> None:
        self.path, self.rows, self.error = path, 0, None
        self._fh = None
        try:
            self._fh = open(path, "w", newline="")
            self._writer = csv.writer(self._fh)
            self._writer.writerow(COLUMNS)
        except OSError as exc:
            self._fail(exc)

    def _fail(self, exc: OSError) -> None:
        self.error = f"cannot write --output {self.path!r}: {exc.strerror or exc} (after {self.rows} rows)"
        if self._fh is not None:
            try:
                self._fh.close()
            except OSError:
                pass
            self._fh = None

    def write(self, block: np.ndarray) -> None:
        if self._fh is None:
            return
        try:
            self._writer.writerows(block.tolist())
            self._fh.flush()
            self.rows += len(block)
        except OSError as exc:
            self._fail(exc)

    def close(self) -> None:
        if self._fh is not None:
            try:
                self._fh.close()
            except OSError as exc:
                self._fail(exc)
            self._fh = None


def run(stepper: Stepper, duration: float, sink: CsvSink | None = None,
        force: ForceProgram | None = None) -> tuple[RunSummary, str | None]:
    """Step ``stepper`` from its state for ``duration`` [s] under the external ``force``
    program (None: no external force), at most BLOCK periods per call (``Stepper.advance``,
    split where the force changes), rows to ``sink``. Returns the summary of every row
    stepped and the model failure that ended the run early (None if it ran to the end); a
    non-finite row counts as a failure and is not kept."""
    figures = RunFigures()
    last: State = stepper.state
    emit(np.array([state_row(last)]), figures, sink)
    total = int(round(duration / stepper.period))
    done, failure = 0, None
    while done < total and failure is None:
        external, change = (0.0, 0.0), None
        if force is not None:
            external, change = force.at(done)
        n = min(BLOCK, total - done, (change - done) if change is not None else BLOCK)
        chunk = stepper.advance(n, external)
        rows = chunk_rows(chunk)
        finite = np.isfinite(rows).all(axis=1)
        if not finite.all():
            k = int(np.argmin(finite))
            bad = [COLUMNS[j] for j in np.flatnonzero(~np.isfinite(rows[k]))]
            failure = f"at t = {rows[k, 0]:.9f} s: non-finite state ({', '.join(bad)})"
            rows, data = rows[:k], chunk.data[:k]
        else:
            data = chunk.data
            if not chunk.outcome.ok:
                failure = chunk.outcome.message
        if len(data):
            last = state_from_row(data[-1])
        emit(rows, figures, sink)
        done += len(chunk)
        if len(chunk) == 0:
            break
    return figures.summary(last), failure


def emit(rows: np.ndarray, figures: RunFigures, sink: CsvSink | None) -> None:
    if len(rows):
        figures.add(rows)
        if sink is not None:
            sink.write(rows)


def check_fits(path: str, rows: int) -> None:
    """Refuse up front a CSV that cannot fit on its disk."""
    parent = Path(path).parent if str(Path(path).parent) else Path(".")
    need = rows * CSV_ROW_BYTES
    free = shutil.disk_usage(parent).free
    if need > free:
        raise VibroError(f"--output {path!r}: {rows} rows need at least {need / 1e9:.3g} GB, "
                         f"{free / 1e9:.3g} GB free on {str(parent)!r}; shorten --duration or "
                         "leave out --output")


def json_figures(summary: RunSummary, failure: str | None) -> str:
    return json_text({**summary.as_dict(), "completed": failure is None, "failure": failure})


def text_figures(summary: RunSummary) -> str:
    d = summary.as_dict()
    shares = ", ".join(f"{k} {v:.1%}" for k, v in d.pop("mode_share").items())
    lines = [f"{key:24s} {value:.6g}" if isinstance(value, float) and math.isfinite(value)
             else f"{key:24s} {'n/a' if isinstance(value, float) else value}"
             for key, value in d.items()]
    return "\n".join(lines + [f"{'mode_share':24s} {shares}"])


@tool_main
def main(argv: list[str] | None = None) -> int:
    parser = tool_parser("vibro-run", __doc__, raw=True)
    add_scenario_argument(parser)
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s] (4)")
    parser.add_argument("--period", type=float, default=None,
                        help="physics period [s] (default: 1/physics_rate of the scenario)")
    parser.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                        help="change a parameter (vibro-sweep's names), repeatable")
    parser.add_argument("--initial", action="append", default=[], metavar="NAME=VALUE",
                        help="initial body offset x, y [m] / velocity vx, vy [m/s], repeatable")
    parser.add_argument("--force", metavar="FX,FY|FILE.csv",
                        help="external force on the body [N]: constant, or a t,fx,fy CSV")
    add_output(parser, "write the time history to FILE (CSV)", old=("--csv",))
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    scenario = scenario_or_exit(args)
    try:   # everything refusable is refused here, before the run
        params = with_overrides(scenario.params, args.param)
        initial = initial_state(args.initial)
        duration = positive_seconds(args.duration, "--duration")
        period = physics_period(args.period, scenario)
        if period > duration:
            raise VibroError(f"--period {period!r} s is longer than --duration {duration!r} s")
        steps = duration / period
        if steps > MAX_STEPS:
            raise VibroError(f"--duration {duration!r} s at {period!r} s per step is {steps:.3g} "
                             f"steps, more than {MAX_STEPS:.0e}")
        force = force_program(args.force, params, period)
        if args.output:
            check_writable(args.output, "--output")
            check_fits(args.output, int(round(steps)) + 2)
        stepper = Stepper(params, period)   # refuses an ill-posed scenario
        if initial:
            stepper.reset(**initial)          # refuses a state without ground contact
    except (VibroError, ValueError, OSError) as exc:
        fail(exc)
    sink = CsvSink(args.output) if args.output else None
    summary, failure = run(stepper, duration, sink, force)
    if sink is not None:
        sink.close()
    print(json_figures(summary, failure) if args.json else text_figures(summary))
    problems = []
    if failure is not None:
        held = f"; {args.output} holds the {sink.rows} rows up to it" if sink and not sink.error else ""
        problems.append(f"model failure {failure}{held}")
    if sink is not None and sink.error:
        problems.append(f"{sink.error}; the summary above covers "
                        + ("the run" if failure is None else "the rows up to the failure"))
    if problems:
        fail("; ".join(problems), code=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
