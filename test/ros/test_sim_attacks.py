"""Hostile input against the installed ``sim`` from other processes: a second sim
of the same name, shared params files, bad ROS arguments, run-time settings that used to
stall it, ``--duration inf``. Each test reproduces the attack as it came."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from simcheck import REPO_ROOT, finish
from std_srvs.srv import SetBool

from vibro_ros.ros import graph

START_TIMEOUT = 30.0   # [s] wall: interpreter start, imports and DDS discovery on a busy box
FLOODER = REPO_ROOT / "scripts" / "campaign_flood.py"   # a wrench flooder process (campaign attack 15.22)
RESPONSIVE = 5.0       # [s] wall: a service answer takes milliseconds; this is the margin


def running(executor, spin_until, probe, proc):
    probe.listen("/clock", Clock)
    assert spin_until(executor, lambda: probe.received["/clock"] or proc.poll() is not None,
                      timeout=START_TIMEOUT)
    assert proc.poll() is None, proc.communicate()[0]


def test_a_second_sim_of_the_same_name_is_refused(executor, probe, spin_until, sim_process):
    first = sim_process("--ros-args", "-p", "status_period:=0.0")
    running(executor, spin_until, probe, first)
    # (past the first one's own start-up check: graph.WINDOW of wall, in sim time at factor 1)
    assert spin_until(executor, lambda: probe.received["/clock"][-1].clock.sec > graph.WINDOW,
                      timeout=START_TIMEOUT)
    rc, out = finish(sim_process(), None)
    assert rc == 2, out
    assert "another node named /vibro_sim already runs" in out and "Traceback" not in out
    rc, out = finish(first, signal.SIGINT)   # the first one was not disturbed
    assert rc == 0, out


def test_a_shared_wildcard_section_is_ignored_with_one_warning(executor, probe, spin_until,
                                                               sim_process, tmp_path):
    shared = tmp_path / "stack.yaml"
    shared.write_text('/**:\n  ros__parameters: {use_sim_time: false, frame_prefix: "", '
                      'robot_radius: 0.3}\n')
    proc = sim_process("--ros-args", "--params-file", str(shared), "-p", "status_period:=0.0")
    running(executor, spin_until, probe, proc)
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out
    assert out.count("ignoring parameter(s)") == 1 and "'robot_radius'" in out


def test_a_params_file_for_another_node_says_it_sets_nothing(executor, probe, spin_until,
                                                             sim_process, tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text("other_node:\n  ros__parameters: {m1: 50.0}\n")
    proc = sim_process("--ros-args", "--params-file", str(other), "-p", "status_period:=0.0")
    running(executor, spin_until, probe, proc)
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "has no section for /vibro_sim" in out and "sets nothing here" in out


@pytest.mark.parametrize("args, message", [
    (["-p", "record:="], "Couldn't parse parameter override rule: '-p record:='"),
    (["--params-file", "EMPTY"], "'ros__parameters' must be a mapping"),
    (["--params-file", "MALFORMED"], "not valid YAML"),
    (["--params-file", "/no/such/file.yaml"], "does not exist"),
    (["-p", "excitation.y.offset:=1e200"], "more than the model can integrate"),
    (["-p", "max_force:=1e308"], "max_force"),
    (["-p", "max_force:=5e5"], "more than the model can integrate"),
    # Inside no finite range: omega*t overflows, a 1e300 s publish period has no timer.
    (["-p", "excitation.x.omega:=1.0e308"], "excitation.x.omega"),
    (["-p", "publish_rate:=1.0e-300"], "publish_rate"),
    (["-p", "step_periods:=1000000000"], "step_periods"),
    (["-p", "status_period:=1e-9"], "must be 0 (off) or >= 0.1 s"),
    (["-p", "real_time_factor:=1e300"], "real_time_factor"),
])
def test_bad_ros_arguments_are_one_line_and_exit_2(sim_process, tmp_path, args, message):
    (tmp_path / "empty.yaml").write_text("vibro_sim:\n  ros__parameters:\n")
    (tmp_path / "malformed.yaml").write_text("vibro_sim:\n  ros__parameters: {m1: [1, \n")
    files = {"EMPTY": str(tmp_path / "empty.yaml"), "MALFORMED": str(tmp_path / "malformed.yaml")}
    rc, out = finish(sim_process("--ros-args", *[files.get(a, a) for a in args]), None)
    assert rc == 2, out
    errors = [line for line in out.splitlines() if line.startswith(("sim: ", "vibro-sim: "))]
    assert len(errors) == 1 and message in errors[0], out
    assert "Traceback" not in out


def pause_client(executor, spin_until, probe):
    """A client of the sim's ~/pause, matched (the wait for the sim to start and for discovery
    stays out of any answer's timing)."""
    client = probe.create_client(SetBool, "/vibro_sim/pause")
    assert spin_until(executor, client.service_is_ready, timeout=START_TIMEOUT)
    return client


