"""vibro-run against hostile input and failures: refusals up front, the streamed CSV, a failed
run's partial history, strict JSON. The attacks run the command as a user does (subprocess)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from vibro_ros.config import load_scenario
from vibro_ros.model import layout
from vibro_ros.model.simulate import COLUMNS, chunk_rows, simulate, state_row, summarize
from vibro_ros.model.stepper import Chunk, Stepper
from vibro_ros.run import CsvSink, run

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "config" / "default.yaml"


def vibro_run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "vibro_ros.run", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def one_line_error(out, code: int, *words: str) -> None:
    assert out.returncode == code, out.stdout + out.stderr
    assert out.stderr.startswith("error: ") and len(out.stderr.splitlines()) == 1, out.stderr
    assert "Traceback" not in out.stderr
    for word in words:
        assert word in out.stderr, out.stderr


def strict_json(text: str) -> dict:
    def refuse(token):
        raise ValueError(f"{token} is not JSON")
    return json.loads(text, parse_constant=refuse)


def failing_scenario(tmp_path: Path) -> Path:
    """The massless-feet scenario hopping (600 N vertical excitation) under a 2000 N backward
    offset: it slips backward and flies until massless feet slipping become indeterminate
    (Painleve), a state that model does not define (after ~0.34 s)."""
    text = (ROOT / "config" / "massless.yaml").read_text()
    old_x, old_y = "x: {amplitude: 100.0, omega: 30.0, phase: 0.0, offset: 0.0}", "y: {amplitude: 100.0,"
    assert old_x in text and old_y in text
    path = tmp_path / "hops.yaml"
    path.write_text(text.replace(old_x, old_x.replace("offset: 0.0", "offset: -2000.0"))
                    .replace(old_y, "y: {amplitude: 600.0,"))
    return path


def test_a_failed_run_writes_the_history_up_to_the_failure(tmp_path):
    out = vibro_run(failing_scenario(tmp_path), "--duration", "5", "--output", tmp_path / "h.csv",
                    "--json")
    one_line_error(out, 1, "model failure at t = ", f"{tmp_path / 'h.csv'} holds the ")
    summary = strict_json(out.stdout)
    assert summary["completed"] is False and summary["failure"] in out.stderr
    with open(tmp_path / "h.csv") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == COLUMNS and f"holds the {len(rows) - 1} rows" in out.stderr
    t_end = float(rows[-1][COLUMNS.index("t")])
    assert 0 < t_end < 5 and summary["duration"] == pytest.approx(t_end, abs=1e-12)
    flight = [float(r[COLUMNS.index("feet_z")]) for r in rows[1:]
              if int(float(r[COLUMNS.index("mode")])) == 3]
    assert flight and max(flight) > 0.0          # the flight is in the file: feet above ground


def test_extreme_excitation_is_refused_before_the_run(tmp_path):
    path = tmp_path / "huge.yaml"
    path.write_text("vibro_sim:\n  ros__parameters:\n    excitation:\n"
                    "      x: {offset: 1e200}\n      y: {offset: 1e200}\n")
    out = vibro_run(path, "--duration", "1", "--json", "--output", tmp_path / "h.csv")
    one_line_error(out, 2, "excitation.x", "more than the model can integrate")
    assert out.stdout == "" and not (tmp_path / "h.csv").exists()


def test_a_non_finite_state_is_a_model_failure(default_params):
    """Whatever the cause, a NaN never reaches the summary: the run stops before it."""
    real = Stepper(default_params, 1e-3)

    class Poisoned:
        """The real stepper, with vy turned NaN from t = 11 ms on."""
        period, state = real.period, real.state

        def advance(self, n, external_force):
            chunk = real.advance(n, external_force)
            data = chunk.data.copy()
            data[data[:, layout.R["t"]] > 0.0105, layout.R["vy"]] = math.nan
            return Chunk(data, chunk.outcome)

    summary, failure = run(Poisoned(), 1.0)
    assert failure.startswith("at t = 0.011000000 s: non-finite state (vy)")
    assert summary.duration == pytest.approx(0.010) and math.isfinite(summary.max_abs_vy)


def test_chunk_rows_are_the_state_rows(default_params):
    """The streamed CSV rows (Stepper.advance, whole chunks) are the same bits as the rows of
    each period's State: hopping on the default device, feet in flight and landing."""
    p = default_params.with_excitation(y_amplitude=300.0)
    one, many = Stepper(p, 1e-3), Stepper(p, 1e-3)
    by_step = np.array([state_row(one.step()) for _ in range(1500)])
    by_chunk = np.concatenate([chunk_rows(many.advance(500)) for _ in range(3)])
    np.testing.assert_array_equal(by_chunk, by_step)
    assert (by_step[:, COLUMNS.index("mode")] == 3).any()


