"""The standard simulation services as a ROS user drives them: ``ros2 service call`` and
``ros2 action send_goal`` (the real ros2cli and simulation_interfaces: a sourced ROS 2 Jazzy or
the ros-upstream overlay) against the installed ``vibro-sim`` and ``vibro-fleet`` processes.
Marked ``upstream``: they skip without those packages, and fail where VIBRO_REQUIRE_ROS=1
(CI's overlay run)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from simcheck import PROCESS_TIMEOUT, finish
from upstream import ros2, upstream_package

pytestmark = pytest.mark.upstream

CALL_TIMEOUT = 120.0   # [s] wall: ros2cli starts an interpreter and waits for discovery


@pytest.fixture
def cli(ros_env):
    """``cli(*args) -> stdout`` of ``ros2 args...`` on the test's domain; fails on exit != 0."""
    upstream_package("simulation_interfaces")
    command = ros2()
    env = dict(ros_env)
    for key in ("PATH", "PYTHONPATH", "LD_LIBRARY_PATH", "AMENT_PREFIX_PATH"):
        if key in os.environ:       # the sourced ROS (or overlay) the test found
            env[key] = os.environ[key]

    def run(*args: str) -> str:
        proc = subprocess.run([command, *args], env=env, text=True, capture_output=True,
                              timeout=CALL_TIMEOUT)
        assert proc.returncode == 0, f"ros2 {' '.join(args)}: {proc.stdout}{proc.stderr}"
        return proc.stdout

    run.env = env
    return run


def start(cli, executable: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(Path(sys.executable).parent / executable), *args,
                             "--ros-args", "-p", "status_period:=0.0"], env=cli.env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def test_sim_standard_services_from_ros2_service_call_and_action_send_goal(cli):
    proc = start(cli, "vibro-sim")
    try:
        features = cli("service", "call", "/vibro_sim/get_simulator_features",
                       "simulation_interfaces/srv/GetSimulatorFeatures")
        assert "features=[4, 8, 10, 11, 12, 20, 22, 24, 25, 26, 31, 32, 33]" in features
        paused = cli("service", "call", "/vibro_sim/set_simulation_state",
                     "simulation_interfaces/srv/SetSimulationState", "{state: {state: 2}}")
        assert "result=1" in paused
        again = cli("service", "call", "/vibro_sim/set_simulation_state",
                    "simulation_interfaces/srv/SetSimulationState", "{state: {state: 2}}")
        assert "result=101" in again                     # ALREADY_IN_TARGET_STATE
        goal = cli("action", "send_goal", "--feedback", "/vibro_sim/simulate_steps",
                   "simulation_interfaces/action/SimulateSteps", "{steps: 2000}")
        assert "completed_steps" in goal and "Goal finished with status: SUCCEEDED" in goal
        stepped = cli("service", "call", "/vibro_sim/step_simulation",
                      "simulation_interfaces/srv/StepSimulation", "{steps: 500}")
        assert "result=1" in stepped
        state = cli("service", "call", "/vibro_sim/get_entity_state",
                    "simulation_interfaces/srv/GetEntityState", "{entity: robot}")
        assert "frame_id='odom'" in state and "result=1" in state
        moved = cli("service", "call", "/vibro_sim/set_entity_state",
                    "simulation_interfaces/srv/SetEntityState",
                    "{entity: robot, state: {pose: {position: {x: 3.0}}}}")
        assert "result=1" in moved
        stopped = cli("service", "call", "/vibro_sim/set_simulation_state",
                      "simulation_interfaces/srv/SetSimulationState", "{state: {state: 0}}")
        assert "result=1" in stopped
        now = cli("service", "call", "/vibro_sim/get_simulation_state",
                  "simulation_interfaces/srv/GetSimulationState")
        assert "state=0" in now                          # STOPPED, not PAUSED
        quit_ = cli("service", "call", "/vibro_sim/set_simulation_state",
                    "simulation_interfaces/srv/SetSimulationState", "{state: {state: 3}}")
        assert "result=1" in quit_
        out, _ = proc.communicate(timeout=PROCESS_TIMEOUT)  # STATE_QUITTING ends the process
        assert proc.returncode == 0 and "Traceback" not in out, out
    finally:
        if proc.poll() is None:
            finish(proc, signal.SIGINT)


def test_fleet_spawn_and_delete_from_ros2_service_call(cli):
    proc = start(cli, "vibro-fleet", "--robots", "1")
    try:
        spawnables = cli("service", "call", "/vibro_fleet/get_spawnables",
                         "simulation_interfaces/srv/GetSpawnables")
        assert "massless.yaml" in spawnables and "result=1" in spawnables
        spawned = cli("service", "call", "/vibro_fleet/spawn_entity",
                      "simulation_interfaces/srv/SpawnEntity", "{name: extra, uri: massless}")
        assert "result=1" in spawned and "entity_name='extra'" in spawned
        listed = cli("service", "call", "/vibro_fleet/get_entities",
                     "simulation_interfaces/srv/GetEntities")
        assert "entities=['robot1', 'extra']" in listed
        # (--no-daemon: a ros2 daemon it started would outlive the test)
        echo = cli("topic", "echo", "--no-daemon", "--once", "/extra/odom",
                   "nav_msgs/msg/Odometry")
        assert "frame_id: extra/odom" in echo
        deleted = cli("service", "call", "/vibro_fleet/delete_entity",
                      "simulation_interfaces/srv/DeleteEntity", "{entity: extra}")
        assert "result=1" in deleted
        gone = cli("service", "call", "/vibro_fleet/delete_entity",
                   "simulation_interfaces/srv/DeleteEntity", "{entity: extra}")
        assert "result=2" in gone                        # RESULT_NOT_FOUND
    finally:
        rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out
