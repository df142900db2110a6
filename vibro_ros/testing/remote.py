"""The cross-process harness: the sim as a subprocess (the installed ``vibro-sim`` program, as a
user runs it), observed and driven from the test over DDS with the helpers of the in-process
harness.

The subprocess steps by itself at ``real_time_factor`` (1.0: real time, as the robot would;
0: as fast as possible), so the test waits on sim time instead of stepping it: ``advance``
returns once /clock has moved on by that much. There is no lockstep across processes: when
a reply lands depends on the scheduler, so runs are not bit-for-bit repeatable (the
in-process :class:`~vibro_ros.testing.SimHarness` is).
"""

from __future__ import annotations

import inspect
import math
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable, Mapping, TypeVar

from rclpy.node import Node

from vibro_ros.config import Scenario, load_scenario
from vibro_ros.ros import parameters
from vibro_ros.testing.isolation import HarnessError, RosIsolation
from vibro_ros.testing.lockstep import spin_until, wait_matched
from vibro_ros.testing.observe import Observer, SimView
from vibro_ros.testing.sim import DEFAULT_WALL_TIMEOUT, EXECUTORS, as_scenario

NodeT = TypeVar("NodeT", bound=Node)
# The sim's topics (docs/ros_interface.md), relative to its namespace
SIM_INPUTS = ("wrench",)
SIM_OUTPUTS = ("odom", "contact", "friction_state", "contact_mode", "robot_markers",
               "diagnostics", "/clock", "/tf")
STOP_TIMEOUT = 30.0          # [s] wall for the sim to finish its bag and exit after SIGINT
DIAGNOSTICS_RATE = 10.0      # [Hz] wall: how soon the test learns of a model failure


def sim_command() -> list[str]:
    """The ``vibro-sim`` script next to this interpreter, else ``python -m vibro_ros.ros.sim_node``."""
    script = Path(sys.executable).parent / "vibro-sim"
    if script.is_file():
        return [str(script)]
    return [sys.executable, "-m", "vibro_ros.ros.sim_node"]


