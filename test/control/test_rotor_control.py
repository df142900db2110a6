"""Speed control with the unbalanced exciter (config/unbalanced.yaml) in closed loop on the
Stepper: the rotor map, its planner, and the loop on a robot whose friction, ground zone or
incline differ from the map's. The loop closes on the body's position (as odom or a tracked
pose give it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.exceptions import ConfigError
from vibro_ros.control import Gait, Planner, SpeedLoop, SpeedMap, judge, program, run_schedule
from vibro_ros.control.schedule import ROTOR_HOLD, ROTOR_PROGRAM_SPEEDS, SETTLE_OFF
from rotor_cases import CASES, friction

TOP = 0.15      # [m/s] the program's step above the knee of the speed over rotor speed


def test_a_rotor_gait_is_the_rotors_steady_force(rotor_params):
    u = rotor_params.excitation.unbalanced
    g = Gait.of_rotors(u, 30.0)
    # a counter-rotating pair: 2*m*e*w^2 along the force line (45 deg)
    assert g.force == pytest.approx(2 * u.unbalance * 30.0 ** 2, rel=1e-12)
    assert math.atan2(g.y_amplitude, g.x_amplitude) == pytest.approx(u.direction)
    assert g.scaled(g.force / 4).omega == pytest.approx(15.0)       # force ~ w^2
    assert g.stopped().is_stop and g.stopped().omega == 0.0
    assert g.drive == g.scaled(1.0).drive                          # one family
    with pytest.raises(ValueError, match="max_speed"):
        Gait.of_rotors(u, u.max_speed + 1.0)


def test_the_rotor_map_plans_the_smallest_rotor_speed_and_refuses_backward(rotor_map):
    planner = Planner(rotor_map)
    lo, hi = planner.reachable
    assert lo == 0.0 and 0.15 < hi < 0.2           # beyond it the feet lift off
    fam = planner.forward
    assert all(b >= a for a, b in zip(fam.force, fam.force[1:]))
    slow, fast = planner.plan(0.05).gait.omega, planner.plan(0.15).gait.omega
    assert 0.0 < slow < fast <= rotor_map.rotors.max_speed
    # the map's speed at the planned rotor speed is the target (linear between lanes)
    assert planner.plan(0.15).speed == pytest.approx(0.15, abs=1e-9)
    back = planner.plan(-0.05)
    assert back.gait.is_stop and back.saturated and "walks backward at no rotor speed" in back.reason


def test_a_rotor_map_survives_its_csv(rotor_map, rotor_params, tmp_path):
    path = tmp_path / "rotor_map.csv"
    rotor_map.save(path)
    assert path.read_text().splitlines()[0].startswith("lane,excitation.unbalanced.speed,valid")
    loaded = SpeedMap.load(path, rotor_params)
    assert loaded.gaits == rotor_map.gaits and loaded.rotors == rotor_map.rotors
    assert Planner(loaded).reachable == Planner(rotor_map).reachable


# The 0.10 m/s step settles in under 5 s here (the bench's limit); the test allows
# KNEE_LIMIT: just above stiction a small change of the trajectory moves the settling
# (docs/speed_control.md, "the device's fold"). The step down to 0.05 m/s, deeper in the
# fold, brakes and holds the twin's rotor speed (vibro_ros.control.twin, a zone crossed in
# the run part of the twin): in the band within 2.6 .. 2.8 s here, so 5 s.
KNEE_LIMIT = 7.0


@pytest.mark.parametrize("case", list(CASES))
def test_the_rotor_loop_meets_the_program_off_the_map(rotor_runs, case):
    steps = program(ROTOR_PROGRAM_SPEEDS, ROTOR_HOLD)
    end = len(steps) * ROTOR_HOLD
    run = rotor_runs[case]
    assert run.failure == "" and run.lifted_off == 0
    for v in judge(run.t, run.measured, steps, end, limit=SETTLE_OFF):
        limit = KNEE_LIMIT if v.target == ROTOR_PROGRAM_SPEEDS[1] else SETTLE_OFF
        assert v.settled_after <= limit, v
    # the rotors stay at 0 until the first non-zero target, and stop again at the end
    assert (run.rotor_speed[run.t < ROTOR_HOLD] == 0.0).all()
    assert run.rotor_speed[-1] == 0.0 and run.rotor_actual[-1] < 1.0
    # the motor's lag is in the plant: the rotor follows its command, not at once
    first = int((run.rotor_speed > 0).argmax())
    assert run.rotor_actual[first] < run.rotor_speed[first]


def test_the_rotor_loop_corrects_friction_by_the_rotor_speed(rotor_params, rotor_map):
    # more friction needs more rotor speed for the same target, less friction less
    steps = ((0.0, TOP),)
    held = {}
    for factor in (0.8, 1.0, 1.2):
        run = run_schedule(friction(rotor_params, factor), SpeedLoop(Planner(rotor_map)),
                           steps, 10.0, position="x")
        held[factor] = run.rotor_speed[-1]
        assert abs(run.measured[-1] - TOP) <= 0.1 * TOP
    assert held[0.8] < held[1.0] < held[1.2]


def test_the_rotor_loop_is_deterministic(rotor_params, rotor_map):
    steps = program(ROTOR_PROGRAM_SPEEDS[:3], 4.0)
    a = run_schedule(friction(rotor_params, 1.2), SpeedLoop(Planner(rotor_map)), steps, 12.0)
    b = run_schedule(friction(rotor_params, 1.2), SpeedLoop(Planner(rotor_map)), steps, 12.0)
    assert np.array_equal(a.rotor_speed, b.rotor_speed)
    assert np.array_equal(a.measured, b.measured, equal_nan=True)


def test_a_rotor_map_needs_the_unbalanced_scenario(rotor_map, default_params, tmp_path):
    path = tmp_path / "rotor_map.csv"
    rotor_map.save(path)
    with pytest.raises(ConfigError, match="needs a scenario with excitation.model 'unbalanced'"):
        SpeedMap.load(path, default_params)


def test_a_vibro_sweep_over_the_rotor_speed_is_a_rotor_map(config_dir, rotor_params, tmp_path,
                                                           capsys):
    from vibro_ros.sweep.cli import main as sweep_main
    path = tmp_path / "sweep.csv"
    assert sweep_main([str(config_dir / "unbalanced.yaml"), "-p",
                       "excitation.unbalanced.speed=0:40:41", "--duration", "8", "--transient",
                       "4", "-o", str(path), "--no-plot", "--quiet"]) == 0
    m = SpeedMap.load(path, rotor_params)
    assert m.rotors is not None and len(m) == 41
    lo, hi = Planner(m).reachable
    assert lo == 0.0 and 0.15 < hi < 0.2


def test_vibro_speed_map_writes_the_rotor_map_of_an_unbalanced_scenario(config_dir,
                                                                        rotor_params,
                                                                        tmp_path, capsys):
    from vibro_ros.control.cli import main
    path = tmp_path / "rotors.csv"
    assert main([str(config_dir / "unbalanced.yaml"), "-o", str(path), "--rotor-speeds",
                 "61"]) == 0
    out = capsys.readouterr().out
    assert "61 rotor speeds" in out and "reachable range [0.000," in out
    assert SpeedMap.load(path, rotor_params).rotors is not None
    with pytest.raises(SystemExit) as exc:
        main([str(config_dir / "unbalanced.yaml"), "-o", str(path), "--rotor-speeds", "1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--rotor-speeds" in err[0]
