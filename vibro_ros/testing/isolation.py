"""An isolated ROS 2 world for one test: its own rclpy context on a DDS domain no other test
process on this machine uses at the same time, discovery on loopback only.

Domain ids are handed out by file locks (``fcntl.flock`` on ``<tmp>/vibro_ros-domains/<id>``),
so two pytest processes running side by side, or two isolations in one process, never share
a domain while both hold it; a crashed holder's lock goes with its process. Nothing here is
module state: a :class:`RosIsolation` owns its lock, context and environment.
"""

from __future__ import annotations

import fcntl
import os
import sys
import tempfile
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


class HarnessError(RuntimeError):
    """The harness could not do what was asked (names what and why)."""


def _lock_dir() -> Path:
    path = Path(tempfile.gettempdir()) / LOCK_DIR_NAME
    path.mkdir(exist_ok=True)
    return path


def acquire_domain(preferred: int | None = None) -> tuple[int, IO]:
    """A free domain id and the open lock file that holds it (close it to release).

    Starts the search at ``preferred`` (default: from the process id, so that concurrent
    processes rarely even contend). Raises :class:`HarnessError` when every id is taken.
    """
    ids = list(DOMAIN_IDS)
    start = (os.getpid() if preferred is None else preferred - ids[0]) % len(ids)
    lock_dir = _lock_dir()
    for domain_id in ids[start:] + ids[:start]:
        handle = open(lock_dir / str(domain_id), "a")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        return domain_id, handle
    raise HarnessError(f"all ROS domain ids {ids[0]}..{ids[-1]} are held by other tests "
                       f"(locks in {lock_dir})")


class RosIsolation:
    """A context of its own on a domain of its own; ``with RosIsolation() as iso: ...``.

    ``iso.context`` is the rclpy context to create nodes and executors on, ``iso.domain_id``
    its domain, ``iso.env`` the environment for a subprocess that should join it (same domain,
    loopback discovery, the venv's bin first on PATH, unbuffered output). :meth:`close` shuts
    the context down and releases the domain; it is safe to call twice and runs on ``with``
    exit whatever the test did.
    """

    def __init__(self, domain_id: int | None = None) -> None:
        self.domain_id, self._lock = acquire_domain(domain_id)
        self.env = subprocess_env(self.domain_id)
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
        """Shut the context down (destroying what is left on it) and free the domain."""
        if self._closed:
            return
        self._closed = True
        try:
            self.context.try_shutdown()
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