def ros_value(value: Any) -> str:
    """``value`` as the YAML of a ``-p name:=value`` argument."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)
        return text if "." in text or "e" not in text else text.replace("e", ".0e", 1)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise HarnessError(f"parameter value {value!r} of type {type(value).__name__}: only bool, "
                       "int, float and str can be passed to the sim process")


def sim_arguments(*, scenario: Scenario | str | Path | None, params: Mapping[str, Any],
                  namespace: str, real_time_factor: float, bag: Path | None) -> list[str]:
    """ROS arguments of the sim process."""
    values = {"status_period": 0.0, "diagnostics_rate": DIAGNOSTICS_RATE,
              "real_time_factor": float(real_time_factor), **params}
    if bag is not None:
        values["record"] = str(bag)
    args = ["--ros-args"]
    if scenario is not None:
        source = scenario.source if isinstance(scenario, Scenario) else scenario
        args += ["--params-file", str(source)]
    for name, value in values.items():
        args += ["-p", f"{name}:={ros_value(value)}"]
    if namespace:
        args += ["-r", f"__ns:={namespace}"]
    return args


def first_message(sub) -> list:
    """A list that gets an item when ``sub`` takes its first message (its callback is then
    put back as it was)."""
    got: list = []
    callback = sub.callback
    if inspect.iscoroutinefunction(callback):
        async def first(*args):
            got.append(True)
            sub.callback = callback
            return await callback(*args)
    else:
        def first(*args):
            got.append(True)
            sub.callback = callback
            return callback(*args)
    sub.callback = first
    return got


class SimProcess(SimView):
    """The sim in a subprocess on ``isolation``'s domain; the test's nodes in this process.

    Parameters are those of :class:`~vibro_ros.testing.SimHarness`, plus
    ``real_time_factor`` (the subprocess's pacing) and ``log`` (a file for its output; by
    default next to the bag, else discarded). :attr:`returncode` is the exit status after
    :meth:`close`. The executor defaults to "single": the sim paces the run here, so the
    EventsExecutor's lower overhead buys nothing, and with messages still arriving from
    another process while nodes are destroyed it has crashed (segmentation fault).
    """

    def __init__(self, isolation: RosIsolation, *, scenario: Scenario | str | Path | None = None,
                 params: Mapping[str, Any] | None = None, namespace: str = "",
                 bag: str | Path | None = None, real_time_factor: float = 1.0,
                 log: str | Path | None = None, wall_timeout: float = DEFAULT_WALL_TIMEOUT,
                 executor: str = "single") -> None:
        if not real_time_factor >= 0:
            raise ValueError(f"real_time_factor must be >= 0, got {real_time_factor!r}")
        if executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {sorted(EXECUTORS)}, got {executor!r}")
        self.isolation = isolation
        self.context = isolation.context
        self.namespace = namespace
        self._scenario, self._params = scenario, dict(params or {})
        self.bag = Path(bag) if bag is not None else None
        self.real_time_factor = real_time_factor
        self.wall_timeout = wall_timeout
        self.returncode: int | None = None
        if log is None and self.bag is not None:
            log = self.bag.with_name(self.bag.name + ".log")
        self.log = Path(log) if log is not None else None
        self.executor = EXECUTORS[executor](context=self.context)
        self._nodes: list[Node] = []
        self.observer = self._own(Observer(self.context, namespace))
        command = sim_command() + sim_arguments(
            scenario=scenario, params=dict(params or {}), namespace=namespace,
            real_time_factor=real_time_factor, bag=self.bag)
        output = open(self.log, "w") if self.log is not None else subprocess.DEVNULL
        try:
            self.process = subprocess.Popen(command, env=isolation.env, stdout=output,
                                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        finally:
            if output is not subprocess.DEVNULL:
                output.close()
        observer = self.observer
        if not self.spin_until(lambda: (len(observer.odom_stream) >= 2 and observer.clock > 0)
                               or self._exited()):
            self.close()
            raise HarnessError(f"no odom and /clock from the sim process within "
                               f"{wall_timeout:g} s" + self._log_hint())
        if self._exited():
            self.close()
            raise HarnessError(f"the sim process exited with status {self.returncode} "
                               "before its first odom" + self._log_hint())

    def _own(self, node: NodeT) -> NodeT:
        self.executor.add_node(node)
        self._nodes.append(node)
        return node

    def _exited(self) -> bool:
        if self.process.poll() is not None:
            self.returncode = self.process.returncode
            return True
        return False

    def _log_hint(self) -> str:
        return f" (its output: {self.log})" if self.log is not None else ""

    def add_node(self, node: NodeT) -> NodeT:
        """Spin ``node`` (made on :attr:`context`) in the test's executor, on sim time; its
        endpoints on the sim's topics are matched before this returns."""
        self._adopt(node)
        # Matched in the graph is not yet receiving: wait for a first message on each of
        # its subscriptions to the sim (right after discovery Fast DDS may hold a few back).
        outputs = {self.observer.resolve_topic_name(name) for name in SIM_OUTPUTS}
        inputs = {self.observer.resolve_topic_name(name) for name in SIM_INPUTS}
        waiting = {sub.topic_name: first_message(sub) for sub in node.subscriptions
                   if sub.topic_name in outputs}
        if not self.spin_until(lambda: all(got for got in waiting.values())):
            late = sorted(topic for topic, got in waiting.items() if not got)
            raise HarnessError(f"{node.get_name()} received nothing on {', '.join(late)} from "
                               f"the sim process within {self.wall_timeout:g} s")
        for pub in node.publishers:
            if pub.topic_name in inputs and not self.wait_matched(pub):
                raise HarnessError(f"{pub.topic_name} of {node.get_name()} not matched with "
                                   f"the sim process after {self.wall_timeout:g} s")
        return node


    @property
    def scenario(self) -> Scenario:
        """The robot the sim process runs: its scenario with the ``params`` overrides, read
        as the node reads them (the same checks)."""
        base = as_scenario(self._scenario) or load_scenario(parameters.default_scenario_path())
        return parameters.check({**parameters.scenario_defaults(base), **self._params},
                                f"the sim process's parameters ({base.source})")

    # ------------------------------------------------------------------ waiting on sim time
    @property
    def sim_time(self) -> float:
        """The latest /clock received [s]."""
        return self.observer.clock

    def _wall_budget(self, seconds: float) -> float:
        paced = seconds / self.real_time_factor if self.real_time_factor > 0 else 0.0
        return self.wall_timeout + 2.0 * paced

    def advance(self, seconds: float) -> float:
        """Wait until the sim's /clock has moved on by ``seconds``, spinning the test's nodes.
        Returns the sim time [s]."""
        if not seconds >= 0:
            raise ValueError(f"seconds must be >= 0, got {seconds!r}")
        target = self.sim_time + seconds - 1e-9
        self._wait(lambda: self.sim_time >= target, seconds)
        return self.sim_time

    def run_until(self, predicate: Callable[[], bool], timeout_sim: float) -> bool:
        """Spin until ``predicate()``: True; False once ``timeout_sim`` [s] of sim time have
        passed."""
        if not timeout_sim >= 0:
            raise ValueError(f"timeout_sim must be >= 0 s, got {timeout_sim!r}")
        target = self.sim_time + timeout_sim - 1e-9
        self._wait(lambda: predicate() or self.sim_time >= target, timeout_sim)
        return bool(predicate())

    def _wait(self, done: Callable[[], bool], seconds: float) -> None:
        budget = self._wall_budget(seconds)
        if not self.spin_until(lambda: done() or self._exited(), budget):
            raise HarnessError(f"sim time stood at {self.sim_time:.3f} s after {budget:g} s "
                               "wall (paused, or the process is stalled?)" + self._log_hint())
        if self.returncode is not None:
            raise HarnessError(f"the sim process exited with status {self.returncode}"
                               + self._log_hint())

    def spin_until(self, predicate: Callable[[], bool], timeout: float | None = None) -> bool:
        """Spin the test's executor until ``predicate()``; False after ``timeout`` [s] wall."""
        return spin_until(self.executor, predicate, self.wall_timeout if timeout is None
                          else timeout)

    def wait_matched(self, endpoint, count: int = 1, timeout: float | None = None) -> bool:
        """Spin until ``endpoint`` is matched with ``count`` others; False after ``timeout``."""
        return wait_matched(self.executor, endpoint, count,
                            self.wall_timeout if timeout is None else timeout)

    # ------------------------------------------------------------------ checks
    @property
    def distance(self) -> float:
        """Travel [m]: the latest odom's x (the robot starts at 0; ``~/reset`` returns it)."""
        odom = self.odom
        return odom.x if odom is not None else 0.0

    @property
    def failures(self) -> list[str]:
        """Each model failure the sim reported in its diagnostics."""
        return self.observer.faults

    @property
    def never_failed(self) -> bool:
        """No model failure reported, checked on a diagnostics message sent after now."""
        count = self.observer.diagnostics_received
        self.spin_until(lambda: self.observer.diagnostics_received > count or self._exited())
        return not self.observer.faults and self.observer.model_failures == 0

    # ------------------------------------------------------------------ life cycle
    def close(self) -> None:
        """Stop the sim process (SIGINT: it finishes its bag and exits), destroy the test's
        nodes. Safe to call twice."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.returncode = self.process.returncode
        nodes, self._nodes = self._nodes, []
        for node in reversed(nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        if nodes:
            self.executor.shutdown(timeout_sec=1.0)

    def __enter__(self) -> "SimProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

