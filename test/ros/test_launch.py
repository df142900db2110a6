"""launch/sim.launch.py where launch_ros is importable (a full ROS 2 install; the PyPI wheels
have no launch): the sim starts in the namespace given, with the driver and the recorder
when asked, and the robot walks."""

from __future__ import annotations

import asyncio
import threading
from pathlib import Path

import pytest
from nav_msgs.msg import Odometry

launch = pytest.importorskip("launch")
pytest.importorskip("launch_ros")

from ament_index_python.packages import PackageNotFoundError, get_package_prefix  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "launch" / "sim.launch.py"
START_TIMEOUT = 60.0  # [s] wall: several processes start and discover each other


def test_launch_file_starts_sim_driver_and_recorder(tmp_path, executor, probe, spin_until):
    try:
        prefix = Path(get_package_prefix("vibro_ros"))
    except PackageNotFoundError:
        pytest.skip("vibro_ros is not in the ament index (build and source the workspace)")
    if not (prefix / "lib" / "vibro_ros" / "sim").is_file():
        pytest.skip("the vibro_ros executables are not installed under lib/vibro_ros")
    bag = tmp_path / "bag"
    probe.listen("/launch_test/odom", Odometry)
    service = launch.LaunchService()
    service.include_launch_description(launch.actions.IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(LAUNCH_FILE)),
        launch_arguments={"namespace": "launch_test", "drive": "true", "record": str(bag)}.items()))
    loop = asyncio.new_event_loop()
    thread = threading.Thread(target=lambda: loop.run_until_complete(service.run_async()))
    thread.start()
    try:
        odom = probe.received["/launch_test/odom"]
        assert spin_until(executor, lambda: len(odom) > 200, timeout=START_TIMEOUT)
        assert odom[-1].header.frame_id == "launch_test/odom"
        assert odom[-1].pose.pose.position.x > odom[0].pose.pose.position.x  # the driver walks it
    finally:
        loop.call_soon_threadsafe(service.shutdown)
        thread.join(timeout=START_TIMEOUT)
    assert (bag / "metadata.yaml").is_file()