def test_streaming_keeps_memory_flat_and_matches_the_in_memory_summary(default_params, tmp_path,
                                                                       monkeypatch):
    """With blocks of 50 rows, 3 s (60 blocks) peak well below the full history (row tuples of
    3 s are ~2.9 MB; what is measured, 0.25-0.6 MB, is the stepper's and the garbage
    collector's working set); the figures are the same bits as summarize() of that history."""
    monkeypatch.setattr("vibro_ros.run.BLOCK", 50)
    sink = CsvSink(str(tmp_path / "h.csv"))
    tracemalloc.start()
    summary, failure = run(Stepper(default_params, 1e-3), 3.0, sink)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    sink.close()
    assert failure is None and sink.rows == 3001 and sink.error is None
    assert peak < 1_200_000, peak                    # 2x above the measured, 2.4x below history
    assert summary == summarize(simulate(default_params, 3.0))


@pytest.mark.parametrize("args,words", [
    (["--period", "0"], ["--period must be a finite number of seconds > 0"]),
    (["--period", "nan"], ["--period"]),
    (["--period", "5", "--duration", "1"], ["--period 5.0 s is longer than --duration"]),
    (["--duration", "inf"], ["--duration"]),
    (["--duration", "1e300", "--period", "1e-300"], ["steps, more than"]),
    (["--duration", "1e7", "--output", "big.csv"], ["--output 'big.csv'", "rows need at least",
                                                 "GB free"]),
    (["--output", "no/such/dir/h.csv"], ["the directory 'no/such/dir' does not exist"]),
])
def test_bad_options_are_refused_before_the_run(tmp_path, args, words):
    out = vibro_run(DEFAULT, *args, cwd=tmp_path)
    one_line_error(out, 2, *words)
    assert list(tmp_path.iterdir()) == []            # nothing written, nothing truncated


def test_an_existing_csv_survives_a_refused_run(tmp_path):
    old = tmp_path / "h.csv"
    old.write_text("precious\n")
    one_line_error(vibro_run(DEFAULT, "--period", "0", "--output", old), 2, "--period")
    assert old.read_text() == "precious\n"


