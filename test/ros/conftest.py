"""Fixtures for the sim-node tests: in-process sims and fleets, a probe node that collects
messages, service calls, params files and a sim started as a subprocess.

The isolation (own context, own ROS_DOMAIN_ID, loopback only) comes from test/conftest.py.
"""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter
from simcheck import PROCESS_TIMEOUT, REPO_ROOT, Probe, sim_command, sim_overrides
from upstream import ros_workspace  # noqa: F401  (session: this package built with colcon)

from vibro_ros.ros.fleet import Fleet, make_robots
from vibro_ros.ros.fleet_world import serve
from vibro_ros.ros.sim_node import VibroSim
from vibro_ros.ros.standard import simulation_interfaces


@pytest.fixture
def si():
    """The simulation_interfaces message and service modules (skips where not installed)."""
    modules = simulation_interfaces()
    if modules is None:
        pytest.skip("simulation_interfaces is not installed (scripts/bootstrap.sh builds it into "
                    "the venv; a full ROS 2 install has it)")
    return modules


@pytest.fixture
def fleet(ros_context, executor):
    """``fleet(count, prefix) -> Fleet`` with its standard services, stepped by the test;
    ``fleet.destroy(f)`` ends one early."""
    made = []

    def destroy(node: Fleet) -> None:
        made.remove(node)
        for n in (*node.robots, node):
            executor.remove_node(n)
            if n is not node:
                n.close()
            n.destroy_node()

    def build(count: int, prefix: str) -> Fleet:
        robots = make_robots(count, prefix, overrides=[Parameter("status_period", value=0.0)],
                             context=ros_context)
        node = Fleet(robots, run_timer=False, context=ros_context)
        serve(node)
        for n in (*robots, node):
            executor.add_node(n)
        made.append(node)
        return node

    build.destroy = destroy
    yield build
    for node in list(made):
        destroy(node)


@pytest.fixture
def make_sim(ros_context, executor):
    """``make_sim(namespace='', run_timer=False, **params) -> VibroSim`` added to ``executor``.

    By default nothing steps by itself (``run_timer=False``): the test calls ``advance``.
    The status log is off unless asked for (status_period 0).
    """
    nodes = []

    def factory(namespace: str = "", run_timer: bool = False, **params):
        params.setdefault("status_period", 0.0)
        node = VibroSim(context=ros_context, namespace=namespace, run_timer=run_timer,
                        parameter_overrides=sim_overrides(**params))
        executor.add_node(node)
        nodes.append(node)
        return node

    yield factory
    for node in nodes:
        executor.remove_node(node)
        node.close()
        node.destroy_node()


@pytest.fixture
def probe(ros_context, executor):
    """A :class:`Probe` node in ``executor``."""
    node = Probe(ros_context)
    executor.add_node(node)
    yield node
    executor.remove_node(node)
    node.destroy_node()


@pytest.fixture
def call_service(executor, spin_until):
    """``call_service(node, srv_type, name, request) -> response`` (spinning ``executor``)."""
    clients = []

    def call(node, srv_type, name, request):
        client = node.create_client(srv_type, name)
        clients.append((node, client))
        assert spin_until(executor, client.service_is_ready), f"service {name} not available"
        future = client.call_async(request)
        assert spin_until(executor, future.done), f"no response from {name}"
        return future.result()

    yield call
    for node, client in clients:
        node.destroy_client(client)


@pytest.fixture
def params_file(tmp_path):
    """``params_file(name='params.yaml', **params) -> Path``: config/default.yaml with
    ``params`` changed ('__' separates levels: ``excitation__x__amplitude=0.0``)."""

    def write(name: str = "params.yaml", **params) -> Path:
        document = yaml.safe_load((REPO_ROOT / "config" / "default.yaml").read_text())
        (section,) = document.values()  # the one node entry ('/**/vibro_sim')
        section = section["ros__parameters"]
        for key, value in params.items():
            *parents, leaf = key.split("__")
            target = section
            for parent in parents:
                target = target.setdefault(parent, {})
            target[leaf] = value
        path = tmp_path / name
        path.write_text(yaml.safe_dump(document))
        return path

    return write


@pytest.fixture
def sim_process(ros_env):
    """``sim_process(*args) -> Popen`` of the sim (stdout and stderr captured as text);
    a process still running at the end is interrupted, then killed."""
    procs = []

    def start(*args: str) -> subprocess.Popen:
        env = dict(ros_env)
        env.setdefault("PYTHONPATH", str(REPO_ROOT))
        proc = subprocess.Popen([*sim_command(), *args], env=env, cwd=REPO_ROOT, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        procs.append(proc)
        return proc

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.communicate(timeout=PROCESS_TIMEOUT)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
