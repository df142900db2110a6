"""An isolated ROS 2 world for one test: its own rclpy context on a DDS domain no other test
process on this machine uses at the same time, discovery on loopback only.

Domain ids are handed out by file locks (``fcntl.flock`` on ``<tmp>/vibro_ros-domains/<id>``),
so two pytest processes running side by side, or two isolations in one process, never share
a domain while both hold it; a crashed holder's lock goes with its process. The free domain
used least recently comes first (the lock file's time stamp says when), and a domain on
which a process still runs is passed over: a participant that was killed stays in the other
participants' graphs until its DDS lease runs out (Fast DDS: 20 s), and a process a test
left behind stays for good, so the next test on that domain would see a node of the same
name. :meth:`RosIsolation.close` ends (and reports) the processes started with its
environment (``env`` carries a token of the isolation) that are still running. Nothing
here is module state: a :class:`RosIsolation` owns its lock, context and environment.
"""

from __future__ import annotations

import fcntl
import os
import secrets
import signal
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import IO

import rclpy
from rclpy.context import Context

# Above 0..101, where ROS systems (and test runs not using these locks) usually live, so a
# test never joins a live system's domain on this machine; Fast DDS's ports stay below 65535
# for a few dozen participants per domain up to 230. (Ports of these domains may fall in
# Linux's ephemeral range: Fast DDS then moves to the next free one.)
DOMAIN_IDS = range(102, 231)
LOCK_DIR_NAME = "vibro_ros-domains"


LEFT_WAIT = 5.0          # [s] wall a left-behind process gets to end on SIGTERM before SIGKILL
# Set in RosIsolation.env to a token of that isolation: the processes started with it (and
# their children, who inherit it) are the ones close() ends; nobody else's.
TOKEN_VARIABLE = "VIBRO_ISOLATION"


class HarnessError(RuntimeError):
    """The harness could not do what was asked (names what and why)."""


class LeftProcessWarning(UserWarning):
    """A test left a process running on its ROS domain (the harness ended it)."""


def processes_with(entry: str) -> list[tuple[int, str]]:
    """``(pid, command line)`` of this user's running processes whose environment holds
    ``entry`` (``"NAME=value"``), this process excluded (Linux /proc; empty where there is
    none). Zombies are left out: they hold no DDS participant."""
    me, wanted = os.getpid(), entry.encode()
    found = []
    try:
        pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
    except OSError:
        return []
    for pid in pids:
        if pid == me:
            continue
        try:
            with open(f"/proc/{pid}/environ", "rb") as fh:
                if wanted not in fh.read().split(b"\0"):
                    continue
            with open(f"/proc/{pid}/stat", "rb") as fh:
                if fh.read().rpartition(b")")[2].split()[0] == b"Z":
                    continue
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                command = fh.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except (OSError, IndexError):
            continue          # gone meanwhile, or another user's
        found.append((pid, command))
    return found


def processes_on_domain(domain_id: int) -> list[tuple[int, str]]:
    """The running processes (see :func:`processes_with`) whose environment sets
    ``ROS_DOMAIN_ID`` to ``domain_id``."""
    return processes_with(f"ROS_DOMAIN_ID={domain_id}")


def end_processes(processes: list[tuple[int, str]], wait: float = LEFT_WAIT) -> None:
    """SIGTERM each of ``processes`` (pid, command), then SIGKILL what still runs after
    ``wait`` [s]."""
    def alive(pid: int) -> bool:
        try:
            with open(f"/proc/{pid}/stat", "rb") as fh:
                return fh.read().rpartition(b")")[2].split()[0] != b"Z"
        except (OSError, IndexError):
            return False

    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid, _ in processes:
            try:
                os.kill(pid, sig)
            except OSError:
                pass
        end = time.monotonic() + wait
        while time.monotonic() < end and any(alive(pid) for pid, _ in processes):
            time.sleep(0.05)


def _lock_dir() -> Path:
    path = Path(tempfile.gettempdir()) / LOCK_DIR_NAME
    path.mkdir(exist_ok=True)
    return path


