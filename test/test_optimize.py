"""vibro-optimize: bounds input, the vectorized objective, constraints, saved scenario."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.batch import BatchStepper
from vibro_ros.model.params import (EXCITATION_RANGES, SCALAR_RANGES, AxisExcitation, Excitation,
                                    Params, force_limit)
from vibro_ros.optimize import (DETACHED, INVALID, Bound, Objective, base_value, main, optimize,
                                parse_bound, scenario_document)

BASE = Params()
CONFIG = "config/default.yaml"
ROOT = Path(__file__).resolve().parents[1]


def test_bounds():
    assert parse_bound("omega=10:40") == Bound("omega", 10.0, 40.0)
    assert parse_bound("phase_shift=-pi:pi") == Bound("phase_shift", -math.pi, math.pi)
    for spec, match in (("omga=1:2", "unknown sweep parameter 'omga'"), ("omega=5:5", "empty range"),
                        ("omega=1:2:3", "must be LO:HI"), ("k1=-1:5", "outside the range"),
                        ("omega", "must look like NAME=LO:HI")):
        with pytest.raises(ConfigError, match=match):
            parse_bound(spec)


def test_base_values():
    assert base_value(BASE, "omega") == 30.0
    assert base_value(BASE, "freq_hz") == pytest.approx(30.0 / (2 * math.pi))
    assert base_value(BASE, "force") == pytest.approx(100 * math.sqrt(2))
    assert base_value(BASE, "force_angle") == pytest.approx(math.pi / 4)
    assert base_value(BASE, "phase_shift") == 0.0 and base_value(BASE, "k1") == 1e4


def test_objective_ranks_candidates():
    bounds = [Bound("y_amplitude", 0.0, 400.0), Bound("k1", 0.0, 2e4)]
    obj = Objective(BASE, bounds, 1.5, 0.5, no_detach=True, period=1e-3)
    X = np.array([[100.0, 250.0, 100.0],      # walks / detaches (250 N vertical) / k1 = 0
                  [1e4, 1e4, 0.0]])
    values = obj(X)
    ref = BatchStepper([BASE]).run(1.5, 0.5)
    assert values[0] == -ref.mean_speed[0]
    assert DETACHED < values[1] <= DETACHED + 1.0     # penalized: it lifts off
    assert values[2] == INVALID                        # no stable rest state
    assert obj.evaluations == 3
    free = Objective(BASE, bounds, 1.5, 0.5, no_detach=False, period=1e-3)
    assert free(X[:, 1:2])[0] < 0.0                    # allowed to hop: ranked by its speed
    budget = obj.budget(X)
    assert budget.shape == (1, 3) and budget[0, 0] == pytest.approx(math.hypot(100.0, 100.0))


def test_optimize_beats_the_base_within_the_budget():
    opt = optimize(BASE, [Bound("omega", 15.0, 45.0), Bound("force_angle", 0.2, 1.4)],
                   duration=1.5, transient=0.5, budget=150.0, no_detach=True, popsize=4,
                   maxiter=3, seed=1)
    ref = BatchStepper([BASE]).run(1.5, 0.5).mean_speed[0]
    assert opt.base_speed == ref
    assert opt.mean_speed >= ref and opt.gain >= 1.0      # the base is in the first population
    assert opt.amplitude_norm <= 150.0 + 1e-9 and not opt.detached
    assert 15.0 <= opt.values["omega"] <= 45.0
    assert opt.params.excitation.x.omega == opt.values["omega"]
    assert opt.evaluations >= 8 and opt.generations >= 1
    assert math.isfinite(opt.confirm_speed)


def test_cli_saves_a_loadable_scenario(tmp_path, capsys):
    out = tmp_path / "best.yaml"
    rc = main([CONFIG, "-b", "omega=20:35", "--duration", "1.2", "--transient", "0.4",
               "--popsize", "3", "--maxiter", "2", "--budget", "200", "--output", str(out), "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "optimum: omega = " in text and "gain" in text and "base scenario" in text
    summary = json.loads((tmp_path / "best.json").read_text())
    loaded = load_scenario(out)
    assert loaded.params.excitation.x.omega == pytest.approx(summary["optimum"]["omega"])
    assert loaded.params.excitation.y.omega == loaded.params.excitation.x.omega
    assert loaded.settings.physics_rate == 1000.0
    assert summary["mean_speed"] >= summary["base_speed"] and summary["budget"] == 200.0
    assert out.read_text().startswith("# Written by vibro-optimize")


def floats(low: float, high: float):
    # Normal floats only: a subnormal (< 2.2e-308) is a string to rcl, as to the sim node.
    return st.floats(low, high, allow_subnormal=False)


def positive(high: float):
    return floats(1e-300, high)


def below(name: str) -> float:
    """The largest value SCALAR_RANGES allows for ``name`` (its upper bound is excluded)."""
    return math.nextafter(SCALAR_RANGES[name][1], 0.0)


@st.composite
def parameter_sets(draw) -> Params:
    """Any valid Params, values spread over many decades up to the ranges' bounds (what the
    file must carry exactly)."""
    m1, g = draw(positive(below("m1"))), draw(positive(below("g")))
    phi10, phi20 = draw(floats(1e-3, 3.14)), draw(floats(1e-3, 3.14))
    mu_s, l_db0 = draw(positive(below("mu_s"))), draw(positive(below("l_db0")))
    half = force_limit(Params(m1=m1, g=g, excitation=Excitation())) / 2

    def axis():
        return AxisExcitation(draw(floats(-half, half)), draw(floats(*EXCITATION_RANGES["omega"])),
                              draw(floats(*EXCITATION_RANGES["phase"])), draw(floats(-half, half)))
    values = dict(m1=m1, g=g, phi10=phi10, phi20=phi20, mu_s=mu_s,
                  mu_k=mu_s * draw(floats(1e-3, 1.0)), l_db0=l_db0,
                  body_clearance=l_db0 * math.sin(phi10) * draw(floats(1e-3, 0.999)),
                  stop_min_ratio=draw(floats(1e-3, 0.999)),
                  stop_max_ratio=draw(floats(1.001, below("stop_max_ratio"))),
                  excitation=Excitation(axis(), axis()), allow_unstable=draw(st.booleans()),
                  **{name: draw(floats(0.0, below(name))) for name in (
                      "k1", "k2", "c1", "c2", "stop_stiffness", "stop_damping", "ground_damping",
                      "foot_mass")},
                  ground_stiffness=draw(positive(below("ground_stiffness"))))
    try:
        return Params(**values)
    except ConfigError:              # parallel legs, massless feet without a horizontal damper
        assume(False)


@settings(max_examples=60, derandomize=True, database=None, deadline=None)
@given(parameter_sets())
def test_a_saved_scenario_loads_back_bit_for_bit(tmp_path_factory, params):
    """Property (seeded examples): whatever parameter set vibro-optimize saves, the scenario
    file reads back (as the sim node reads it) as exactly the same set, every float to the bit."""
    scenario = load_scenario(ROOT / CONFIG)
    # max_force may not exceed the force limit of the body's weight (the sim refuses it).
    limit = min(scenario.settings.max_force, force_limit(params))
    scenario = dataclasses.replace(
        scenario, settings=dataclasses.replace(scenario.settings, max_force=limit))
    path = tmp_path_factory.mktemp("saved") / "best.yaml"
    path.write_text(scenario_document(params, scenario, "property test"))
    loaded = load_scenario(path)
    assert loaded.params == params and loaded.settings == scenario.settings


@pytest.mark.parametrize("args,match", [
    ([], "nothing to optimize"),
    (["-b", "omega=20:35", "--budget", "-5"], "--budget must be a positive force"),
    (["-b", "omega=20:35", "-b", "omega=1:2"], "given twice"),
    (["-b", "bogus=1:2"], "unknown sweep parameter 'bogus'"),
])
def test_cli_bad_input(tmp_path, capsys, args, match):
    with pytest.raises(SystemExit) as exc:
        main([CONFIG, "--output", str(tmp_path / "o.yaml"), "--quiet", *args])
    assert exc.value.code == 2 and match in capsys.readouterr().err


def optimize_process(tmp_path, *args):
    return subprocess.run([sys.executable, "-m", "vibro_ros.optimize", str(ROOT / CONFIG),
                           "--duration", "0.6", "--transient", "0.2", "--popsize", "2",
                           "--maxiter", "1", "--quiet", "--output", "o.yaml", *args],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)


def strict_json(path):
    """JSON as a strict reader sees it: NaN/Infinity are not JSON."""
    def refuse(token):
        raise ValueError(f"{token} is not JSON")
    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.mark.parametrize("args,violation", [
    (["-b", "force=100:200", "--budget", "1"], "exceeds the budget 1 N"),
    (["-b", "force=5000:10000", "--no-detach"], ""),
])
def test_infeasible_constraints_are_reported_as_infeasible(tmp_path, args, violation):
    """The campaign's cases: an optimum that breaks its budget or hops under --no-detach is
    no optimum: exit 1, no scenario saved, a strict-JSON summary that says why."""
    out = optimize_process(tmp_path, *args)
    assert out.returncode == 1, out.stdout + out.stderr
    assert out.stderr.startswith("error: infeasible: ") and len(out.stderr.splitlines()) == 1
    assert violation in out.stderr and "best infeasible candidate" in out.stdout
    assert not (tmp_path / "o.yaml").exists()
    summary = strict_json(tmp_path / "o.json")
    assert summary["feasible"] is False and summary["violations"]
    assert all(v in out.stderr for v in summary["violations"])


def test_saved_scenario_applies_to_a_sim_in_a_namespace(tmp_path):
    out = optimize_process(tmp_path, "-b", "omega=20:35")
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "o.yaml").read_text()
    assert "\n/**/vibro_sim:\n  ros__parameters:\n" in text
    summary = strict_json(tmp_path / "o.json")
    assert summary["feasible"] is True and summary["violations"] == []
    for namespace in ("", "/robot1"):
        loaded = load_scenario(tmp_path / "o.yaml", namespace=namespace)
        assert loaded.params.excitation.x.omega == pytest.approx(summary["optimum"]["omega"])


@pytest.mark.parametrize("args,match", [
    (["-b", "omega=20:35", "--period", "0"], "--period must be a finite number"),
    (["-b", "omega=20:35", "--period", "nan"], "--period must be a finite number"),
    (["-b", "omega=20:35", "--popsize", "0"], "--popsize and --maxiter must be >= 1"),
    (["-b", "omega=20:35", "--output", "missing/o.yaml"], "the directory 'missing' does not exist"),
    (["-b", "omega=" + "9" * 400 + ":1"], "too long for a number"),
])
def test_bad_options_exit_2_before_the_search(tmp_path, args, match):
    out = optimize_process(tmp_path, *args)
    assert out.returncode == 2 and match in out.stderr and len(out.stderr.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
