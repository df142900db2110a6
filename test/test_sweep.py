"""vibro-sweep: grid input, lane building, results, CLI, and the Dask path on loopback."""

import math
from pathlib import Path

import numpy as np
import pytest

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.params import Params
from vibro_ros.sweep import (Axis, apply, check_axes, main, parse_axis, read_csv, sweep,
                             write_csv)

BASE = Params()
CONFIG = "config/default.yaml"
ROOT = Path(__file__).resolve().parents[1]


def test_axis_specs():
    assert parse_axis("omega=10:30:3").values == (10.0, 20.0, 30.0)
    assert parse_axis("k1 = 1e3:1e5:3:log").values == pytest.approx((1e3, 1e4, 1e5))
    assert parse_axis("phase_shift=-pi:pi:3").values == pytest.approx((-math.pi, 0.0, math.pi))
    assert parse_axis("mu_s=0.5,0.6, 0.8").values == (0.5, 0.6, 0.8)
    assert parse_axis("excitation.x.amplitude=-pi/2").values == (-math.pi / 2,)


@pytest.mark.parametrize("spec,match", [
    ("omgea=10:20:3", "unknown sweep parameter 'omgea'"),
    ("omega=10:20:0", "'omega': empty range"),
    ("omega=", "'omega': empty range"),
    ("omega=,", "'omega': empty range"),
    ("omega=10:20:2.5", "NUM '2.5'"),
    ("omega=10:abc:3", "'abc' is not a number"),
    ("omega=10:20", "must be START:STOP:NUM"),
    ("k1=-5", "'k1' = -5 is outside the range"),
    ("mu_s=0", "'mu_s' = 0 is outside"),
    ("omega=-1,2", "'omega' = -1 must be >= 0"),
    ("k2=0:1e4:3:log", "log range needs positive ends"),
    ("omega 10:20:3", "must look like NAME="),
    ("omega=1e400", "not finite"),
    ("omega=" + "1," * 1_000_001, "1000001 values, more than the 1000000 lanes"),
    ("omega=1:2:99999999999", "99999999999 values, more than"),
    ("omega=1:2:" + "9" * 5000, "NUM '999"),
])
def test_bad_axis_specs_name_the_problem(spec, match):
    with pytest.raises(ConfigError, match=match):
        parse_axis(spec)


def test_conflicting_axes():
    with pytest.raises(ConfigError, match="'omega' and 'excitation.x.omega' both set"):
        check_axes([parse_axis("omega=10,20"), parse_axis("excitation.x.omega=5")])
    with pytest.raises(ConfigError, match="nothing to sweep"):
        check_axes([])
    check_axes([parse_axis("force=10,20"), parse_axis("force_angle=0,1")])  # a pair: fine


def test_aliases():
    p = apply(BASE, {"phase_shift": 0.5, "freq_hz": 5.0, "c": 20.0})
    assert p.excitation.y.phase == pytest.approx(p.excitation.x.phase + 0.5)
    assert p.excitation.x.omega == p.excitation.y.omega == pytest.approx(10 * math.pi)
    assert p.c1 == p.c2 == 20.0
    q = apply(BASE, {"force": 200.0, "force_angle": math.pi / 6})
    assert (q.excitation.x.amplitude, q.excitation.y.amplitude) == pytest.approx((200 * math.cos(math.pi / 6), 100.0))
    r = apply(BASE, {"force": 50.0})       # direction kept from the base (45 degrees)
    assert r.excitation.x.amplitude == pytest.approx(50 / math.sqrt(2))
    # The excitation's names are the model's (Params.with_excitation).
    assert apply(BASE, {"omega": 25.0, "y_offset": -3.0}) == BASE.with_excitation(omega=25.0, y_offset=-3.0)
    with pytest.raises(ConfigError, match="mu_k"):
        apply(BASE, {"mu_k": 0.9})


