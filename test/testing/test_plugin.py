"""A failing test leaves a bag that the independent readers open, its path in the report;
a passing test leaves none."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

REPO_ROOT = Path(__file__).resolve().parents[2]
FAILING = REPO_ROOT / "examples" / "vibro_examples" / "test" / "test_fails_on_purpose.py"
PYTEST_TIMEOUT = 300.0   # [s] wall for a pytest subprocess on a busy 2-core box


def run_pytest(tmp_path: Path, *args: str, fail_on_purpose: bool = True):
    env = dict(os.environ, VIBRO_EXAMPLES_FAIL_ON_PURPOSE="1" if fail_on_purpose else "0")
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q",
         "--basetemp", str(tmp_path / "basetemp"), *args],
        cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=PYTEST_TIMEOUT)


def odom_by_mcap(bag: Path) -> list:
    (path,) = bag.glob("*.mcap")
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()], validate_crcs=True)
        return [decoded for _, channel, _, decoded in reader.iter_decoded_messages()
                if channel.topic == "/odom"]


def odom_by_rosbags(bag: Path) -> list:
    with RosbagsReader(bag) as reader:
        store = get_typestore(Stores.EMPTY)
        for connection in reader.connections:
            store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        return [store.deserialize_cdr(data, c.msgtype) for c, _, data in reader.messages()
                if c.topic == "/odom"]


def test_a_failing_test_leaves_a_bag_the_readers_open(tmp_path):
    bags = tmp_path / "bags"
    result = run_pytest(tmp_path, str(FAILING), "--vibro-bag-dir", str(bags))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "1 failed" in result.stdout and "vibro_ros bag" in result.stdout
    (reported,) = re.findall(r"^(/\S+/bag)  \(finished at teardown", result.stdout, re.M)
    bag = Path(reported)
    assert bag.parent.parent == bags and (bag / "metadata.yaml").is_file()
    by_mcap, by_rosbags = odom_by_mcap(bag), odom_by_rosbags(bag)
    # 3 s of sim time at 100 Hz, the same values through both readers
    assert len(by_mcap) == len(by_rosbags) == 300
    assert by_mcap[-1].pose.pose.position.x == by_rosbags[-1].pose.pose.position.x > 0.1
    assert by_mcap[-1].header.stamp.sec == 3
    with RosbagsReader(bag) as reader:   # the pusher's commands and the run's summary too
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/wrench"] == 300 and counts["/diagnostics"] >= 1


def test_a_passing_or_opted_out_test_leaves_no_bag(tmp_path):
    bags = tmp_path / "bags"
    passing = REPO_ROOT / "examples" / "vibro_examples" / "test" / "test_pusher.py"
    result = run_pytest(tmp_path, f"{passing}::test_zero_target_never_moves_the_robot",
                        "--vibro-bag-dir", str(bags))
    assert result.returncode == 0, result.stdout + result.stderr
    assert not any(bags.rglob("*.mcap"))
    result = run_pytest(tmp_path, str(FAILING), "--vibro-bag-dir", str(bags), "--vibro-no-bag")
    assert result.returncode == 1 and "vibro_ros bag" not in result.stdout
    assert not any(bags.rglob("*.mcap"))
