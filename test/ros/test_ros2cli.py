"""The ROS user's workflows with the real ros2cli, as a user types them in a shell with the
built workspace sourced: ``ros2 run``, ``ros2 param get/set``, ``ros2 service call`` (the
sim's own services and the standard simulation_interfaces ones) and ``ros2 action
send_goal``, then Ctrl-C to the ``ros2 run`` process group.

Needs a sourced ROS 2 Jazzy or the upstream overlay (see upstream.py). The ``ros2`` commands
run with ``--no-daemon`` where they have it: a ros2 daemon would outlive the test.
"""

from __future__ import annotations

import re

import pytest
from nav_msgs.msg import Odometry
from upstream import interrupt_group, need, start_user_command, user_command

from vibro_ros.config import load_scenario

pytestmark = pytest.mark.upstream
START_TIMEOUT = 90.0   # [s] wall: ros2 run, the sim's imports and discovery on a busy box
CLI_TIMEOUT = 60.0     # [s] wall: one ros2 command (its own Python start and discovery)
STOP_TIMEOUT = 30.0    # [s] wall
# [s] wall: how long a daemon-less ros2 param discovers the graph before it looks for the node
# (ros2cli's --spin-time, 0.5 s by default: too short on a busy box, "Node not found")
DISCOVERY = 5.0


@pytest.fixture(autouse=True)
def _upstream():
    need("ros2cli", "ros2param", "ros2service", "ros2action", "simulation_interfaces", ros2=True)


@pytest.fixture(autouse=True)
def _no_daemon_left(ros_workspace, ros_env):
    """A ros2 daemon that a command started (it daemonizes, outside the test's process
    group) is stopped after the test: it would outlive the run."""
    yield
    user_command(ros_workspace, "ros2 daemon stop", ros_env, timeout=CLI_TIMEOUT)


@pytest.fixture
def running_sim(ros_workspace, ros_env, executor, probe, spin_until):
    """``ros2 run vibro_ros sim`` in its own process group, publishing odometry."""
    probe.listen("/odom", Odometry)
    proc = start_user_command(ros_workspace, "ros2 run vibro_ros sim --ros-args "
                              "-p status_period:=0.0", ros_env)
    odom = probe.received["/odom"]
    if not spin_until(executor, lambda: len(odom) > 10 or proc.poll() is not None,
                      timeout=START_TIMEOUT) or proc.poll() is not None:
        _, out = interrupt_group(proc, STOP_TIMEOUT)
        pytest.fail(f"ros2 run vibro_ros sim published no odometry:\n{out}")
    yield proc
    if proc.poll() is None:
        interrupt_group(proc, STOP_TIMEOUT)


def ros2(ws, env, command: str):
    """``ros2 COMMAND`` in the user's shell; (exit status, output)."""
    done = user_command(ws, f"ros2 {command}", env, timeout=CLI_TIMEOUT)
    return done.returncode, done.stdout + done.stderr


def test_ros2_run_the_sim_for_a_duration(ros_workspace, ros_env):
    code, out = ros2(ros_workspace, ros_env, "run vibro_ros sim --duration 0.5 --ros-args "
                     "-p real_time_factor:=0.0 -p status_period:=0.0")
    assert code == 0, out
    assert "stopped at sim time 0.5" in out and "Traceback" not in out, out


def test_ros2_param_get_and_set(ros_workspace, ros_env, running_sim, config_dir):
    ws, env = ros_workspace, ros_env
    m1 = load_scenario(config_dir / "default.yaml").params.m1
    code, out = ros2(ws, env, f"param get --no-daemon --spin-time {DISCOVERY} /vibro_sim m1")
    assert code == 0 and f"Double value is: {m1}" in out, out
    code, out = ros2(ws, env, f"param set --no-daemon --spin-time {DISCOVERY} /vibro_sim "
                     "excitation.x.amplitude 50.0")
    assert code == 0 and "Set parameter successful" in out, out
    code, out = ros2(ws, env, f"param get --no-daemon --spin-time {DISCOVERY} /vibro_sim "
                     "excitation.x.amplitude")
    assert code == 0 and "Double value is: 50.0" in out, out
    # a structural parameter is read-only while the sim runs: refused with the reason
    code, out = ros2(ws, env, f"param set --no-daemon --spin-time {DISCOVERY} /vibro_sim m1 3.0")
    assert "Setting parameter failed" in out and "read-only" in out, out
    code, out = ros2(ws, env, f"param get --no-daemon --spin-time {DISCOVERY} /vibro_sim m1")
    assert f"Double value is: {m1}" in out, out
    code, out = interrupt_group(running_sim, STOP_TIMEOUT)
    assert code == 0 and "Traceback" not in out, out


def test_ros2_service_call_and_action_send_goal(ros_workspace, ros_env, running_sim):
    ws, env = ros_workspace, ros_env
    code, out = ros2(ws, env, "service call /vibro_sim/pause std_srvs/srv/SetBool '{data: true}'")
    assert code == 0 and "success=True" in out, out
    code, out = ros2(ws, env, "service call /vibro_sim/get_simulation_state "
                     "simulation_interfaces/srv/GetSimulationState")
    assert code == 0 and "SimulationState(state=2)" in out, out          # STATE_PAUSED
    code, out = ros2(ws, env, "service call /vibro_sim/step_simulation "
                     "simulation_interfaces/srv/StepSimulation '{steps: 10}'")
    assert code == 0 and re.search(r"Result\(result=1\b", out), out       # RESULT_OK
    code, out = ros2(ws, env, "action send_goal --feedback /vibro_sim/simulate_steps "
                     "simulation_interfaces/action/SimulateSteps '{steps: 200}'")
    assert code == 0, out
    assert "Goal finished with status: SUCCEEDED" in out, out
    assert "remaining_steps: 0" in out, out                               # the last feedback
    code, out = ros2(ws, env, "service call /vibro_sim/get_simulator_features "
                     "simulation_interfaces/srv/GetSimulatorFeatures")
    assert code == 0 and "SimulatorFeatures(features=" in out, out
    code, out = interrupt_group(running_sim, STOP_TIMEOUT)
    assert code == 0 and "Traceback" not in out, out
