"""Hostile input and bounds of the recording tools: a malformed message does not end
``record``, split sizes and durations have minimums, a loop of ``play`` takes a minimum
period, ``recover`` survives full and read-only disks and a second run."""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bagcheck import stop_process
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from std_msgs.msg import UInt8

from test_recording_recorder import run
from vibro_ros.recording.lock import LOCK_FILE, RECOVERING, BagLock
from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.play import MIN_LOOP_PERIOD, Player
from vibro_ros.recording.reader import BagReader
from vibro_ros.recording.recorder import Recorder
from vibro_ros.recording.recover import recover
from vibro_ros.recording.writer import BagOptions

REPO = Path(__file__).resolve().parents[2]
TIMEOUT = 20.0
NS = f"/rec_hostile_{os.getpid()}"
FOUR_BYTES = b"\x00\x01\x00\x00"


def raw_messages(bag: Path) -> list[tuple[str, bytes]]:
    """(topic, payload) of every message in the bag, not decoded (mcap's own reader)."""
    out = []
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as f:
            out += [(c.topic, bytes(m.data)) for _, c, m in make_reader(f).iter_messages()]
    return out


def test_record_keeps_malformed_messages_as_they_came_and_runs_on(tmp_path, ros_context,
                                                                  executor, wait_matched, ros_env):
    """The four bytes on wrench and on odom used to end record with a struct.error."""
    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, "-m", "vibro_ros.recording.record_node", "-o",
                             str(bag), "--namespace", NS, "odom", "wrench"], env=ros_env,
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    node = Node("hostile_publisher", context=ros_context, namespace=NS)
    executor.add_node(node)
    try:
        pubs = [node.create_publisher(cls, topic, QoSProfile(depth=100))
                for cls, topic in ((WrenchStamped, "wrench"), (Odometry, "odom"))]
        for pub in pubs:
            assert wait_matched(executor, pub, timeout=TIMEOUT)
        good = [WrenchStamped(), Odometry()]
        good[1].header.frame_id, good[1].child_frame_id = "odom", "base_link"
        for _ in range(3):
            for pub, msg in zip(pubs, good):
                pub.publish(FOUR_BYTES)
                pub.publish(msg)
        for pub in pubs:
            assert pub.wait_for_all_acked(Duration(seconds=TIMEOUT))
    finally:
        executor.remove_node(node)
        node.destroy_node()
        code, out, _ = stop_process(proc, signal.SIGINT, TIMEOUT)
    assert code == 0 and "Traceback" not in out, out
    assert "6 malformed, recorded as they came" in out
    messages = raw_messages(bag)
    for topic in (f"{NS}/wrench", f"{NS}/odom"):
        payloads = [data for t, data in messages if t == topic]
        assert len(payloads) == 6 and payloads.count(FOUR_BYTES) == 3
    # /tf only from the odometry that is one
    assert sum(t == "/tf" for t, _ in messages) == 3
    assert read_metadata(bag).message_count == 15


def unfinished_bag(tmp_path: Path) -> Path:
    """What a SIGKILL leaves: a copy of a live split bag (files unfinished, lock unlocked)."""
    bag, copy = tmp_path / "live", tmp_path / "bag"
    recorder = Recorder(bag, BagOptions(split_duration=50_000_000), background=False).open()
    run(recorder, 120)  # 0.12 s: two files finished, the third open
    recorder.flush()
    shutil.copytree(bag, copy)
    recorder.close()
    return copy


def files_of(bag: Path) -> dict[str, bytes]:
    """Every file of the bag and its bytes (the lock file's: whether it is there: it names
    its last holder)."""
    return {p.name: b"" if p.name == LOCK_FILE else p.read_bytes() for p in sorted(bag.iterdir())}


