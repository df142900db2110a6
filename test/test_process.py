"""The shared process life cycle (vibro_ros/process.py): signals, bad ROS arguments, and
every executable ending cleanly when interrupted at a random moment."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy

from vibro_ros.exceptions import ConfigError
from vibro_ros.process import RosProcess, clean_rcl_error, params_file_error, ros_argument_error

REPO_ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent  # console scripts of `pip install -e .`
PROCESS_TIMEOUT = 60.0   # [s] wall: interpreter start and imports on a busy 2-core box


def test_a_signal_only_requests_the_stop_and_the_context_stays_valid():
    with RosProcess("test", ["test"]) as process:
        assert process.ok()
        os.kill(os.getpid(), signal.SIGINT)
        assert process.sleep(5.0) is False          # woken by the signal, not after 5 s
        assert process.stopping and process.signal == signal.SIGINT
        assert rclpy.ok()                           # publishing at shutdown still works
        with pytest.raises(KeyboardInterrupt):      # a second signal stops at once
            os.kill(os.getpid(), signal.SIGTERM)
            process.sleep(5.0)
    assert not rclpy.ok()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored


@pytest.mark.parametrize("argv, message", [
    (["--ros-args", "-p", "record:="], "Couldn't parse parameter override rule: '-p record:='"),
    (["--ros-args", "--params-file", "/no/such.yaml"], "'/no/such.yaml' does not exist"),
    (["--ros-args", "--params-file"], "--params-file needs a file name"),
])
def test_bad_ros_arguments_are_one_config_error(argv, message):
    with pytest.raises(ConfigError) as err:
        with RosProcess("test", ["test", *argv]):
            pass
    assert message in str(err.value) and "\n" not in str(err.value) and ".c:" not in str(err.value)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize("text, message", [
    ("vibro_sim:\n  ros__parameters: [1, 2\n", "is not valid YAML at line"),
    ("vibro_sim:\n  ros__parameters:\n", "'vibro_sim' needs a non-empty 'ros__parameters:'"),
    ("- 1\n- 2\n", "is not a mapping of node names"),
    ("robot1:\n  vibro_sim:\n    ros__parameters: {}\n", "'robot1/vibro_sim' needs a non-empty"),
    ("\x00\xff", "is not a YAML text file"),
])
def test_malformed_params_files_are_named(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="latin-1")
    assert message in params_file_error(path)
    assert message in ros_argument_error(["x", "--ros-args", "--params-file", str(path)])


def test_good_params_files_and_other_arguments_pass(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text("/**:\n  ros__parameters: {use_sim_time: false}\n"
                    "robot1:\n  vibro_sim:\n    ros__parameters: {m1: 2.0}\n")
    assert params_file_error(path) is None
    # a --params-file outside --ros-args belongs to the program, not to rcl
    assert ros_argument_error(["x", "--params-file", "/missing", "--ros-args", "-p", "a:=1"]) is None
    assert params_file_error(REPO_ROOT / "config" / "default.yaml") is None


def test_rcl_errors_lose_their_source_locations():
    raw = ("failed to initialize rcl: Couldn't parse params file: '--params-file x'. Error: "
           "Error opening YAML file, at /project/src/parser.c:271, at /project/src/rcl/arguments.c:415")
    assert clean_rcl_error(raw) == ("Couldn't parse params file: '--params-file x'. "
                                    "Error: Error opening YAML file")


# Each executable interrupted at random moments while it runs: it must finish its work and
# exit 0 without a traceback every time. (Signals during Python's start-up, before the program
# installed its handlers, get Python's default behaviour.)
INTERRUPTED = [
    ("vibro-sim", ["--ros-args", "-p", "real_time_factor:=0.0", "-p", "status_period:=0.0"], 4),
    ("vibro-sim", ["--executor", "events", "--ros-args", "-p", "real_time_factor:=0.0"], 3),
    ("vibro-sim", ["--ros-args", "-p", "real_time_factor:=1.0"], 3),
    ("vibro-drive", [], 3),
]


@pytest.mark.parametrize("program, args, runs", INTERRUPTED,
                         ids=["sim-factor0", "sim-events", "sim-factor1", "drive"])
def test_interrupted_at_random_moments_every_executable_exits_cleanly(ros_env, program, args,
                                                                      runs):
    rng = random.Random(f"{program}{args}")
    for run in range(runs):
        sig = rng.choice([signal.SIGINT, signal.SIGINT, signal.SIGTERM])
        proc = subprocess.Popen([str(VENV_BIN / program), *args], env=ros_env, cwd=REPO_ROOT,
                                text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        try:
            # Wait until the program runs (its handlers are in place once it logs), then a
            # random moment inside its work.
            first = proc.stdout.readline()
            time.sleep(rng.uniform(0.0, 1.5))  # the random moment itself, not a DDS wait
            proc.send_signal(sig)
            out, _ = proc.communicate(timeout=PROCESS_TIMEOUT)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        out = first + out
        assert proc.returncode == 0, f"run {run}, signal {sig}: {out}"
        assert "Traceback" not in out and "RCLError" not in out, f"run {run}: {out}"
        if program == "vibro-sim":
            assert "stopped at sim time" in out, out
