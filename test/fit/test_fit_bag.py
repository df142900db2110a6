"""Reading bags: the sim's own recording becomes a log the model reproduces exactly (commands
held as the sim held them), and bags without what a fit needs are refused with the reason."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO_ROOT, SAMPLE

from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.fit.bag import read_log
from vibro_ros.fit.objective import simulate
from vibro_ros.model import Params
from vibro_ros.model.geometry import rest_geometry

H = rest_geometry(Params()).h


def test_the_sample_bag_is_the_model_from_rest():
    log = read_log(SAMPLE, rest_height=H)
    assert len(log) == 1000 and log.t[0] == pytest.approx(0.01) and log.t[-1] == pytest.approx(10.0)
    assert len(log.commands.t) == 0
    m = simulate(Params(), log, 1e-3)
    for c in ("x", "y", "vx", "vy"):
        assert np.max(np.abs(m.channel(c) - log.channel(c))) < 1e-9, c


def test_recorded_wrench_commands_drive_the_model_as_they_drove_the_sim(sim_bag):
    # Pushes forward and back, one that expires (held 0.5 s) and one replaced before it expires.
    commands = [(0.5, 40.0, 0.0), (1.3, -30.0, 20.0), (2.0, 25.0, 0.0), (2.2, 0.0, -10.0)]
    bag = sim_bag(3.0, commands)
    log = read_log(bag, rest_height=H)
    assert len(log.commands.t) == 4
    assert log.commands.t == pytest.approx([c[0] for c in commands])
    m = simulate(Params(), log, 1e-3)
    assert np.max(np.abs(m.x - log.x)) < 1e-9
    # The commands matter: without them the model is far off.
    from dataclasses import replace
    from vibro_ros.fit.log import Commands
    free = simulate(Params(), replace(log, commands=Commands()), 1e-3)
    assert np.max(np.abs(free.x - log.x)) > 1e-3


def test_a_bag_without_odometry_names_what_it_holds(tmp_path):
    from geometry_msgs.msg import WrenchStamped
    from vibro_ros.recording.recorder import Recorder
    with Recorder(tmp_path / "cmds", background=False) as rec:
        rec.record("wrench", WrenchStamped(), 1000)
    with pytest.raises(ConfigError, match=r"has no /odom .*or /tracked_pose .*it holds /wrench"):
        read_log(tmp_path / "cmds", rest_height=H)


def test_a_topic_of_the_wrong_type_and_a_missing_bag(tmp_path):
    from std_msgs.msg import String
    from vibro_ros.recording.recorder import Recorder
    with Recorder(tmp_path / "odd", background=False) as rec:
        rec.record("odom", String(), 1000)
    with pytest.raises(ConfigError, match="/odom has type std_msgs/msg/String"):
        read_log(tmp_path / "odd", rest_height=H)
    with pytest.raises(RecordingError, match="does not exist"):
        read_log(tmp_path / "none", rest_height=H)


def test_a_namespaced_robot_and_a_wall_clock_origin(tmp_path):
    from vibro_ros.fit.bagwrite import write_bag
    from vibro_ros.fit.log import MotionLog
    t = np.arange(1, 51) * 0.01
    log = MotionLog(t, 0.1 * t, np.zeros(50), np.full(50, 0.1), np.zeros(50))
    start = 1_700_000_000 * 10**9      # a real robot's wall-clock stamps
    write_bag(log, tmp_path / "robot", rest_height=H, stamp_offset=start)
    back = read_log(tmp_path / "robot", rest_height=H)   # t = 0 one sample before the first
    assert back.t == pytest.approx(log.t, abs=1e-6) and back.vx == pytest.approx(log.vx)
    assert "one sample interval" in back.notes[0]
    with pytest.raises(ConfigError, match="/robot1/odom"):
        read_log(tmp_path / "robot", rest_height=H, namespace="/robot1")
    late = read_log(tmp_path / "robot", rest_height=H, origin=1.7e9 + 0.2)
    assert late.t[0] == pytest.approx(0.01, abs=1e-6) and len(late) == 30


def test_the_robots_own_sensors_without_ground_truth(sim_bag):
    # The sim's tracked pose and IMU (their noise on), no odometry: a real robot's view.
    bag = sim_bag(3.0, overrides=[("sensors.tracked_pose.enabled", True)])
    from vibro_ros.model.geometry import gravity_components
    log = read_log(bag, rest_height=H, use=("pose", "imu"), gravity=gravity_components(Params()))
    assert len(log) == 0 and set(log.channels()) == {"pose_x", "pose_y", "imu_ax", "imu_ay"}
    m = simulate(Params(), log, 1e-3)
    # The model matches its own sensors to their noise (tracked pose 0.5 mm; the IMU's white
    # noise and quantization, its bias taken out).
    assert np.std(m.pose_x - log.channel("pose_x")) < 1e-3
    r = m.imu_ax - log.channel("imu_ax")
    assert np.std(r - r.mean()) < 0.1
    with pytest.raises(ConfigError, match="unknown measured-motion source"):
        read_log(bag, rest_height=H, use=("gps",))


def test_rotor_speed_commands_drive_the_unbalanced_exciter_as_in_the_sim(sim_bag):
    from vibro_ros.config import load_scenario
    scenario = load_scenario(REPO_ROOT / "config" / "unbalanced.yaml")
    # Speed changes, one command left to expire (the watchdog stops the rotors after 0.5 s).
    bag = sim_bag(3.6, rotor=[(0.3, 40.0), (1.0, 60.0), (2.5, -50.0)], scenario=scenario)
    log = read_log(bag, rest_height=rest_geometry(scenario.params).h,
                   command_timeout=scenario.settings.command_timeout)
    assert len(log.commands.rotor_t) == 3
    m = simulate(scenario.params, log, 1e-3)
    assert np.max(np.abs(m.x - log.x)) < 1e-9


def test_the_exciters_unbalance_is_fitted_from_its_rotor_commands(sim_bag):
    from vibro_ros.config import load_scenario
    from vibro_ros.fit.names import parse_free
    from vibro_ros.fit.pipeline import FitOptions, fit
    from vibro_ros.model.params import params_from_flat
    scenario = load_scenario(REPO_ROOT / "config" / "unbalanced.yaml")
    bag = sim_bag(4.0, rotor=[(0.2, 35.0), (1.5, 45.0)], scenario=scenario)
    log = read_log(bag, rest_height=rest_geometry(scenario.params).h, use=("odom",),
                   command_timeout=scenario.settings.command_timeout)   # the sim's exact odometry
    true = scenario.params.excitation.unbalanced.unbalance
    guess = params_from_flat({"excitation.unbalanced.unbalance": 0.8 * true}, scenario.params)
    rep = fit(log, guess, parse_free("unbalance,c2", guess), FitOptions(starts=1, holdout=0.25))
    assert rep.converged, rep.text()
    assert rep.params.excitation.unbalanced.unbalance == pytest.approx(true, rel=1e-6)
    assert rep.params.c2 == pytest.approx(scenario.params.c2, rel=1e-6)
