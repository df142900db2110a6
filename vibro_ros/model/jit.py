"""The compiler of the physics kernel: numba's ``njit`` with an on-disk cache.

Compiled machine code is cached next to the sources (``__pycache__``); where that is not
writable (a read-only install) numba uses its user-wide cache directory instead
(``$NUMBA_CACHE_DIR``, else ``~/.cache/numba``). With ``NUMBA_DISABLE_JIT=1`` the very same
functions run as plain Python (tests use this to step through the kernel's source).

Two details matter for speed and for correctness:

- A cached function carries the compiled code of everything it calls, but numba checks
  only the caller's own file for changes: an edit of ``physics.py`` would leave the cached
  ``kernel.step_period`` running the old forces. The cache here is keyed on every kernel
  source (``KERNEL_FILES``), so an edit of any of them recompiles all of them.
- Every compiled call increments and decrements the reference count of each array it is
  given, atomically; in the kernel's small functions that was over half of a period's time.
  :func:`borrow` gives a view without a reference count; the kernel's entry points borrow
  the arrays their caller holds, so the calls inside count nothing.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba
import numba.core.dispatcher
from numba.core import caching

prange = numba.prange

# The modules whose compiled code is cached together (constants of layout.py are compiled
# into the others).
KERNEL_FILES = ("jit.py", "layout.py", "exciter.py", "physics.py", "impacts.py", "events.py",
                "kernel.py")
_HERE = Path(__file__).resolve().parent
_STAMP = hashlib.sha256(b"".join((_HERE / name).read_bytes() for name in KERNEL_FILES)).hexdigest()
# Compiler options: IEEE arithmetic (no fastmath: the regression is bit for bit); division
# by zero gives inf/nan as in numpy (and as the interpreted kernel does) instead of raising,
# which also keeps exception paths out of the hot code.
_OPTIONS = dict(nogil=True, error_model="numpy")


class _KernelStamp:
    """Cache locator part: the source stamp covers every kernel file, not only the
    function's own."""

    def get_source_stamp(self):
        return (super().get_source_stamp(), _STAMP)


class _InTree(_KernelStamp, caching.InTreeCacheLocator):
    pass


class _UserWide(_KernelStamp, caching.UserWideCacheLocator):
    pass


class _UserProvided(_KernelStamp, caching.UserProvidedCacheLocator):
    pass


class _KernelCacheImpl(caching.CompileResultCacheImpl):
    _locator_classes = [_UserProvided, _InTree, _UserWide]


class _KernelCache(caching.FunctionCache):
    _impl_class = _KernelCacheImpl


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
    """The array itself (the kernel run as plain Python counts no references)."""
    return a


if numba.config.DISABLE_JIT:
    borrow = _borrow_python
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
