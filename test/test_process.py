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
from vibro_ros import process as process_module
from vibro_ros.params_file import MAX_FILE_BYTES
from vibro_ros.process import RosProcess, clean_rcl_error, params_file_error, ros_argument_error
from vibro_ros.recording.reader import BagReader

REPO_ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent  # console scripts of `pip install -e .`
PROCESS_TIMEOUT = 60.0   # [s] wall: interpreter start and imports on a busy 2-core box


def test_a_signal_only_requests_the_stop_and_the_context_stays_valid(monkeypatch):
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with RosProcess("test", ["test"]) as process:
            assert process.ok()
            os.kill(os.getpid(), signal.SIGINT)
            assert process.sleep(5.0) is False          # woken by the signal, not after 5 s
            assert process.stopping and process.signal == signal.SIGINT
            assert rclpy.ok()                           # publishing at shutdown still works
            os.kill(os.getpid(), signal.SIGINT)         # the copy (terminal + launch): counted
            process.sleep(0.01)
            assert process.repeated == 1
            monkeypatch.setattr(process_module, "GRACE", 0.0)
            with pytest.raises(KeyboardInterrupt):      # a later one stops the work at once
                os.kill(os.getpid(), signal.SIGTERM)
                process.sleep(5.0)
            process.finishing()                         # ... but never the finishing work
            os.kill(os.getpid(), signal.SIGINT)
            process.sleep(0.01)
            assert process.repeated == 3
        assert not rclpy.ok()
        # after a stop signal the process is ending: late copies are ignored
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def test_without_a_signal_the_handlers_are_restored():
    # to what they were (Python's default_int_handler, or SIG_IGN in a process started in
    # the background of a non-interactive shell)
    before = signal.getsignal(signal.SIGINT)
    with RosProcess("test", ["test"]) as process:
        process.request_stop()
        assert not process.ok()
    assert signal.getsignal(signal.SIGINT) is before


@pytest.mark.parametrize("argv, message", [
    (["--ros-args", "-p", "record:="], "Couldn't parse parameter override rule: '-p record:='"),
    (["--ros-args", "--params-file", "/no/such.yaml"], "'/no/such.yaml': it does not exist"),
    (["--ros-args", "--params-file"], "--params-file needs a file name"),
    (["--ros-args", "--params-file", "/dev/zero"], "'/dev/zero' is not a regular file"),
])
def test_bad_ros_arguments_are_one_config_error(argv, message):
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(ConfigError) as err:
        with RosProcess("test", ["test", *argv]):
            pass
    assert message in str(err.value) and "\n" not in str(err.value) and ".c:" not in str(err.value)
    assert signal.getsignal(signal.SIGINT) is before


