"""The files of a bag directory: creating (or emptying) and locking the directory before
anything is written, and the unbuffered file every MCAP file of the bag is written through.
Used by :mod:`.writer` and :mod:`.recover`; every failure is a
:class:`~vibro_ros.exceptions.RecordingError` naming the path and the cause."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.lock import LOCK_FILE, BagLock
from vibro_ros.recording.metadata import METADATA_FILE


class Sink:
    """An unbuffered binary file with the write/tell/flush the MCAP writer needs."""

    def __init__(self, path: Path, hint: bool = True) -> None:
        self.path = path
        self.size = 0
        self.hint = hint   # a write error tells how to recover the bag (not when recovering)
        try:
            self._file = open(path, "xb", buffering=0)  # noqa: SIM115
        except OSError as err:
            raise RecordingError(f"cannot create {path}: {err.strerror or err}") from err

    def write(self, data: Any) -> int:
        view = memoryview(data)
        while view:
            try:
                written = self._file.write(view)
            except OSError as err:
                hint = (f" (complete chunks are kept; `ros2 run vibro_ros recover "
                        f"{self.path.parent}` restores them)" if self.hint else "")
                raise RecordingError(f"writing {self.path} failed after {self.size} bytes: "
                                     f"{err.strerror or err}{hint}") from err
            view = view[written:]
            self.size += written
        return len(data)

    def tell(self) -> int:
        return self.size

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._file.close()


class BagExistsError(RecordingError):
    """The bag directory exists and overwriting was not asked for."""


def prepare_directory(path: Path, overwrite: bool, min_free_bytes: int) -> BagLock:
    """Check the path, create (or empty) the bag directory and lock it; on a refusal
    nothing is left behind that was not there before."""
    parent = path.parent
    if not parent.is_dir():
        raise RecordingError(f"output folder does not exist: {parent} (for bag {path})")
    free = shutil.disk_usage(parent).free
    if free < min_free_bytes:
        raise RecordingError(f"not enough free space for bag {path}: {free} bytes free, "
                             f"at least {min_free_bytes} needed")
    if path.exists() or path.is_symlink():
        if not overwrite:
            raise BagExistsError(f"bag already exists: {path} (refusing to overwrite it)")
        if not path.is_dir() or path.is_symlink():
            raise RecordingError(f"cannot overwrite {path}: it is not a bag directory")
        entries = [e for e in path.iterdir() if e.name != LOCK_FILE]
        foreign = [e.name for e in entries if not (e.name == METADATA_FILE or e.suffix == ".mcap")]
        if foreign:
            raise RecordingError(f"cannot overwrite {path}: it holds files that are not "
                                 f"part of a bag: {sorted(foreign)[:5]}")
        lock = BagLock(path).acquire()  # refuses a bag that is being recorded
        try:
            for entry in entries:
                entry.unlink()
        except OSError as err:
            lock.release(finished=False)
            raise RecordingError(f"cannot overwrite {path}: {err.strerror or err}") from err
        return lock
    try:
        path.mkdir()
    except OSError as err:
        raise RecordingError(f"cannot create bag directory {path}: {err.strerror or err}") from err
    try:
        return BagLock(path).acquire()
    except RecordingError:
        shutil.rmtree(path, ignore_errors=True)  # ours, just made: a retry must not find it
        raise