def test_sweep_reports_invalid_lanes_and_matches_the_batch_stepper(tmp_path):
    axes = [parse_axis("k1=0,1e4"), parse_axis("mu_k=0.5,0.7")]
    res = sweep(BASE, axes, duration=1.0, transient=0.3)
    assert res["lane"].tolist() == [0, 1, 2, 3]
    assert res.grid("valid").tolist() == [[False, False], [True, False]]
    status = res.grid("status")
    assert "no stable rest state" in status[0, 0]            # k1 = 0: the paper's set
    assert "exceeds 'mu_s'" in status[1, 1] and status[1, 1].startswith("invalid parameters")
    ref = BatchStepper([BASE]).run(1.0, 0.3)
    assert res.grid("mean_speed")[1, 0] == ref.mean_speed[0]
    assert res.grid("f2_hz")[1, 0] == pytest.approx(5.446, abs=1e-3)
    path = tmp_path / "s.csv"
    write_csv(res, str(path))
    back = read_csv(str(path))
    assert back["valid"].tolist() == [False, False, True, False]
    assert back["mean_speed"][2] == res["mean_speed"][2]       # repr round-trips the bits
    assert np.isnan(back["mean_speed"][0]) and "no stable rest state" in back["status"][0]


def test_cli_writes_csv_and_plot(tmp_path, capsys):
    csv_path = tmp_path / "grid.csv"
    rc = main([CONFIG, "-p", "omega=25,35", "-p", "phase_shift=0,pi/2", "--duration", "1",
               "--transient", "0.3", "--output", str(csv_path), "--quiet"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "4 lanes (0 invalid)" in out and "fastest:" in out
    assert (tmp_path / "grid.png").stat().st_size > 10_000
    table = read_csv(str(csv_path))
    assert table["omega"].tolist() == [25.0, 25.0, 35.0, 35.0]
    assert table["phase_shift"].tolist() == pytest.approx([0, math.pi / 2] * 2)
    rc = main([CONFIG, "-p", "omega=30", "--duration", "0.5", "--transient", "0.1",
               "--output", str(tmp_path / "one.csv"), "--no-plot"])
    assert rc == 0 and not (tmp_path / "one.png").exists()
    assert "sweep: [" in capsys.readouterr().err              # the progress bar


@pytest.mark.parametrize("args,match", [
    (["-p", "stiffness=1:2:3"], "unknown sweep parameter 'stiffness'"),
    (["-p", "omega=1:2:0"], "empty range"),
    (["-p", "k2=-1"], "'k2' = -1 is outside"),
    ([], "nothing to sweep"),
    (["-p", "omega=30", "--transient", "5"], "transient"),
])
def test_cli_bad_input_exits_with_the_name(tmp_path, capsys, args, match):
    with pytest.raises(SystemExit) as exc:
        main([CONFIG, "--output", str(tmp_path / "x.csv"), "--quiet", *args])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    # Loopback only: a TCP scheduler on 127.0.0.1, the worker threads in this process.
    cluster = distributed.LocalCluster(host="127.0.0.1", protocol="tcp", n_workers=1,
                                       threads_per_worker=2, processes=False,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def test_dask_sweep_is_identical_to_local(dask_client):
    axes = [parse_axis("omega=20:40:3"), parse_axis("y_amplitude=100,250")]   # 250 N: some flight
    local = sweep(BASE, axes, duration=1.0, transient=0.2)
    remote = sweep(BASE, axes, duration=1.0, transient=0.2, chunk=2, client=dask_client)
    assert list(local.columns) == list(remote.columns)
    for name, col in local.columns.items():
        np.testing.assert_array_equal(remote.columns[name], col, err_msg=name)
    assert local["valid"].all()


def test_cli_on_a_dask_scheduler(dask_client, tmp_path, capsys):
    address = dask_client.scheduler.address
    assert address.startswith("tcp://127.0.0.1:")
    a, b = tmp_path / "local.csv", tmp_path / "dask.csv"
    common = [CONFIG, "-p", "omega=25,30,35", "--duration", "0.8", "--transient", "0.2",
              "--quiet", "--no-plot"]
    assert main(common + ["--output", str(a)]) == 0
    assert main(common + ["--output", str(b), "--scheduler", address, "--chunk", "1"]) == 0
    assert a.read_text() == b.read_text()


def test_unreachable_scheduler_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main([CONFIG, "-p", "omega=30", "--output", str(tmp_path / "x.csv"), "--quiet",
              "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"])
    assert "cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'" in capsys.readouterr().err


def test_list_names(capsys):
    assert main(["--list"]) == 0
    out = capsys.readouterr().out
    assert "phase_shift" in out and "excitation.y.phase" in out and "k1" in out


def test_axis_label_units():
    assert Axis("omega", (1.0,)).label == "omega [rad/s]"
    assert Axis("excitation.x.phase", (1.0,)).label == "excitation.x.phase"


def sweep_process(tmp_path, *args):
    """``python -m vibro_ros.sweep`` as a user runs it, under a 4 GiB address-space limit so an
    allocation that the lane cap should have prevented fails the test instead of the machine."""
    import resource
    import subprocess
    import sys

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
    return subprocess.run([sys.executable, "-m", "vibro_ros.sweep", str(ROOT / CONFIG),
                           "--quiet", "--duration", "0.2", "--transient", "0.1", *args],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          preexec_fn=limit)


@pytest.mark.parametrize("args,match", [
    (["-p", "omega=1:2:10000000000"], "10000000000 values, more than the 1000000 lanes"),
    (["-p", "omega=1:2:1001", "-p", "k1=1e3:1e4:1001"], "the grid has 1002001 lanes"),
    (["-p", "omega=" + "9" * 400], "is too long for a number (400 characters"),
    (["-p", "omega=" + "-" * 5000 + "1"], "is too long for a number (5001 characters"),
    (["-p", "omega=" + "(" * 49 + "-1" + ")" * 49], "'omega' = -1 must be >= 0"),
    (["-p", "omega=30", "--plot", "missing/dir/map.png"], "--plot 'missing/dir/map.png': the "
                                                          "directory 'missing/dir' does not exist"),
    (["-p", "omega=30", "--output", "nodir/s.csv"], "the directory 'nodir' does not exist"),
    (["-p", "omega=30", "--period", "nan"], "--period must be a finite number of seconds > 0"),
    (["-p", "omega=30", "--period", "0"], "--period must be a finite number of seconds > 0"),
    (["-p", "omega=30", "--period", "1"], "period must be in (0, duration]"),
    (["-p", "omega=30", "--duration", "nan"], "duration must be > 0 s"),
    (["-p", "omega=30", "--chunk", "0"], "chunk must be a whole number >= 1"),
    (["-p", "omega=30", "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "nan"],
     "--connect-timeout must be a finite number of seconds > 0"),
])
def test_hostile_cli_input_is_one_line_and_exit_2_before_any_work(tmp_path, args, match):
    out = sweep_process(tmp_path, *args)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith("error: ") and len(out.stderr.splitlines()) == 1, out.stderr
    assert match in out.stderr
    assert list(tmp_path.iterdir()) == []              # no CSV, no PNG: nothing was started


def test_an_unwritable_plot_after_the_sweep_keeps_the_csv_and_figures(tmp_path):
    """A write that fails at the end (here: the PNG onto a full device) loses nothing else."""
    out = sweep_process(tmp_path, "-p", "omega=25,35", "--output", "s.csv", "--plot", "/dev/full")
    assert out.returncode == 1 and "cannot write --plot '/dev/full'" in out.stderr
    assert "2 lanes (0 invalid) -> s.csv" in out.stdout and "fastest:" in out.stdout
    assert read_csv(str(tmp_path / "s.csv"))["omega"].tolist() == [25.0, 35.0]
