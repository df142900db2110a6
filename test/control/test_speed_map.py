"""The speed map: computed over the scenario's ranges, saved and read back, read from a
vibro-sweep CSV of the same scenario, and refused with a clear message when it is no map."""

import math

import numpy as np
import pytest

from vibro_ros.control import ControlRanges, Planner, SpeedMap
from vibro_ros.exceptions import ConfigError
from vibro_ros.sweep import parse_axis, sweep, write_csv


def test_computed_map_covers_the_ranges_and_says_how_long_it_took(drive_map, drive_ranges):
    assert len(drive_map) == drive_ranges.forces
    assert drive_map.wall_time > 0 and drive_map.source.startswith("computed: 25 gaits")
    assert drive_map.valid.all() and not drive_map.lifts_off.any()
    forces = [g.force for g in drive_map.gaits]
    assert forces[0] == 0.0 and forces[-1] == pytest.approx(600.0)
    assert drive_map.mean_speed[0] == 0.0      # no force, no walking
    assert math.isfinite(drive_map.slow_period) and drive_map.slow_period > 0


def test_default_ranges_follow_the_scenario(default_params):
    r = ControlRanges.for_scenario(default_params, 1000.0)
    assert len(r.omegas) == 4 and r.max_force == 1000.0
    # a family's cap: its vertical part at most the weight, never above max_force
    assert all(r.cap(a) * math.sin(a) <= r.weight + 1e-9 and r.cap(a) <= 1000.0 for a in r.angles)
    with pytest.raises(ConfigError, match="ControlRanges.omegas must be > 0"):
        ControlRanges((0.0,), (0.5,), (0.0,), 100.0, 300.0)


def test_save_and_load_round_trip(drive_map, default_params, tmp_path):
    path = tmp_path / "map.csv"
    drive_map.save(path)
    back = SpeedMap.load(path, default_params)
    assert back.gaits == drive_map.gaits
    np.testing.assert_array_equal(back.mean_speed, drive_map.mean_speed)
    np.testing.assert_array_equal(back.lifts_off, drive_map.lifts_off)
    assert back.source == "loaded: map.csv" and math.isnan(back.wall_time)
    assert Planner(back).plan(0.1) == Planner(drive_map).plan(0.1)


def test_a_vibro_sweep_csv_is_a_map(default_params, tmp_path):
    res = sweep(default_params, [parse_axis("amplitude=0:200:3"), parse_axis("omega=25,30")],
                duration=1.0, transient=0.5)
    path = tmp_path / "sweep.csv"
    write_csv(res, str(path))
    m = SpeedMap.load(path, default_params)
    assert len(m) == 6
    assert {(g.x_amplitude, g.y_amplitude, g.omega) for g in m.gaits} == \
        {(a, a, w) for a in (0.0, 100.0, 200.0) for w in (25.0, 30.0)}
    np.testing.assert_array_equal(m.mean_speed, np.asarray(res["mean_speed"], float))


def test_a_sweep_over_other_parameters_is_refused(default_params, tmp_path):
    res = sweep(default_params, [parse_axis("k1=9e3,1e4")], duration=0.5, transient=0.2)
    path = tmp_path / "k1.csv"
    write_csv(res, str(path))
    with pytest.raises(ConfigError, match=r"column\(s\) \['k1'\] are not excitation parameters"):
        SpeedMap.load(path, default_params)
    (tmp_path / "bad.csv").write_text("lane,omega\n0,20\n")
    with pytest.raises(ConfigError, match="no column 'mean_speed'"):
        SpeedMap.load(tmp_path / "bad.csv", default_params)
    with pytest.raises(ConfigError, match=r"cannot read speed map .*missing\.csv.*does not exist"):
        SpeedMap.load(tmp_path / "missing.csv", default_params)


def test_vibro_speed_map_writes_a_map_the_controller_loads(default_params, config_dir, tmp_path,
                                                           capsys):
    from vibro_ros.control.cli import main
    out = tmp_path / "map.csv"
    assert main([str(config_dir / "default.yaml"), "-o", str(out), "--forces", "3", "--duration", "0.6",
                 "--transient", "0.3"]) == 0
    assert "108 gaits in" in capsys.readouterr().out
    assert len(SpeedMap.load(out, default_params)) == 108


@pytest.mark.parametrize("args,message", [
    (["--forces", "1"], "ControlRanges.forces must be a whole number >= 2"),
    (["--transient", "5"], "--transient must be in [0, --duration)"),
    (["--max-force", "-1"], "ControlRanges.max_force must be > 0 N"),
])
def test_vibro_speed_map_refuses_bad_input_in_one_line(config_dir, tmp_path, capsys, args, message):
    from vibro_ros.control.cli import main
    out = tmp_path / "map.csv"
    with pytest.raises(SystemExit) as exc:
        main([str(config_dir / "default.yaml"), "-o", str(out), *args])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and message in err
    assert not out.exists()
