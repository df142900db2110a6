"""record and play stopped by SIGINT/SIGTERM: at once, cleanly, with everything received
written; interrupted at random moments many times; live bags protected from --overwrite."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from bagcheck import read_mcap_ros2, stop_process

from vibro_ros.recording.metadata import read_metadata

REPO_ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent  # the console scripts of the editable install
TIMEOUT = 60.0  # [s] wall: interpreter start and imports on a busy 2-core box
NS = f"/sig_test_{os.getpid()}"
SAMPLE = REPO_ROOT / "bags" / "default_10s"
# [s] wall, signal to process exit with busy topics: measured 0.1-0.2 s on 2 cores; the limit
# allows a loaded CI machine 15x that and still fails the old wait for quiet (up to 5 s).
STOP_LIMIT = 3.0


def popen(program: str, ros_env, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(VENV_BIN / program), *args], env=ros_env, cwd=REPO_ROOT,
                            text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def read_until(proc: subprocess.Popen, text: str, timeout: float = TIMEOUT) -> str:
    """Output lines until one contains ``text`` (AssertionError after ``timeout``). Reads on
    a thread: a blocking readline cannot time out, and select() misses buffered lines."""
    seen: list[str] = []
    found = threading.Event()

    def read() -> None:
        for line in proc.stdout:
            seen.append(line)
            if text in line:
                found.set()
                return
        found.set()

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    if not found.wait(timeout) or not any(text in line for line in seen):
        raise AssertionError(f"no {text!r} from {proc.args}:\n{''.join(seen)}")
    return "".join(seen)


def stop(proc: subprocess.Popen, signum: int) -> tuple[int, str, float]:
    """Send ``signum``; (exit code, rest of the output, seconds until the process ended)."""
    return stop_process(proc, signum, TIMEOUT)


@pytest.fixture
def busy_sim(ros_env):
    """A sim in its own namespace stepping as fast as it can (topics that never go quiet)."""
    proc = popen("vibro-sim", ros_env, "--ros-args", "-r", f"__ns:={NS}", "-p", "real_time_factor:=0.0",
                 "-p", "publish_clock:=false")
    read_until(proc, "vibro_sim")
    yield proc
    if proc.poll() is None:
        stop(proc, signal.SIGINT)


def assert_clean(code: int, out: str) -> None:
    assert code == 0, out
    for bad in ("Traceback", "RCLError", "Failed to publish", "rosout", "context is invalid"):
        assert bad not in out, out


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_record_stops_at_the_signal_while_topics_are_busy(tmp_path, ros_env, busy_sim, signum):
    bag = tmp_path / "bag"
    proc = popen("vibro-record", ros_env, "-o", str(bag), "--namespace", NS)
    read_until(proc, f"receiving {NS}/odom")  # data flows (subscribing alone is not enough)
    code, out, took = stop(proc, signum)
    assert_clean(code, out)
    assert took < STOP_LIMIT, f"{took:.2f} s to stop:\n{out}"  # was up to 5 s (waiting for quiet)
    assert "closed" in out and "[ERROR]" not in out  # received = written, logged as info
    info = read_metadata(bag)
    assert info.message_count == len(read_mcap_ros2(bag)) > 0


def test_record_interrupted_at_random_moments_exits_cleanly(tmp_path, ros_env, busy_sim):
    rng = random.Random(7)
    for run in range(4):
        bag = tmp_path / f"bag{run}"
        proc = popen("vibro-record", ros_env, "-o", str(bag), "--namespace", NS)
        read_until(proc, "recording to")
        time.sleep(rng.uniform(0.0, 1.5))  # the random moment itself, not a DDS wait
        code, out, _ = stop(proc, rng.choice([signal.SIGINT, signal.SIGINT, signal.SIGTERM]))
        assert_clean(code, out)
        assert read_metadata(bag).message_count == len(read_mcap_ros2(bag))


def test_play_interrupted_at_random_moments_exits_cleanly(ros_env):
    rng = random.Random(11)
    for run in range(5):
        proc = popen("vibro-play", ros_env, str(SAMPLE), "--loop", "--rate", "4")
        read_until(proc, "playing")
        time.sleep(rng.uniform(0.0, 1.5))  # the random moment itself, not a DDS wait
        code, out, _ = stop(proc, rng.choice([signal.SIGINT, signal.SIGINT, signal.SIGTERM]))
        assert_clean(code, out)
        assert "published" in out and "(stopped)" in out, out


def test_record_overwrite_refuses_a_bag_the_sim_is_recording(tmp_path, ros_env):
    """The attack: the sim records in-process to P, then `record -o P --overwrite`."""
    bag = tmp_path / "live"
    sim = popen("vibro-sim", ros_env, "--ros-args", "-r", f"__ns:={NS}_live", "-p", f"record:={bag}",
                "-p", "publish_clock:=false")
    try:
        read_until(sim, "vibro_sim")
        rec = subprocess.run([str(VENV_BIN / "vibro-record"), "-o", str(bag), "--overwrite"],
                             env=ros_env, cwd=REPO_ROOT, text=True, capture_output=True,
                             timeout=TIMEOUT)
        assert rec.returncode == 2 and "being recorded now" in rec.stderr, rec.stderr
        assert rec.stderr.count("\n") == 1
    finally:
        code, out, _ = stop(sim, signal.SIGINT)
    assert_clean(code, out)
    info = read_metadata(bag)
    assert info.custom_data["recorded_by"].endswith("vibro_sim")
    assert info.message_count == len(read_mcap_ros2(bag)) > 0
