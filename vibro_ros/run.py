"""``vibro-run CONFIG --duration T``: step a scenario headless from rest.

Prints a summary (``--json``: one JSON object, strict: a figure that does not exist is null)
and optionally writes the time history as CSV (columns in vibro_ros.model.simulate.COLUMNS,
SI units, paper axes), streamed as the run goes: memory stays constant at any duration.

Exit status: 0 done; 2 bad input, refused before the run (a bad file or option, a CSV that
cannot fit on its disk); 1 the run failed (the model reached a state it does not define, or a
non-finite one): the CSV holds every row up to the failure and the summary covers them; or
the CSV could not be written while running (the summary of the whole run is still printed).
"""

from __future__ import annotations

import argparse
import csv
import math
import shutil
import sys
from pathlib import Path

import numpy as np

from vibro_ros.cli import (add_scenario_argument, check_writable, fail, json_text,
                           physics_period, positive_seconds, scenario_or_exit)
from vibro_ros.exceptions import VibroError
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
        self.error = f"cannot write --csv {self.path!r}: {exc.strerror or exc} (after {self.rows} rows)"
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
        external_force: tuple[float, float] = (0.0, 0.0)) -> tuple[RunSummary, str | None]:
    """Step ``stepper`` from its state for ``duration`` [s] under a constant ``external_force``
    = (fx, fy) [N], BLOCK periods per call (``Stepper.advance``), rows to ``sink``. Returns the
    summary of every row stepped and the model failure that ended the run early (None if it ran
    to the end); a non-finite row counts as a failure and is not kept."""
    figures = RunFigures()
    last: State = stepper.state
    emit(np.array([state_row(last)]), figures, sink)
    left, failure = int(round(duration / stepper.period)), None
    while left > 0 and failure is None:
        chunk = stepper.advance(min(BLOCK, left), external_force)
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
        left -= len(chunk)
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
        raise VibroError(f"--csv {path!r}: {rows} rows need at least {need / 1e9:.3g} GB, "
                         f"{free / 1e9:.3g} GB free on {str(parent)!r}; shorten --duration or "
                         "leave out --csv")


def json_figures(summary: RunSummary, failure: str | None) -> str:
    return json_text({**summary.as_dict(), "completed": failure is None, "failure": failure})


def text_figures(summary: RunSummary) -> str:
    d = summary.as_dict()
    shares = ", ".join(f"{k} {v:.1%}" for k, v in d.pop("mode_share").items())
    lines = [f"{key:24s} {value:.6g}" if isinstance(value, float) and math.isfinite(value)
             else f"{key:24s} {'n/a' if isinstance(value, float) else value}"
             for key, value in d.items()]
    return "\n".join(lines + [f"{'mode_share':24s} {shares}"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="vibro-run", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_argument(parser)
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time [s] (4)")
    parser.add_argument("--period", type=float, default=None,
                        help="physics period [s] (default: 1/physics_rate of the scenario)")
    parser.add_argument("--csv", metavar="FILE", help="write the time history to FILE")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    scenario = scenario_or_exit(args)
    try:   # everything refusable is refused here, before the run
        duration = positive_seconds(args.duration, "--duration")
        period = physics_period(args.period, scenario)
        if period > duration:
            raise VibroError(f"--period {period!r} s is longer than --duration {duration!r} s")
        steps = duration / period
        if steps > MAX_STEPS:
            raise VibroError(f"--duration {duration!r} s at {period!r} s per step is {steps:.3g} "
                             f"steps, more than {MAX_STEPS:.0e}")
        if args.csv:
            check_writable(args.csv, "--csv")
            check_fits(args.csv, int(round(steps)) + 2)
        stepper = Stepper(scenario.params, period)   # refuses an ill-posed scenario
    except (VibroError, ValueError, OSError) as exc:
        fail(exc)
    sink = CsvSink(args.csv) if args.csv else None
    summary, failure = run(stepper, duration, sink)
    if sink is not None:
        sink.close()
    print(json_figures(summary, failure) if args.json else text_figures(summary))
    problems = []
    if failure is not None:
        held = f"; {args.csv} holds the {sink.rows} rows up to it" if sink and not sink.error else ""
        problems.append(f"model failure {failure}{held}")
    if sink is not None and sink.error:
        problems.append(f"{sink.error}; the summary above covers "
                        + ("the run" if failure is None else "the rows up to the failure"))
    if problems:
        fail("; ".join(problems), code=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
