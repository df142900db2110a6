"""The lock file of a bag being recorded: ``BAG/.recording.lock``.

A writer creates the file when it opens the bag and holds an exclusive ``flock`` on it
until the bag is finished, then removes it. The kernel drops the lock when the process
dies, however it dies, so the file tells three states apart without trusting a process id
(which the system may reuse):

* no lock file: the bag was finished (or was never recorded by vibro_ros);
* the file is locked: a recorder is writing the bag now (overwrite, play and recover refuse);
* the file is there but unlocked: the recorder stopped without finishing the bag
  (SIGKILL, power cut, a write error): ``recover`` restores it and removes the file.

The file holds the recorder's process id and host, for the messages only.
"""

from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path

from vibro_ros.exceptions import RecordingError

LOCK_FILE = ".recording.lock"
FREE, LIVE, STALE = "free", "live", "stale"


def _owner(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        return "unknown"
    return text or "unknown"


def lock_state(bag: Path) -> tuple[str, str]:
    """(FREE | LIVE | STALE, who wrote the lock file: ``pid N on HOST``)."""
    path = Path(bag) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return FREE, ""
    except OSError as err:
        raise RecordingError(f"cannot read {path}: {err.strerror or err}") from err
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return LIVE, _owner(path)
    finally:
        os.close(fd)  # closing drops the shared lock taken to test
    return STALE, _owner(path)


RECOVERING = "recovering"   # the purpose a recover run writes into the lock file


def _doing(owner: str) -> str:
    return "being recovered now" if owner.endswith(RECOVERING) else "being recorded now"


def check_not_live(bag: Path, action: str) -> str:
    """Raise if a recorder (or a recover run) holds ``bag`` now; else return its lock state."""
    state, owner = lock_state(bag)
    if state == LIVE:
        raise BagBusyError(f"bag {bag} is {_doing(owner)} ({owner}); not {action} it")
    return state


class BagBusyError(RecordingError):
    """Another process holds the bag's lock (a recorder writing it, or a recover run)."""


def unfinished_message(bag: Path, owner: str) -> str:
    return (f"bag {bag} is unfinished: its recorder ({owner}) stopped without finishing it; "
            f"`ros2 run vibro_ros recover {bag}` restores what it wrote")


class BagLock:
    """The held lock of one bag directory (see the module docstring)."""

    def __init__(self, bag: Path, purpose: str = "") -> None:
        self.path = Path(bag) / LOCK_FILE
        self.purpose = purpose     # written after the owner: RECOVERING for recover
        self._fd: int | None = None

    def acquire(self) -> "BagLock":
        """Create and lock the file; RecordingError if another recorder holds it."""
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise RecordingError(f"cannot create {self.path}: {err.strerror or err}") from err
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            owner = _owner(self.path)
            raise BagBusyError(f"bag {self.path.parent} is {_doing(owner)} ({owner}); not "
                               f"{'recovering' if self.purpose else 'writing'} it") from None
        try:
            os.ftruncate(fd, 0)
            purpose = f", {self.purpose}" if self.purpose else ""
            os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}{purpose}\n".encode())
        except OSError as err:
            os.close(fd)
            raise RecordingError(f"cannot write {self.path}: {err.strerror or err}") from err
        self._fd = fd
        return self

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self, finished: bool) -> None:
        """Drop the lock; remove the file only if the bag was ``finished`` (safe twice)."""
        if self._fd is None:
            return
        if finished:
            self.path.unlink(missing_ok=True)
        os.close(self._fd)
        self._fd = None


def remove_stale(bag: Path) -> None:
    """Remove the lock file of an unfinished bag once it has been recovered."""
    if lock_state(bag)[0] == STALE:
        (Path(bag) / LOCK_FILE).unlink(missing_ok=True)