def recover_on_a_mount(tmp_path: Path, bag: Path, ros_env, then: str) -> tuple[subprocess.CompletedProcess, Path]:
    """``recover`` of a copy of ``bag`` on a 4 MB tmpfs of its own (a mount namespace,
    ``unshare -Urm``), after the shell commands ``then`` ($M: the mount); the copy is copied
    back out to tmp_path/after for the checks."""
    mount, after = tmp_path / "mount", tmp_path / "after"
    mount.mkdir()
    after.mkdir()
    script = (f"M={mount}; mount -t tmpfs -o size=4m tmpfs $M && cp -a {bag} $M/bag && {then}; "
              f"{sys.executable} -m vibro_ros.recording.recover $M/bag; rc=$?; "
              f"cp -a $M/bag/. {after}/; exit $rc")
    done = subprocess.run(["unshare", "-Urm", "sh", "-c", script], env=ros_env, cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    return done, after


def test_recover_on_a_full_disk_says_so_and_leaves_the_bag_as_it_was(tmp_path, can_mount, ros_env):
    bag = unfinished_bag(tmp_path)
    done, after = recover_on_a_mount(tmp_path, bag, ros_env,
                                     "dd if=/dev/zero of=$M/fill bs=4k 2>/dev/null; true")
    assert done.returncode == 1, done.stdout + done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert "No space left on device" in line and "Traceback" not in done.stderr
    assert "recover " not in line.split("recover:", 1)[1]   # no advice to run what failed
    assert files_of(after) == files_of(bag)
    assert not list(after.glob("*.recovering"))


def test_recover_on_a_read_only_filesystem_is_one_line(tmp_path, can_mount, ros_env):
    bag = unfinished_bag(tmp_path)
    done, after = recover_on_a_mount(tmp_path, bag, ros_env, "mount -o remount,ro $M")
    assert done.returncode == 1, done.stdout + done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert "read-only" in line and "Traceback" not in done.stderr
    assert files_of(after) == files_of(bag)
    recover(bag)                                   # a whole bag there is reported as whole
    (tmp_path / "again").mkdir()
    whole, _ = recover_on_a_mount(tmp_path / "again", bag, ros_env, "mount -o remount,ro $M")
    assert whole.returncode == 0 and "nothing changed" in whole.stdout, whole.stderr


def test_a_bag_being_recovered_is_refused_by_a_second_recover(tmp_path, ros_env):
    bag = unfinished_bag(tmp_path)
    lock = BagLock(bag, RECOVERING).acquire()      # as a running recover holds it
    try:
        done = subprocess.run([sys.executable, "-m", "vibro_ros.recording.recover", str(bag)],
                              env=ros_env, cwd=REPO, capture_output=True, text=True, timeout=60)
    finally:
        lock.release(finished=False)
    assert done.returncode == 2 and "being recovered now" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def test_two_concurrent_recovers_leave_one_whole_bag(tmp_path, ros_env):
    """They raced and left the bag without metadata and with the lock (FileNotFoundError)."""
    bag = unfinished_bag(tmp_path)
    procs = [subprocess.Popen([sys.executable, "-m", "vibro_ros.recording.recover", str(bag)],
                              env=ros_env, cwd=REPO, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(timeout=60), *p.communicate()) for p in procs]
    codes = sorted(rc for rc, _, _ in results)
    assert codes in ([0, 0], [0, 2]), results
    assert all("Traceback" not in err for _, _, err in results)
    assert not (bag / LOCK_FILE).exists() and not list(bag.glob("*.recovering"))
    assert read_metadata(bag).message_count == 4 * 120


def test_a_loop_of_a_bag_spanning_no_time_takes_the_minimum_period(tmp_path, ros_context,
                                                                   monkeypatch):
    """Every message at one instant; --loop published 38,000 a second.
    Each pass now waits until MIN_LOOP_PERIOD after its start (the waits are recorded: no
    wall-time assertion)."""
    with Recorder(tmp_path / "bag", background=False, derive_tf=False) as recorder:
        for i in range(3):
            recorder.record("/same_instant", UInt8(data=i), 1_000_000)
    waits: list[float] = []
    with BagReader(tmp_path / "bag") as bag:
        player = Player(bag, argparse.Namespace(rate=1.0, loop=True, start_offset=0.0,
                                                clock=0.0, topics=None, wait_for_subscribers=0.0),
                        context=ros_context)
        starts = []
        real_monotonic = time.monotonic

        def wait(due, ok):
            waits.append(due - starts[-1])
            return True
        monkeypatch.setattr(player, "_wait", wait)
        monkeypatch.setattr(time, "monotonic", lambda: starts.append(real_monotonic()) or starts[-1])
        try:
            player.play(lambda: player.published < 12)
        finally:
            monkeypatch.undo()
            player.destroy_node()
    assert player.published == 12                 # four passes of three
    loop_waits = [w for w in waits if w > 0.0]
    assert len(loop_waits) == 4 and all(w == pytest.approx(MIN_LOOP_PERIOD) for w in loop_waits)
