"""The pytest plugin of :mod:`vibro_ros.testing` (entry point ``pytest11: vibro_ros``).

Installed with vibro_ros, it stays out of the way until a test asks for one of its fixtures:
nothing is imported from ROS and no environment is touched before that. ``-p no:vibro_ros``
switches it off altogether.

Fixtures (function scope):

``vibro_isolation``
    a :class:`~vibro_ros.testing.RosIsolation`: a context on a domain of its own, loopback
    discovery, shut down after the test however it ended.
``vibro_sim``
    a :class:`~vibro_ros.testing.SimHarness` on that context, configured by the test's
    ``@pytest.mark.vibro_sim(scenario=..., params={...}, namespace=..., bag=True)`` marker.
``vibro_sim_factory``
    ``vibro_sim_factory(**options) -> SimHarness``, for several sims or per-call options.
``vibro_sim_process``
    a :class:`~vibro_ros.testing.SimProcess` (the sim as a subprocess), same marker, plus
    ``real_time_factor``.
``vibro_speed_controller``
    ``vibro_speed_controller(sim, **parameters) -> SpeedController``: the speed controller
    (cmd_vel in, the sim's excitation out) in ``sim``'s loop and namespace, its speed map
    computed once per session per robot (session fixture ``vibro_speed_maps``).

Each sim records its run; the bag is kept only when the test fails, and its path is added
to the failure report (section "vibro_ros bag") and to the JUnit XML (property
``vibro_ros_bag``, with any ``junit_family``). Opt out per test with ``bag=False`` in the
marker, for the whole run with ``--vibro-no-bag``; ``--vibro-bag-dir DIR`` keeps failure bags
in DIR (e.g. a CI artifact folder) instead of the test's tmp_path.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

MARKER = "vibro_sim"
BAGS = pytest.StashKey[list]()          # bag paths of the item's sims
FAILED = pytest.StashKey[bool]()        # the item failed before teardown


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("vibro_ros", "vibro_ros test harness")
    group.addoption("--vibro-no-bag", action="store_true", default=False,
                    help="do not record the sims of vibro_ros fixtures (no bag on failure)")
    group.addoption("--vibro-bag-dir", default=None, metavar="DIR",
                    help="keep the bags of failed tests in DIR (default: the test's tmp_path)")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"{MARKER}(scenario=None, params=None, namespace='', bag=True, **options): "
        "options of the vibro_sim / vibro_sim_process fixtures (vibro_ros.testing)")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    report = yield
    if report.when in ("setup", "call") and report.failed:
        item.stash[FAILED] = True
        bags = item.stash.get(BAGS, [])
        if bags:
            lines = [f"{path}  (finished at teardown; open with Foxglove, `ros2 bag info`, "
                     "mcap or rosbags)" for path in bags]
            report.sections.append(("vibro_ros bag", "\n".join(lines)))
            # junitxml writes the properties of the teardown report, which pytest makes
            # from the item's: put them there (once), not on this report only
            props = [("vibro_ros_bag", str(path)) for path in bags]
            item.user_properties.extend(p for p in props if p not in item.user_properties)
    return report


def _options(request: pytest.FixtureRequest) -> dict:
    marker = request.node.get_closest_marker(MARKER)
    if marker is None:
        return {}
    if marker.args:
        raise pytest.UsageError(f"@pytest.mark.{MARKER} takes keyword arguments only, got "
                                f"{marker.args!r} on {request.node.nodeid}")
    return dict(marker.kwargs)


class _Bags:
    """Bag paths for one test's sims: handed out, and removed at teardown if it passed."""

    def __init__(self, request: pytest.FixtureRequest, tmp_path: Path) -> None:
        self.item = request.node
        config = request.config
        self.enabled = not config.getoption("--vibro-no-bag")
        chosen = config.getoption("--vibro-bag-dir")
        name = re.sub(r"[^\w.-]+", "_", self.item.nodeid)[-100:]
        self.root = Path(chosen) / name if chosen else tmp_path / "vibro_bags"
        self.item.stash[BAGS] = []

    def path(self, wanted: bool) -> Path | None:
        if not (self.enabled and wanted):
            return None
        bags = self.item.stash[BAGS]
        path = self.root / (f"bag-{len(bags) + 1}" if bags else "bag")
        if path.exists():  # an earlier run's failure bag in --vibro-bag-dir
            shutil.rmtree(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        bags.append(path)
        return path

    def finish(self) -> None:
        if self.item.stash.get(FAILED, False):
            return
        for path in self.item.stash[BAGS]:
            shutil.rmtree(path, ignore_errors=True)
            log = path.with_name(path.name + ".log")
            if log.exists():
                log.unlink()


@pytest.fixture
def vibro_isolation():
    """An isolated ROS 2 context (own domain id, loopback discovery), shut down after the test."""
    from vibro_ros.testing.isolation import RosIsolation

    with RosIsolation() as isolation:
        yield isolation


@pytest.fixture
def vibro_sim_factory(request, vibro_isolation, tmp_path):
    """``vibro_sim_factory(**options) -> SimHarness`` on the test's context; the marker's
    options are the defaults. Every sim is closed (its bag finished) after the test."""
    from vibro_ros.testing.sim import SimHarness

    defaults = _options(request)
    bags = _Bags(request, tmp_path)
    sims = []

    def make(**options) -> SimHarness:
        merged = {**defaults, **options}
        bag = bags.path(merged.pop("bag", True))
        sim = SimHarness(vibro_isolation.context, bag=bag, **merged)
        sims.append(sim)
        return sim

    try:
        yield make
    finally:
        for sim in reversed(sims):
            sim.close()
        bags.finish()


@pytest.fixture
def vibro_sim(vibro_sim_factory):
    """A :class:`~vibro_ros.testing.SimHarness` with the options of ``@pytest.mark.vibro_sim``."""
    return vibro_sim_factory()


@pytest.fixture
def vibro_sim_process(request, vibro_isolation, tmp_path):
    """A :class:`~vibro_ros.testing.SimProcess` (the sim as a subprocess) with the options of
    ``@pytest.mark.vibro_sim`` (``real_time_factor`` among them)."""
    from vibro_ros.testing.remote import SimProcess

    options = _options(request)
    bags = _Bags(request, tmp_path)
    sim = SimProcess(vibro_isolation, bag=bags.path(options.pop("bag", True)), **options)
    try:
        yield sim
    finally:
        sim.close()
        bags.finish()


@pytest.fixture(scope="session")
def vibro_speed_maps():
    """The session's speed maps (:class:`~vibro_ros.testing.SpeedMaps`): each robot's once."""
    from vibro_ros.testing.speed import SpeedMaps

    return SpeedMaps()


@pytest.fixture
def vibro_speed_controller(vibro_speed_maps):
    """``vibro_speed_controller(sim, speed_map=None, **parameters) -> SpeedController``: the
    speed controller in ``sim``'s loop (see :func:`~vibro_ros.testing.add_speed_controller`),
    with the session's map of the sim's robot."""
    from vibro_ros.testing.speed import add_speed_controller

    def make(sim, speed_map=None, **parameters):
        return add_speed_controller(sim, speed_map, maps=vibro_speed_maps, **parameters)

    return make
