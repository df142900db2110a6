"""launch/sim.launch.py with the real launch and launch_ros, run as a user runs it:
``ros2 launch vibro_ros sim.launch.py ...`` in a shell with the built workspace sourced,
stopped with Ctrl-C to its process group (what a terminal sends).

LaunchService must run in the main thread of its process, so the launch is a subprocess, as
it is for a user. Needs a sourced ROS 2 Jazzy or the upstream overlay (see upstream.py).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from nav_msgs.msg import Odometry
from upstream import interrupt_group, need, start_user_command, user_command

from vibro_ros.recording.reader import BagReader

pytestmark = pytest.mark.upstream
START_TIMEOUT = 90.0  # [s] wall: launch and three processes start, import and discover
STOP_TIMEOUT = 30.0   # [s] wall: launch escalates to SIGTERM 5 s after SIGINT, SIGKILL later
FAILED_NODE = ("process has died", "Traceback", "KeyboardInterrupt")


@pytest.fixture(autouse=True)
def _upstream():
    need("launch", "launch_ros", ros2=True)


def launched(proc, executor, spin_until, odom, count=50):
    """Wait for ``count`` odometry messages of the launched sim; its output on failure."""
    if not spin_until(executor, lambda: len(odom) >= count or proc.poll() is not None,
                      timeout=START_TIMEOUT) or proc.poll() is not None:
        _, out = interrupt_group(proc, STOP_TIMEOUT)
        pytest.fail(f"the launch did not publish odometry ({len(odom)} messages):\n{out}")


def test_the_readme_launch_records_a_finished_bag(ros_workspace, ros_env, tmp_path, executor,
                                                 probe, spin_until):
    """The README's command, a relative namespace included (F2: record got 'robot1' and
    refused it); Ctrl-C gives every node two SIGINTs (the terminal's and launch's): all
    end cleanly and the bag is finished (F3)."""
    bag = tmp_path / "run1"
    probe.listen("/launch_test/odom", Odometry)
    proc = start_user_command(ros_workspace, "ros2 launch vibro_ros sim.launch.py "
                              f"namespace:=launch_test drive:=true record:={bag}", ros_env)
    odom = probe.received["/launch_test/odom"]
    launched(proc, executor, spin_until, odom, count=200)
    assert odom[-1].header.frame_id == "launch_test/odom"
    assert odom[-1].pose.pose.position.x > odom[0].pose.pose.position.x  # the driver walks it
    code, out = interrupt_group(proc, STOP_TIMEOUT)
    assert code == 0, out
    assert not any(text in out for text in FAILED_NODE), out
    with BagReader(bag) as reader:             # finished: play needs no recover
        assert reader.message_count > 0


def test_the_plain_launch_starts_the_sim(ros_workspace, ros_env, executor, probe, spin_until):
    """F1: without arguments launch_ros passes the empty overrides as
    ``/vibro_sim: ros__parameters: {}``, which the sim refused."""
    probe.listen("/odom", Odometry)
    proc = start_user_command(ros_workspace, "ros2 launch vibro_ros sim.launch.py", ros_env)
    launched(proc, executor, spin_until, probe.received["/odom"])
    code, out = interrupt_group(proc, STOP_TIMEOUT)
    assert code == 0 and not any(text in out for text in FAILED_NODE), out
    assert "needs a non-empty" not in out


def test_a_user_launch_file_with_empty_parameters(ros_workspace, ros_env, tmp_path):
    """F1: a user's own launch file with ``parameters=[{}]`` and a stack params file with an
    empty section for another node."""
    stack = tmp_path / "stack.yaml"
    stack.write_text("/other_node:\n  ros__parameters: {}\n"
                     "/**:\n  ros__parameters: {}\n"
                     "/vibro_sim:\n  ros__parameters: {real_time_factor: 0.0}\n")
    launch_file = tmp_path / "user.launch.py"
    launch_file.write_text(
        "from launch import LaunchDescription\n"
        "from launch_ros.actions import Node\n\n\n"
        "def generate_launch_description():\n"
        "    return LaunchDescription([Node(package='vibro_ros', executable='sim',\n"
        "        name='vibro_sim', arguments=['--duration', '0.5'],\n"
        f"        parameters=[{{}}, {str(stack)!r}, {{}}], output='screen')])\n")
    done = user_command(ros_workspace, f"ros2 launch {launch_file}", ros_env,
                        timeout=START_TIMEOUT)
    out = done.stdout + done.stderr
    assert done.returncode == 0, out
    assert "stopped at sim time 0.5" in out and "process has died" not in out, out


@pytest.mark.parametrize("arguments, message", [
    ("scenario:=/no/such/scenario.yaml", "scenario:='/no/such/scenario.yaml': no such file"),
    ("drive:=maybe", "drive:='maybe' must be true or false"),
    ("real_time_factor:=fast", "real_time_factor:='fast' must be a number"),
])
def test_bad_arguments_fail_the_launch_with_one_clear_line(ros_workspace, ros_env, arguments,
                                                           message):
    done = user_command(ros_workspace, f"ros2 launch vibro_ros sim.launch.py {arguments}",
                        ros_env, timeout=START_TIMEOUT)
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    assert message in out and "needs a non-empty" not in out, out
    assert "Traceback" not in out, out


def test_a_node_that_fails_fails_the_launch(ros_workspace, ros_env, tmp_path):
    """A refused parameter ends the sim with status 2: the launch ends and says so, with a
    status other than 0 (it was 0 while the nodes died)."""
    scenario = tmp_path / "bad.yaml"
    scenario.write_text("/**/vibro_sim:\n  ros__parameters: {m1: -1.0}\n")
    done = user_command(ros_workspace, f"ros2 launch vibro_ros sim.launch.py scenario:={scenario} "
                        "drive:=true", ros_env, timeout=START_TIMEOUT)
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    assert "exited with status 2" in out and "m1" in out, out
