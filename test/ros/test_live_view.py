"""The live Foxglove view (foxglove_port): Foxglove's own npm client (@foxglove/ws-protocol with
ws, decoding with @foxglove/rosmsg + @foxglove/rosmsg2-serialization; test/ros/foxglove/)
against the sim as a subprocess: the same CDR bytes as on DDS, ros2msg schemas, sim time,
parameters get/set, client publishing on wrench; a taken port; loopback only; TCP_NODELAY.

The npm packages (pinned in test/ros/foxglove/package.json) are installed once into a cache
directory outside the work tree; without node and npm (or without the registry) the client
tests are skipped.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import time
from pathlib import Path

import psutil
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from simcheck import diagnostics_values, finish

from vibro_ros.messages.schema import MessageDefinitions
from vibro_ros.ros.live_view import set_nodelay

pytest.importorskip("foxglove")

CLIENT_DIR = Path(__file__).resolve().parent / "foxglove"
NPM_TIMEOUT = 50.0    # [s] a first install downloads the packages
START_TIMEOUT = 60.0   # [s] wall
NS = f"/live{os.getpid()}"   # of this run's own: another run on the same domain may have /odom


@pytest.fixture(scope="session")
def foxglove_client() -> Path:
    """node_modules of the pinned Foxglove client, in a cache directory (installed once)."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if node is None or npm is None:
        pytest.skip("node and npm are needed for Foxglove's own client")
    manifest = (CLIENT_DIR / "package.json").read_bytes()
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    home = cache / "vibro_ros" / f"foxglove-client-{hashlib.sha256(manifest).hexdigest()[:12]}"
    modules = home / "node_modules"
    if not (modules / "@foxglove" / "ws-protocol").is_dir():
        home.mkdir(parents=True, exist_ok=True)
        (home / "package.json").write_bytes(manifest)
        done = subprocess.run([npm, "install", "--no-audit", "--no-fund", "--ignore-scripts"],
                              cwd=home, capture_output=True, text=True, timeout=NPM_TIMEOUT)
        if done.returncode != 0:
            pytest.skip(f"npm install of the Foxglove client failed: {done.stderr[-500:]}")
    return modules


def cdr_stamp_ns(data: bytes) -> int:
    """header.stamp [ns] of a little-endian CDR message that starts with a std_msgs/Header:
    read in place, so the probe keeps up with the sim on a loaded machine."""
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nanosec


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_sim(sim_process, port: int, *params: str, sim_executor: str = "single"):
    args = ["--executor", sim_executor, "--ros-args", "-r", f"__ns:={NS}", "-p", f"foxglove_port:={port}",
            "-p", "status_period:=0.0"]
    for p in params:
        args += ["-p", p]
    return sim_process(*args)


def wait_listening(proc, port: int) -> psutil._common.sconn:
    """The sim's listening socket on ``port`` (polls the process's sockets, no DDS involved)."""
    ps = psutil.Process(proc.pid)
    for _ in range(int(START_TIMEOUT / 0.1)):
        for conn in ps.net_connections(kind="tcp"):
            if conn.status == psutil.CONN_LISTEN and conn.laddr.port == port:
                return conn
        if proc.poll() is not None:
            raise AssertionError(f"the sim exited: {proc.communicate()[0]}")
        time.sleep(0.1)
    raise AssertionError(f"nothing listens on port {port}")


