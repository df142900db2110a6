"""``vibro-fit``: a fitted scenario the sim loads as it is, the report (text, JSON, figure), and
bad input refused with one line and exit 2 before anything is written."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import REPO_ROOT, SAMPLE

from vibro_ros.config import load_scenario
from vibro_ros.fit.bagwrite import write_bag
from vibro_ros.fit.cli import main, write_all
from vibro_ros.fit.synth import model_log
from vibro_ros.model import Params
from vibro_ros.model.geometry import rest_geometry

CONFIG = str(REPO_ROOT / "config" / "default.yaml")
H = rest_geometry(Params()).h


def run(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    return exc.value.code, capsys.readouterr()


@pytest.fixture(scope="module")
def robot_bag(tmp_path_factory):
    """A noisy log of a robot whose legs differ from the scenario's, written as a bag."""
    path = tmp_path_factory.mktemp("robot") / "run"
    write_bag(model_log(Params().replace(k2=2.7e4, c2=58.0), 6.0, seed=4), path, rest_height=H)
    return path


def test_fit_writes_a_scenario_the_sim_loads_and_a_report(tmp_path, robot_bag, capsys, ros_context):
    out = tmp_path / "fitted.yaml"
    assert main([str(robot_bag), "--config", CONFIG, "--fit", "k2,c2,ground_stiffness", "--output", str(out),
                 "--starts", "1", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "converged" in text and "ground_stiffness" in text and "not identifiable" in text
    scenario = load_scenario(out)
    assert scenario.params.k2 == pytest.approx(2.7e4, rel=0.01)
    assert scenario.params.c2 == pytest.approx(58.0, rel=0.05)
    assert scenario.params.ground_stiffness == Params().ground_stiffness   # not made up
    report = json.loads((tmp_path / "fitted.json").read_text())
    k2 = report["parameters"]["k2"]
    assert k2["ci95"][0] <= 2.7e4 <= k2["ci95"][1] and report["converged"]
    assert report["parameters"]["ground_stiffness"]["ci95"] == [None, None]
    assert report["unidentifiable"] == ["ground_stiffness"]
    assert abs(report["held_out"]["speed_error"]) < 0.02
    assert (tmp_path / "fitted.png").read_bytes()[:4] == b"\x89PNG"
    # The sim runs it as it is.
    from rclpy.parameter import Parameter
    from vibro_ros.ros.sim_node import VibroSim
    node = VibroSim(run_timer=False, context=ros_context, scenario=scenario,
                    parameter_overrides=[Parameter("real_time_factor", value=0.0)])
    try:
        assert node.stepper.params.k2 == scenario.params.k2
        node.advance(0.2)
        assert node.loop.fault is None
    finally:
        node.close()
        node.destroy_node()


def test_json_on_stdout(tmp_path, capsys):
    out = tmp_path / "f.yaml"
    assert main([str(SAMPLE), "--config", CONFIG, "--fit", "c2", "--output", str(out), "--json",
                 "--starts", "1", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["parameters"]["c2"]["value"] == pytest.approx(50.0, rel=1e-6)
    assert report["out"] == str(out)


@pytest.mark.parametrize("args, message", [
    (["--fit", "k3"], "unknown parameter 'k3'"),
    (["--fit", "g"], "'g' is read-only"),
    (["--fit", "k1", "--holdout", "1.5"], "--holdout"),
    (["--fit", "k1", "--odom", "pose"], "has no /pose (nav_msgs/msg/Odometry)"),
    (["--fit", "k1", "--starts", "0"], "--starts"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, args, message):
    code, cap = run(capsys, SAMPLE, "--config", CONFIG, "--output", tmp_path / "f.yaml", *args)
    assert code == 2
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0], cap.err
    assert list(tmp_path.iterdir()) == []


def test_a_log_too_short_and_a_path_that_is_not_a_bag(tmp_path, capsys):
    short = tmp_path / "short"
    write_bag(model_log(Params(), 0.5, seed=1), short, rest_height=H)
    code, cap = run(capsys, short, "--config", CONFIG, "--fit", "k1,k2,c2", "--output", tmp_path / "o" / "f.yaml")
    assert code == 2 and "directory" in cap.err   # the output folder is checked first
    (tmp_path / "o").mkdir()
    code, cap = run(capsys, short, "--config", CONFIG, "--fit", "k1,k2,c2", "--output", tmp_path / "o" / "f.yaml")
    assert code == 2 and "too short to fit 3 parameter(s)" in cap.err
    code, cap = run(capsys, tmp_path / "nothing", "--config", CONFIG, "--fit", "k1", "--output", tmp_path / "o" / "f.yaml")
    assert code == 2 and "not a bag" in cap.err
    assert list((tmp_path / "o").iterdir()) == []


def test_a_fit_that_does_not_converge_says_so_exit_1_and_writes_no_scenario(tmp_path, robot_bag, capsys):
    out = tmp_path / "f.yaml"
    code = main([str(robot_bag), "--config", CONFIG, "--fit", "k2,c2", "--output", str(out), "--starts", "1",
                 "--max-evaluations", "1", "--quiet"])
    cap = capsys.readouterr()
    assert code == 1 and "NOT CONVERGED" in cap.out
    assert not out.exists()
    assert json.loads((tmp_path / "f.json").read_text())["converged"] is False


def test_outputs_are_written_all_or_nothing(tmp_path):
    good = tmp_path / "a.txt"
    with pytest.raises(OSError):
        write_all({str(good): "a", str(tmp_path / "missing" / "b.txt"): "b"})
    assert list(tmp_path.iterdir()) == []
    write_all({str(good): "a"})
    assert good.read_text() == "a" and np.array(sorted(p.name for p in tmp_path.iterdir())).tolist() == ["a.txt"]
