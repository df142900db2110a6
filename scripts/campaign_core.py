"""What every attack module of the hostile-input campaign shares (scripts/campaign.py runs
them): the campaign's own ROS domain and environment, the processes it starts, its rows."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent          # the venv's console scripts
sys.path.insert(0, str(REPO))
from vibro_ros.testing.isolation import acquire_domain  # noqa: E402

# A domain no test run or other campaign holds (file lock, released when this process ends).
DOMAIN_ID, DOMAIN_LOCK = acquire_domain()
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
os.environ["PYTHONUNBUFFERED"] = "1"
PROCESS_TIMEOUT = 30.0                      # [s] wall: any one command
START_TIMEOUT = 30.0                        # [s] wall: a node up and publishing


@dataclass(frozen=True)
class Outcome:
    """One attack: its id (campaign.number), what was done, what must happen, what happened, verdict."""

    item: int
    attack: str
    expected: str
    observed: str
    held: bool
    issue: int = 15

    @property
    def label(self) -> str:
        return f"{self.issue}.{self.item}"


class Procs:
    """Processes the campaign started; everything still running is killed at the end."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        self.started: list[subprocess.Popen] = []

    def start(self, program: str, *args: str, env: dict[str, str] | None = None
              ) -> subprocess.Popen:
        # The attacks name the ROS names (sim, speed_controller); on PATH: vibro-sim, ...
        exe = program if program.startswith("vibro-") else "vibro-" + program.replace("_", "-")
        if not (BIN / exe).is_file():
            exe = program                 # (python: the campaign's own helper scripts)
        proc = subprocess.Popen([str(BIN / exe), *args], cwd=self.workdir, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                env={**os.environ, **(env or {})})
        self.started.append(proc)
        return proc

    def run(self, program: str, *args: str, timeout: float = PROCESS_TIMEOUT
            ) -> tuple[int | None, str, float]:
        """(exit status or None if it had to be killed, output, wall seconds)."""
        start = time.monotonic()
        proc = self.start(program, *args)
        return (*self.finish(proc, None, timeout), time.monotonic() - start)

    @staticmethod
    def finish(proc: subprocess.Popen, sig: int | None = signal.SIGINT,
               timeout: float = PROCESS_TIMEOUT) -> tuple[int | None, str]:
        if sig is not None and proc.poll() is None:
            proc.send_signal(sig)
        try:
            out, _ = proc.communicate(timeout=timeout)
            return proc.returncode, out
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            return None, out

    def close(self) -> None:
        for proc in self.started:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()


def one_line_refusal(rc: int | None, out: str) -> tuple[bool, str]:
    """Exit 2, no traceback: (held, what was seen)."""
    lines = [line for line in out.splitlines() if line.strip()]
    plain = [line for line in lines if not line.startswith("[")]   # not ROS log lines
    tail = (plain or lines or [""])[-1][:110]
    held = rc == 2 and "Traceback" not in out
    return held, f"exit {rc}{', traceback' if 'Traceback' in out else ''}: {tail}"