def test_binary_scenario_file_is_one_line(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    one_line_error(vibro_run(path), 2, "not a text (UTF-8) file")


def test_a_full_disk_keeps_the_summary(tmp_path):
    """--csv /dev/full: every write fails; the run and its summary are not lost."""
    out = vibro_run(DEFAULT, "--duration", "2", "--output", "/dev/full", "--json")
    one_line_error(out, 1, "cannot write --output '/dev/full': No space left on device",
                   "the summary above covers the run")
    summary = strict_json(out.stdout)
    assert summary["completed"] is True and summary["duration"] == pytest.approx(2.0)
    reference = summarize(simulate(load_scenario(DEFAULT).params, 2.0))
    assert summary["average_speed"] == reference.average_speed


def test_flight_can_be_audited_from_the_csv_alone(tmp_path):
    """The device hopping (300 N vertical): the file holds the feet's vertical state, and its
    height and velocity agree (per step, height change = trapezoid of the velocity within
    1e-5 m; measured 1.7e-6 m with 1.3 mm steps)."""
    path = tmp_path / "hop.yaml"
    text = DEFAULT.read_text()
    old_y = "y: {amplitude: 100.0,"
    assert old_y in text
    path.write_text(text.replace(old_y, "y: {amplitude: 300.0,"))
    out = vibro_run(path, "--duration", "3", "--output", tmp_path / "h.csv")
    assert out.returncode == 0, out.stderr
    with open(tmp_path / "h.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:len(COLUMNS)] == list(COLUMNS)
    data = np.array(rows[1:], dtype=float)
    col = {name: data[:, i] for i, name in enumerate(rows[0])}
    flight = col["mode"] == 3
    assert flight.sum() > 100 and (col["feet_z"][flight] > 0).all()
    assert (col["feet_z"][~flight] == 0).all() and (col["feet_vz"][~flight] == 0).all()
    both = flight[1:] & flight[:-1]
    dt = np.diff(col["t"])
    trapezoid = 0.5 * (col["feet_vz"][1:] + col["feet_vz"][:-1]) * dt
    assert np.max(np.abs(np.diff(col["feet_z"]) - trapezoid)[both]) < 1e-5
    assert {"body_normal_force", "body_contact", "leg1_stop", "leg2_stop", "stop_loss",
            "ground_loss"} <= set(col)


def run_json(*args, cwd=ROOT):
    out = vibro_run(*args, "--json", cwd=cwd)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_a_parameter_override_is_the_run_of_the_changed_scenario(default_params):
    """-p NAME=VALUE (vibro-sweep's names) runs what the changed parameter set gives."""
    got = run_json(DEFAULT, "--duration", "1", "-p", "omega=25", "-p", "k1=12000")
    changed = dataclasses.replace(default_params.with_excitation(omega=25.0), k1=12000.0)
    want = summarize(simulate(changed, 1.0))
    assert got["average_speed"] == want.average_speed
    assert got["average_speed"] != summarize(simulate(default_params, 1.0)).average_speed


def test_an_initial_state_and_a_constant_force_are_applied(default_params, tmp_path):
    """--initial starts from Stepper.reset's state; --force FX,FY is simulate()'s external
    force."""
    run_json(DEFAULT, "--duration", "0.1", "--initial", "vx=0.3", "--initial", "y=-0.001",
             "-o", tmp_path / "h.csv")
    with open(tmp_path / "h.csv") as fh:
        rows = list(csv.DictReader(fh))
    stepper = Stepper(default_params, 1e-3)
    stepper.reset(vx=0.3, y=-0.001)
    assert [float(rows[0][k]) for k in COLUMNS] == list(state_row(stepper.state))
    assert float(rows[0]["vx"]) == 0.3 and float(rows[0]["y"]) == -0.001
    pushed = run_json(DEFAULT, "--duration", "1", "--force", "40,-10")
    want = summarize(simulate(default_params, 1.0, external_force=(40.0, -10.0)))
    assert pushed["average_speed"] == want.average_speed


def test_a_force_program_is_held_from_each_row_on(default_params, tmp_path):
    """A CSV force program = the same run stepped by hand with the force switched at t."""
    program = tmp_path / "force.csv"
    program.write_text("t,fx,fy\n0.2,50,0\n0.5,-20,10\n")
    got = run_json(DEFAULT, "--duration", "1", "--force", program, "-o", tmp_path / "h.csv")
    stepper = Stepper(default_params, 1e-3)
    rows = [state_row(stepper.state)]
    for k in range(1000):
        force = (0.0, 0.0) if k < 200 else (50.0, 0.0) if k < 500 else (-20.0, 10.0)
        rows.append(state_row(stepper.step(force)))
    with open(tmp_path / "h.csv") as fh:
        written = np.array([[float(v) for v in row] for row in list(csv.reader(fh))[1:]])
    np.testing.assert_array_equal(written, np.array(rows))
    assert got["completed"]


@pytest.mark.parametrize("args,words", [
    (["-p", "k1=1:2:3"], ["NAME=VALUE"]),
    (["-p", "bogus=1"], ["unknown sweep parameter 'bogus'"]),
    (["-p", "k1=-5"], ["k1"]),
    (["--initial", "z=1"], ["--initial 'z=1'", "x, y, vx, vy"]),
    (["--initial", "y=1"], ["no ground contact"]),
    (["--force", "1e300,0"], ["--force", "limit"]),
    (["--force", "nope.csv"], ["neither FX,FY nor a CSV file"]),
])
def test_bad_run_inputs_are_one_line_and_exit_2(tmp_path, args, words):
    one_line_error(vibro_run(DEFAULT, "--duration", "0.1", *args, cwd=tmp_path), 2, *words)


def test_a_bad_force_csv_names_its_line(tmp_path):
    program = tmp_path / "f.csv"
    program.write_text("t,fx,fy\n0.5,1,2\n0.2,1,2\n")
    one_line_error(vibro_run(DEFAULT, "--force", program), 2, "line 3", "later than the row")
