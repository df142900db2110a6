"""The compiler of the physics kernel: numba's ``njit`` with an on-disk cache.

Compiled machine code is cached in a user-wide directory keyed on the kernel's sources, not on
where they are installed: ``$NUMBA_CACHE_DIR/vibro_ros`` when that is set, else
``$XDG_CACHE_HOME/vibro_ros`` (``~/.cache/vibro_ros``), one folder per source hash. So the
venv's install, a colcon ``install/`` and a copy elsewhere of the same sources share one
compile (the ``KEEP_CACHES`` newest folders are kept); where that directory is not writable
the cache goes next to the sources (``__pycache__``), then to numba's own user cache. The first compile prints one line on
stderr (it takes tens of seconds; later starts load it in about a second). With
``NUMBA_DISABLE_JIT=1`` the very same functions run as plain Python (tests use this to step
through the kernel's source).

Two details matter for speed and for correctness:

- A cached function carries the compiled code of everything it calls, but numba checks
  only the caller's own file for changes: an edit of ``physics.py`` would leave the cached
  ``kernel.step_period`` running the old forces. The cache here is keyed on every source of
  the model package (``KERNEL_FILES``), so an edit of any of them recompiles all of them.
- Every compiled call increments and decrements the reference count of each array it is
  given, atomically; in the kernel's small functions that was over half of a period's time.
  :func:`borrow` gives a view without a reference count; the kernel's entry points borrow
  the arrays their caller holds, so the calls inside count nothing.

Both use numba internals (its cache-locator classes, ``Dispatcher._cache``, the layout of its
array structure), checked against the numba versions they were tested with
(``TESTED_NUMBA``). Any other numba, missing internals, or ``VIBRO_ROS_PLAIN_NJIT=1`` give the
fallback (:data:`FALLBACK` says why): plain ``njit`` without an on-disk cache (numba's own
cache keys a function on its own file only, which would run a stale kernel after an upgrade)
and a ``borrow`` that is the array itself. Same results bit for bit (test-checked); the cost
is a compile at every start and slower steps (docs/performance.md).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

import numba
import numba.core.dispatcher

prange = numba.prange

# numba versions (major, minor) whose internals this module was tested against.
TESTED_NUMBA = ((0, 68),)
PLAIN_ENV = "VIBRO_ROS_PLAIN_NJIT"   # "1": the fallback whatever the numba version
_HERE = Path(__file__).resolve().parent
# The modules whose compiled code is cached together: every module of the model package (a
# list of the jitted ones went stale when new ones came; constants of layout.py and params.py
# are compiled into the others).
KERNEL_FILES = tuple(sorted(path.name for path in _HERE.glob("*.py")))
_STAMP = hashlib.sha256(b"".join((_HERE / name).read_bytes() for name in KERNEL_FILES)).hexdigest()
# Compiler options: IEEE arithmetic (no fastmath: the regression is bit for bit); division
# by zero gives inf/nan as in numpy (and as the interpreted kernel does) instead of raising,
# which also keeps exception paths out of the hot code.
_OPTIONS = dict(nogil=True, error_model="numpy")
COMPILING = "vibro_ros: compiling the physics kernel once, about 20 s"


def _numba_version() -> tuple[int, int]:
    major, minor = numba.__version__.split(".")[:2]
    return int(major), int("".join(c for c in minor if c.isdigit()) or 0)


def _fallback_reason() -> str:
    """Why the private parts are not used ('' when they are)."""
    if os.environ.get(PLAIN_ENV, "") == "1":
        return f"{PLAIN_ENV}=1"
    if _numba_version() not in TESTED_NUMBA:
        tested = ", ".join(f"{a}.{b}" for a, b in TESTED_NUMBA)
        return f"numba {numba.__version__} is not a tested version ({tested})"
    try:
        from numba.core import caching, cgutils, types  # noqa: F401
        from numba.extending import intrinsic  # noqa: F401
        for name in ("_CacheLocator", "_SourceFileBackedLocatorMixin", "InTreeCacheLocator",
                     "UserWideCacheLocator", "CompileResultCacheImpl", "FunctionCache"):
            getattr(caching, name)
        caching.CompileResultCacheImpl._locator_classes
        caching.FunctionCache._impl_class
    except (ImportError, AttributeError) as exc:
        return f"numba {numba.__version__} lacks an internal the kernel's cache uses ({exc})"
    return ""


FALLBACK = "" if numba.config.DISABLE_JIT else _fallback_reason()


def cache_root() -> Path:
    """The user-wide folder of the kernel caches [a path]: $NUMBA_CACHE_DIR/vibro_ros, else
    $XDG_CACHE_HOME/vibro_ros, else ~/.cache/vibro_ros."""
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR) / "vibro_ros"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "vibro_ros"


KEEP_CACHES = 8   # kernel cache folders kept (each a few MB): one per source hash seen


def _prune(root: Path, keep: int = KEEP_CACHES) -> None:
    """Remove all but the ``keep`` most recently made kernel caches under ``root`` (every
    edit of the model's sources makes a new one; an install whose cache goes compiles again)."""
    try:
        folders = sorted(root.glob("kernel-*"), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in folders[keep:]:
        shutil.rmtree(old, ignore_errors=True)


class _Announce:
    """Says once per process that the kernel is being compiled (a cache miss)."""

    said = False

    @classmethod
    def compiling(cls, where: str) -> None:
        if not cls.said:
            cls.said = True
            print(f"{COMPILING} (cached in {where} for the next start)", file=sys.stderr,
                  flush=True)


if FALLBACK or numba.config.DISABLE_JIT:
    if FALLBACK:
        print(f"vibro_ros: {FALLBACK}: the physics kernel runs on plain njit (compiled at every "
              "start, no reference-count borrowing; docs/performance.md)", file=sys.stderr)

    def _cached(dispatcher):
        return dispatcher
else:
    from numba.core import caching

    class _KernelStamp:
        """Cache locator part: the source stamp covers every kernel file, not only the
        function's own (numba's stamps are content hashes: the same in every install)."""

        def get_source_stamp(self):
            return (super().get_source_stamp(), _STAMP)

    class _Shared(_KernelStamp, caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        """One user-wide folder per kernel source hash, wherever the sources are installed."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(cache_root() / f"kernel-{numba.__version__}-{_STAMP[:16]}")

        def get_cache_path(self):
            return self._cache_path

        def ensure_cache_path(self):
            fresh = not os.path.isdir(self._cache_path)
            super().ensure_cache_path()
            if fresh:
                _prune(Path(self._cache_path).parent)

    class _InTree(_KernelStamp, caching.InTreeCacheLocator):
        pass

    class _UserWide(_KernelStamp, caching.UserWideCacheLocator):
        pass

    class _KernelCacheImpl(caching.CompileResultCacheImpl):
        _locator_classes = [_Shared, _InTree, _UserWide]

    class _KernelCache(caching.FunctionCache):
        _impl_class = _KernelCacheImpl

        def load_overload(self, sig, target_context):
            loaded = super().load_overload(sig, target_context)
            if loaded is None:    # numba compiles it now
                _Announce.compiling(self.cache_path)
            return loaded

    def _cached(dispatcher):
        if isinstance(dispatcher, numba.core.dispatcher.Dispatcher):   # not with the JIT off
            dispatcher._cache = _KernelCache(dispatcher.py_func)
        return dispatcher


def jit(fn):
    """Compile ``fn`` (no Python objects inside)."""
    return _cached(numba.njit(**_OPTIONS)(fn))


def jit_parallel(fn):
    """Compile ``fn`` with its ``prange`` loops spread over the cores."""
    return _cached(numba.njit(parallel=True, **_OPTIONS)(fn))


def _borrow_python(a):
    """The array itself (the kernel run as plain Python, or the fallback, counts references
    as numba does by default)."""
    return a


if numba.config.DISABLE_JIT:
    borrow = _borrow_python
elif FALLBACK:
    borrow = numba.njit(inline="always", **_OPTIONS)(_borrow_python)
else:
    from numba.core import cgutils, types
    from numba.extending import intrinsic

    @intrinsic
    def borrow(typingctx, arr):
        """A view of ``arr`` that holds no reference (compiled code only): its calls count
        nothing. Valid while the caller holds ``arr``; never returned to Python."""
        if not isinstance(arr, types.Array):
            return None

        def codegen(context, builder, signature, args):
            src = context.make_array(arr)(context, builder, value=args[0])
            view = context.make_array(arr)(context, builder)
            view.meminfo = cgutils.get_null_value(view.meminfo.type)
            view.parent = cgutils.get_null_value(view.parent.type)
            view.nitems, view.itemsize, view.data = src.nitems, src.itemsize, src.data
            view.shape, view.strides = src.shape, src.strides
            return view._getvalue()
        return arr(arr), codegen