def acquire_domain(preferred: int | None = None) -> tuple[int, IO]:
    """A free domain id and the open lock file that holds it (close it to release).

    Tries ``preferred`` first, then the free ids least recently used first (ties: from the
    process id on, so that concurrent processes rarely even contend), passing over ids on
    which a process still runs (see the module docstring). Raises :class:`HarnessError`
    when every id is taken.
    """
    ids = list(DOMAIN_IDS)
    start = os.getpid() % len(ids)
    lock_dir = _lock_dir()

    def last_used(domain_id: int) -> float:
        try:
            return (lock_dir / str(domain_id)).stat().st_mtime
        except OSError:
            return 0.0

    order = sorted(ids[start:] + ids[:start], key=last_used)   # stable: ties keep the rotation
    if preferred is not None:
        order = [preferred] + [d for d in order if d != preferred]
    busy = []
    for domain_id in order:
        path = lock_dir / str(domain_id)
        handle = open(path, "a")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        if processes_on_domain(domain_id):
            busy.append(domain_id)
            handle.close()
            continue
        os.utime(path)
        return domain_id, handle
    raise HarnessError(f"all ROS domain ids {ids[0]}..{ids[-1]} are held by other tests "
                       f"(locks in {lock_dir})" + (f"; processes still run on {busy}"
                                                   if busy else ""))


def script_domain() -> tuple[int, IO | None]:
    """The domain for a script that runs ROS processes (a bench, a campaign): the
    environment's ROS_DOMAIN_ID when it sets one (lock None), else a domain acquired as for a
    test (:func:`acquire_domain`) and set in ``os.environ``; keep the lock open while the
    script runs. A script that picked an id of DOMAIN_IDS by itself could share it with a test."""
    if os.environ.get("ROS_DOMAIN_ID"):
        return int(os.environ["ROS_DOMAIN_ID"]), None
    domain_id, lock = acquire_domain()
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    return domain_id, lock


class RosIsolation:
    """A context of its own on a domain of its own; ``with RosIsolation() as iso: ...``.

    ``iso.context`` is the rclpy context to create nodes and executors on, ``iso.domain_id``
    its domain, ``iso.env`` the environment for a subprocess that should join it (same domain,
    loopback discovery, the venv's bin first on PATH, unbuffered output, and the isolation's
    ``token`` in VIBRO_ISOLATION). :meth:`close` shuts the context down, ends what was started
    with ``env`` and still runs, and releases the domain; it is safe to call twice and runs on
    ``with`` exit whatever the test did.
    """

    def __init__(self, domain_id: int | None = None) -> None:
        self.domain_id, self._lock = acquire_domain(domain_id)
        self.token = f"{os.getpid()}-{self.domain_id}-{secrets.token_hex(6)}"
        self.env = subprocess_env(self.domain_id) | {TOKEN_VARIABLE: self.token}
        self.context = Context()
        # rcl reads the discovery range from the environment at init; scoped to this call.
        previous = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        try:
            rclpy.init(context=self.context, domain_id=self.domain_id)
        except Exception:
            self._lock.close()
            raise
        finally:
            if previous is None:
                del os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]
            else:
                os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = previous
        self._closed = False

    def close(self) -> None:
        """Shut the context down (destroying what is left on it), end the processes started
        with ``env`` that still run (a :class:`LeftProcessWarning` names them) and free the
        domain."""
        if self._closed:
            return
        self._closed = True
        try:
            self.context.try_shutdown()
            left = processes_with(f"{TOKEN_VARIABLE}={self.token}")
            if left:
                end_processes(left)
                warnings.warn(LeftProcessWarning(
                    f"{len(left)} process(es) started with this test's environment were left "
                    f"running on ROS domain {self.domain_id} after the test, ended now (end "
                    "what a test starts in a finally or a fixture): "
                    + "; ".join(f"pid {pid}: {cmd[:120]}" for pid, cmd in left)), stacklevel=2)
        finally:
            self._lock.close()

    def __enter__(self) -> "RosIsolation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def subprocess_env(domain_id: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default ``os.environ``) for a ROS process on ``domain_id``, loopback only;
    AMENT_PREFIX_PATH gains this interpreter's prefix (where the ROS wheels keep their share/)."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        env["AMENT_PREFIX_PATH"] = os.pathsep.join(prefixes + [sys.prefix])
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["PYTHONUNBUFFERED"] = "1"
    return env