# Both executors of vibro-sim: the EventsExecutor takes no guard condition, so the client's
# parameter sets reach the executor's thread by a timer.
@pytest.mark.parametrize("sim_executor", ["single", "events"])
def test_foxglove_client_gets_the_dds_bytes_parameters_and_drives_the_sim(
        foxglove_client, sim_process, executor, probe, spin_until, wait_matched, tmp_path,
        sim_executor):
    port = free_port()
    proc = start_sim(sim_process, port, sim_executor=sim_executor)
    listening = wait_listening(proc, port)
    assert listening.laddr.ip == "127.0.0.1"  # this machine only, by default
    raw: dict[int, bytes] = {}
    subs = [probe.create_subscription(Odometry, f"{NS}/odom", lambda data: raw.__setitem__(
        cdr_stamp_ns(data), data),
        QoSProfile(depth=1000), raw=True),
        probe.listen(f"{NS}/wrench", WrenchStamped), probe.listen("/diagnostics", DiagnosticArray)]
    for sub in subs:  # (the sim republishes client messages on DDS: /wrench has a publisher)
        assert wait_matched(executor, sub, timeout=START_TIMEOUT)
    schema = tmp_path / "wrench.msg"
    schema.write_text(MessageDefinitions().schema_text("geometry_msgs/msg/WrenchStamped"))
    output = tmp_path / "client.out"   # a file, not a pipe: its 50 kB must not block the client
    with output.open("w") as sink:
        client = subprocess.Popen(["node", str(CLIENT_DIR / "client.js"), f"ws://127.0.0.1:{port}",
                                   f"{NS}/odom", f"{NS}/wrench", str(schema)],
                                  env=dict(os.environ, NODE_PATH=str(foxglove_client)),
                                  stdout=sink, stderr=subprocess.STDOUT)
    try:
        finished = spin_until(executor, lambda: client.poll() is not None, timeout=START_TIMEOUT)
        if not finished:
            client.kill()
        client.wait()
        out = output.read_text()
        if not (finished and client.returncode == 0):
            raise AssertionError(f"client:\n{out}\nsim:\n{finish(proc, signal.SIGINT)[1]}")
        lines = [json.loads(line) for line in out.splitlines()]
        # All 50 wrench messages are republished on DDS, and they reach the sim's own
        # subscription (keep-last 10 like any command topic, so a busy sim may skip some).
        wrenches = probe.received[f"{NS}/wrench"]
        assert spin_until(executor, lambda: len(wrenches) == 50), len(wrenches)
        assert all(m.wrench.force.x == 50.0 for m in wrenches)
        assert spin_until(executor, lambda: any(
            m.status[0].name.startswith(f"{NS}/vibro_sim")
            and int(diagnostics_values(m)["commands_received"]) > 0
            for m in probe.received["/diagnostics"]), timeout=START_TIMEOUT)
    finally:
        if client.poll() is None:
            client.kill()
    rc, sim_out = finish(proc, signal.SIGINT)
    assert rc == 0, sim_out
    odom = [line["odom"] for line in lines if "odom" in line]
    assert len(odom) == 50, out
    # odom is reliable keep-last 10 (docs/ros_interface.md): a probe that falls behind on a
    # loaded machine may miss a sample by design, so the bytes are compared on the samples the
    # probe has, and it must have most of them.
    assert all(o["log_time"] == o["sec"] * 1_000_000_000 + o["nanosec"] for o in odom)
    both = [o for o in odom if o["log_time"] in raw]
    assert len(both) >= len(odom) // 2, (len(both), len(odom))
    for o in both:  # the same CDR bytes as on DDS (DDS pads to a multiple of 4 with zeros)
        fox, dds = base64.b64decode(o["cdr"]), raw[o["log_time"]]
        assert dds[:len(fox)] == fox and not dds[len(fox):].strip(b"\0")
        assert o["x"] == deserialize_message(dds, Odometry).pose.pose.position.x
    (tf,) = [line["tf"] for line in lines if "tf" in line]
    prefix = NS.strip("/") + "/"   # the namespace's frame prefix
    assert {prefix + link for link in ("base_link", "leg1_end", "leg2_end", "feet")} <= set(tf)
    (description,) = [line["description"] for line in lines if "description" in line]
    assert description.startswith("<?xml") and "vibro_robot" in description
    values = {line["id"]: line["parameters"] for line in lines if "parameters" in line}
    assert values["get"] == [{"name": "excitation.x.amplitude", "type": "float64", "value": 100}]
    assert values["set"] == [{"name": "excitation.x.amplitude", "type": "float64", "value": 0}]
    assert "parameters changed: excitation.x.amplitude=0.0" in sim_out


def test_a_taken_port_is_one_clear_error(sim_process):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = start_sim(sim_process, port)
        rc, out = finish(proc, None)
    assert rc == 2, out
    assert f"foxglove_port {port}" in out and "Traceback" not in out


def test_client_sockets_get_tcp_nodelay(make_sim):
    port = free_port()
    sim = make_sim(foxglove_port=port)
    assert set_nodelay(port) == 0                 # nobody connected
    with socket.create_connection(("127.0.0.1", port)):
        for _ in range(100):                      # the server accepts on its own thread
            if set_nodelay(port) == 1:
                break
            time.sleep(0.05)
        else:
            raise AssertionError("the accepted socket never showed up")
    sim.live.close()