def ask_pause(executor, spin_until, client) -> tuple[float, float]:
    """~/pause false (unchanged) asked once: (wall seconds to the answer, the sim time [s] the
    answer reports)."""
    start = time.monotonic()
    future = client.call_async(SetBool.Request(data=False))
    assert spin_until(executor, future.done, timeout=START_TIMEOUT), "~/pause never answered"
    wall = time.monotonic() - start
    response = future.result()
    assert response.success, response.message
    return wall, float(response.message.split(" sim time ", 1)[1].split()[0])


def answers_promptly(executor, spin_until, probe, call_service) -> float:
    """Wall seconds the sim takes to answer ~/pause (false: unchanged), once it is matched."""
    return ask_pause(executor, spin_until, pause_client(executor, spin_until, probe))[0]


def test_a_huge_real_time_factor_keeps_the_node_responsive(executor, probe, spin_until,
                                                           sim_process, call_service):
    proc = sim_process("--ros-args", "-p", "status_period:=0.0")
    running(executor, spin_until, probe, proc)
    request = SetParameters.Request(parameters=[
        Parameter("real_time_factor", value=1e6).to_parameter_msg()])
    assert call_service(probe, SetParameters, "/vibro_sim/set_parameters",
                        request).results[0].successful
    for _ in range(3):
        assert answers_promptly(executor, spin_until, probe, call_service) < RESPONSIVE
    request.parameters = [Parameter("real_time_factor", value=1.0).to_parameter_msg()]
    assert call_service(probe, SetParameters, "/vibro_sim/set_parameters",
                        request).results[0].successful     # and it can be set back
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out


def test_a_tiny_publish_rate_as_fast_as_possible_keeps_services_answering(
        executor, spin_until, probe, sim_process):
    # One publish period is 1000 s of sim time (10^6 physics steps); the sim steps it a slice
    # at a time and serves its services in between. Measured in sim time, so load cannot fail
    # it: a sim that answered only at publish instants would report multiples of 1000 s, each
    # answer a whole period after the one before.
    period = 1000.0
    proc = sim_process("--ros-args", "-p", f"publish_rate:={1.0 / period}",
                       "-p", "real_time_factor:=0.0", "-p", "status_period:=0.0")
    client = pause_client(executor, spin_until, probe)   # (no /clock for 1000 s of sim time)
    times = [ask_pause(executor, spin_until, client)[1] for _ in range(4)]
    assert times == sorted(times), times
    assert all(b - a < period for a, b in zip(times, times[1:])), times
    assert any(t % period for t in times), times   # answered between publish instants
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out


def test_oversize_wrenches_from_two_flooders_are_refused_and_commands_still_held(
        executor, probe, spin_until, sim_process, wait_matched, ros_env):
    # Campaign attack 15.22 in small: two other processes flood 30-64 kB frame ids (reliable and
    # best-effort), then a normal command comes: it is held, the floods are counted as refused.
    proc = sim_process("--ros-args", "-p", "status_period:=0.0")
    running(executor, spin_until, probe, proc)
    diagnostics = probe.listen("/diagnostics", DiagnosticArray)
    assert wait_matched(executor, diagnostics, timeout=START_TIMEOUT)
    floods = [subprocess.Popen([sys.executable, str(FLOODER), "--qos", qos, "--seconds", "1.0",
                                "--seed", str(seed)], env=ros_env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
              for seed, qos in enumerate(("reliable", "best_effort"))]
    outs = [flood.communicate(timeout=START_TIMEOUT)[0] for flood in floods]
    assert all(flood.returncode == 0 and "sent " in out for flood, out in zip(floods, outs)), outs
    pub = probe.create_publisher(WrenchStamped, "wrench", 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    command = WrenchStamped()
    command.header.frame_id = "base_link"
    command.wrench.force.x = 5.0
    probe.received["/diagnostics"].clear()

    def report() -> dict[str, str]:
        got = probe.received["/diagnostics"]
        return {kv.key: kv.value for kv in got[-1].status[0].values} if got else {}

    def held() -> bool:
        pub.publish(command)
        return report().get("command_active") == "True"

    assert spin_until(executor, held, timeout=START_TIMEOUT)
    values = report()
    assert int(values["rejected_oversize"]) > 0
    assert int(values["commands_received"]) > int(values["commands_rejected"])
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out
    assert "oversize: " in out and "more than the 1024 a wrench command may take" in out


def test_duration_inf_runs_until_interrupted(executor, probe, spin_until, sim_process):
    proc = sim_process("--duration", "inf", "--ros-args", "-p", "status_period:=0.0")
    running(executor, spin_until, probe, proc)
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out