@pytest.mark.parametrize("text, message", [
    ("vibro_sim:\n  ros__parameters: [1, 2\n", "not valid YAML"),
    ("vibro_sim:\n  ros__parameters:\n", "line 2: 'ros__parameters' must be a mapping"),
    ("- 1\n- 2\n", "got a list before 'ros__parameters'"),
    ("vibro_sim:\n\tros__parameters: {}\n", "not valid YAML"),
])
def test_files_rcl_refuses_are_named_by_the_reader(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert message in params_file_error(path)
    assert ros_argument_error(["x", "--ros-args", "--params-file", str(path)]) is None  # rcl's call
    with pytest.raises(ConfigError) as err:
        with RosProcess("test", ["test", "--ros-args", "--params-file", str(path)]):
            pass
    assert message in str(err.value) and str(path) in str(err.value)


@pytest.mark.parametrize("text", [
    "/vibro_sim:\n  ros__parameters: {}\n",                     # launch_ros's parameters=[{}]
    "/**:\n  ros__parameters: {}\n",
    "robot1:\n  vibro_sim:\n    ros__parameters: {}\n",
    "/other_node:\n  ros__parameters: {}\n/vibro_sim:\n  ros__parameters: {m1: 2.0}\n",
    "/vibro_sim: {}\n",
    "",
    "# only a comment\n",
])
def test_every_file_rcl_accepts_passes(tmp_path, text):
    """F1: the empty sections launch_ros writes and stack files hold are no error."""
    path = tmp_path / "good.yaml"
    path.write_text(text)
    assert params_file_error(path) is None
    argv = ["test", "--ros-args", "--params-file", str(path)]
    assert ros_argument_error(argv) is None
    with RosProcess("test", argv):
        assert rclpy.ok()


def test_files_that_must_not_reach_rcl(tmp_path):
    """Refused before any parser reads them: a device, a FIFO (open() would block), a file
    over the size limit (rcl's parser is quadratic in the keys), binary bytes."""
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    big = tmp_path / "big.yaml"
    big.write_text("/**:\n  ros__parameters:\n" + "".join(
        f"    p{i}: {i}\n" for i in range(MAX_FILE_BYTES // 10)))
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\x00\xff")
    for path, message in [("/dev/zero", "is not a regular file"), (fifo, "is not a regular file"),
                          (tmp_path, "is a directory"), (big, f"more than the {MAX_FILE_BYTES}"),
                          (binary, "is not a text (UTF-8) file")]:
        reason = ros_argument_error(["x", "--ros-args", "--params-file", str(path)])
        assert reason is not None and message in reason and "\n" not in reason, (path, reason)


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


# Ctrl-C in a terminal signals the whole process group, and under `ros2 launch` every node gets
# launch's SIGINT too, then SIGTERM after 5 s: a burst of signals during the shutdown. Each
# program, in its own process group, gets such a burst at a random (seeded) moment of its run:
# it must finish its work (a bag finished, readable without recover) and exit 0, with no
# KeyboardInterrupt traceback from destroy_node or a bag's close.
BAG = "{bag}"
STORM = {
    "sim": ("vibro_ros.ros.sim_node", ["--ros-args", "-p", "real_time_factor:=0.0", "-p",
                                       "status_period:=0.0", "-p", f"record:={BAG}"]),
    "drive": ("vibro_ros.ros.drive_node", []),
    "speed_controller": ("vibro_ros.ros.speed_controller", ["--ros-args", "-p",
                                                            "speed_map:={map}"]),
    "record": ("vibro_ros.recording.record_node", ["-o", BAG, "--namespace", "/storm"]),
    "play": ("vibro_ros.recording.play", [str(REPO_ROOT / "bags" / "default_10s"), "--loop"]),
    "fleet": ("vibro_ros.ros.fleet", ["--robots", "2", "--real-time-factor", "0"]),
}
STORM_RUNS = 3


@pytest.fixture(scope="module")
def speed_map_csv(tmp_path_factory) -> Path:
    from vibro_ros.config import load_scenario
    from vibro_ros.ros.speed_controller import compute_speed_map
    path = tmp_path_factory.mktemp("speed_map") / "map.csv"
    compute_speed_map(load_scenario(REPO_ROOT / "config" / "default.yaml")).save(path)
    return path


@pytest.mark.parametrize("program", sorted(STORM))
def test_a_burst_of_signals_to_the_process_group_never_breaks_the_shutdown(
        ros_env, tmp_path, program, request):
    module, args = STORM[program]
    rng = random.Random(f"storm-{program}")
    for run in range(STORM_RUNS):
        bag = tmp_path / f"bag{run}"
        fill = {"bag": str(bag)}
        if "{map}" in " ".join(args):
            fill["map"] = str(request.getfixturevalue("speed_map_csv"))
        command = [sys.executable, "-m", module, *(a.format(**fill) for a in args)]
        proc = subprocess.Popen(command, env=ros_env, cwd=tmp_path, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                start_new_session=True)
        burst = [rng.choice([signal.SIGINT] * 3 + [signal.SIGTERM])
                 for _ in range(rng.randint(2, 5))]
        try:
            first = proc.stdout.readline()       # it runs: its handlers are in place
            time.sleep(rng.uniform(0.0, 1.0))    # the random moment itself, not a DDS wait
            for signum in burst:
                os.killpg(proc.pid, signum)
                time.sleep(rng.uniform(0.0, 0.3))   # the copies reach it while it finishes
            out, _ = proc.communicate(timeout=PROCESS_TIMEOUT)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
        out = first + out
        where = f"{program}, run {run}, signals {[s.name for s in burst]}:\n{out}"
        assert proc.returncode == 0, where
        assert "Traceback" not in out and "KeyboardInterrupt" not in out, where
        if BAG in args or f"record:={BAG}" in args:
            with BagReader(bag) as reader:      # opens only finished bags (no recover needed)
                assert reader.message_count >= 0, where
