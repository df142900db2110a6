"""The in-process harness: the sim node, an observer and the test's own nodes in one
executor, stepped in sim time in lockstep (see :mod:`vibro_ros.testing.lockstep`).

Usage (the pytest fixture ``vibro_sim`` builds this for you)::

    with RosIsolation() as iso, SimHarness(iso.context, params={"excitation.x.amplitude": 0.0}) as sim:
        node = sim.add_node(MyController(context=sim.context))
        sim.advance(2.0)                                  # 2 s of sim time, as fast as possible
        assert sim.run_until(lambda: sim.odom.x > 0.1, timeout_sim=5.0)
        assert sim.never_failed and sim.mean_speed(1.0) > 0.05
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping, TypeVar

from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.config import Scenario, load_scenario
from vibro_ros.ros.sim_node import VibroSim
from vibro_ros.testing.isolation import HarnessError
from vibro_ros.testing.lockstep import Lockstep, spin_until, wait_matched
from vibro_ros.testing.observe import Observer, SimView

DEFAULT_WALL_TIMEOUT = 10.0   # [s] wall, for any DDS wait: generous for a loaded 2-core box
NodeT = TypeVar("NodeT", bound=Node)
EXECUTORS = {"events": EventsExecutor, "single": SingleThreadedExecutor}


def sim_parameters(params: Mapping[str, Any] | None, bag: str | Path | None) -> list[Parameter]:
    """ROS parameter overrides of the sim: ``params`` (flat names, ``excitation.x.amplitude``),
    the status log off unless asked for, ``record`` = ``bag`` when given."""
    values: dict[str, Any] = {"status_period": 0.0}
    values.update(params or {})
    if bag is not None:
        values["record"] = str(bag)
    return [Parameter(name, value=value) for name, value in values.items()]


def as_scenario(scenario: Scenario | str | Path | None) -> Scenario | None:
    """A scenario, or the scenario file at that path loaded (None: the node's default)."""
    if scenario is None or isinstance(scenario, Scenario):
        return scenario
    return load_scenario(scenario)


class SimHarness(SimView):
    """The sim and the test's nodes in one executor on ``context``, stepped by the test.

    Parameters
    ----------
    context : rclpy.context.Context
        An initialised context (a :class:`~vibro_ros.testing.RosIsolation`'s).
    scenario : Scenario, path or None
        Parameter defaults of the sim (None: config/default.yaml).
    params : mapping, optional
        Parameter overrides by flat name, e.g. ``{"excitation.x.amplitude": 0.0}``.
    namespace : str
        Namespace of the sim (and of the observer).
    bag : path, optional
        Record the run there (the sim's in-process recorder: every publish instant, the
        commands it received and its diagnostics); the bag is finished by :meth:`close`.
    wall_timeout : float
        Longest wall time [s] any wait for DDS may take before :class:`HarnessError`.
    executor : {"events", "single"}
        rclpy's EventsExecutor (default: a fraction of the overhead per callback) or its
        SingleThreadedExecutor; both run the loop in the same order (docs/testing.md).
    """

    def __init__(self, context, *, scenario: Scenario | str | Path | None = None,
                 params: Mapping[str, Any] | None = None, namespace: str = "",
                 bag: str | Path | None = None,
                 wall_timeout: float = DEFAULT_WALL_TIMEOUT, executor: str = "events") -> None:
        self.context = context
        self.bag = Path(bag) if bag is not None else None
        self.wall_timeout = wall_timeout
        self.failures: list[str] = []     # each model failure, as the sim describes it
        if executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {sorted(EXECUTORS)}, got {executor!r}")
        self.executor = EXECUTORS[executor](context=context)
        self._nodes: list[Node] = []
        self.node = VibroSim(context=context, namespace=namespace, run_timer=False,
                             scenario=as_scenario(scenario),
                             parameter_overrides=sim_parameters(params, bag))
        if executor == "events":
            self.node.control.synchronous()   # the EventsExecutor runs no coroutine services
        self._own(self.node)
        self.lockstep = Lockstep(self.executor, wall_timeout)
        settings = self.node.settings
        ratio = settings.physics_rate / settings.publish_rate
        if abs(ratio - round(ratio)) > 1e-9:
            self.close()
            raise HarnessError(f"physics_rate {settings.physics_rate:g} Hz is not a whole "
                               f"multiple of publish_rate {settings.publish_rate:g} Hz: the "
                               "harness steps one publish period at a time")
        self._steps_per_publish = round(ratio)
        self.observer = self._own(Observer(context, namespace, clock=False))
        self.lockstep.track(self.node)
        self.lockstep.track(self.observer)
        clock = self.node.outputs.publishers.get("/clock")
        if clock is not None:
            self.lockstep.defer(clock)

    def _own(self, node: NodeT) -> NodeT:
        self.executor.add_node(node)
        self._nodes.append(node)
        return node

    # ------------------------------------------------------------------ the test's nodes
    def add_node(self, node: NodeT) -> NodeT:
        """Put ``node`` (made on :attr:`context`) in the loop, on sim time; returns it.

        ``use_sim_time`` is switched on if it is not, so its clock and timers follow the
        sim's /clock. Its publishers and subscriptions are matched before this returns; the
        harness destroys it in :meth:`close`.
        """
        self._adopt(node)
        self.lockstep.track(node)
        return node


    # ------------------------------------------------------------------ stepping
    @property
    def sim_time(self) -> float:
        """Sim time [s]."""
        return self.node.sim_time

    def advance(self, seconds: float) -> float:
        """Step ``seconds`` of sim time, publish instant by publish instant, letting every
        node in the executor take and answer each instant before the physics goes on.
        A model failure does not stop sim time (the sim publishes its last good state until
        ~/reset, or resets itself with ``auto_reset``): see :attr:`failures`. Returns the
        sim time [s]."""
        if not seconds >= 0:
            raise ValueError(f"seconds must be >= 0, got {seconds!r}")
        node = self.node
        target = node.stats.steps + round(seconds * node.settings.physics_rate)
        while node.stats.steps < target:
            self._step(target)
        return self.sim_time

    def run_until(self, predicate: Callable[[], bool], timeout_sim: float) -> bool:
        """Step until ``predicate()`` is true: True; False once ``timeout_sim`` [s] of sim
        time have passed or the model failed on the way. The predicate is checked after each publish
        instant, from the first one on (so ``sim.odom`` is never None in it)."""
        if not timeout_sim > 0:
            raise ValueError(f"timeout_sim must be > 0 s, got {timeout_sim!r}")
        node = self.node
        target = node.stats.steps + round(timeout_sim * node.settings.physics_rate)
        failures = len(self.failures)
        while node.stats.steps < target and len(self.failures) == failures:
            self._step(target)
            if self.observer.odom_stream and predicate():
                return True
        return False

    def _step(self, target: int) -> None:
        """Up to the next publish instant (or ``target``), then settle the executor."""
        node, n = self.node, self._steps_per_publish
        self.lockstep.refresh()
        steps = node.stats.steps
        end = min(target, (steps // n + 1) * n)
        node.advance((end - steps) / node.settings.physics_rate)
        for count in range(len(self.failures), node.stats.model_failures):
            # (with auto_reset the fault is already cleared: only the count tells)
            self.failures.append(str(node.fault) if node.fault is not None else
                                 f"model failure {count + 1} before sim time "
                                 f"{self.sim_time:.3f} s (reset by auto_reset)")
        self.lockstep.settle()

    def spin_until(self, predicate: Callable[[], bool], timeout: float | None = None) -> bool:
        """Spin (without stepping) until ``predicate()``; False after ``timeout`` [s] wall
        (default :attr:`wall_timeout`). For service calls and other wall-time waits."""
        return spin_until(self.executor, predicate, self.wall_timeout if timeout is None
                          else timeout)

    def wait_matched(self, endpoint, count: int = 1, timeout: float | None = None) -> bool:
        """Spin until ``endpoint`` (publisher or subscription) is matched with ``count``
        others; False after ``timeout`` [s] wall."""
        return wait_matched(self.executor, endpoint, count,
                            self.wall_timeout if timeout is None else timeout)

    # ------------------------------------------------------------------ checks
    @property
    def scenario(self) -> Scenario:
        """The robot the sim runs (its model parameters and settings, overrides applied)."""
        node = self.node
        return Scenario(params=node.stepper.params, settings=node.settings,
                        source=f"the sim {node.get_fully_qualified_name()}")

    @property
    def distance(self) -> float:
        """Travel [m] since the sim started, across resets."""
        return self.node.distance

    @property
    def never_failed(self) -> bool:
        """True while the model has never failed (see :attr:`failures`)."""
        return not self.failures

    # ------------------------------------------------------------------ life cycle
    def close(self) -> None:
        """Publish (and record) a last diagnostics message, finish the bag, destroy every node
        of the harness and stop the executor. Safe to call twice."""
        nodes, self._nodes = self._nodes, []
        if not nodes:
            return
        if self.context.ok():
            # The run's summary (failures, commands, mode shares) as the last diagnostics
            # message: into the bag too, whatever the wall-clock diagnostics timer managed.
            self.node.diagnostics_callback()
            self.lockstep.settle()   # nothing in flight while the nodes go
        self.node.close()
        for node in reversed(nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown(timeout_sec=1.0)

    def __enter__(self) -> "SimHarness":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
