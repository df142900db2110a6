"""The compiler of the physics kernel: numba's ``njit`` with an on-disk cache.

Compiled machine code is cached next to the sources (``__pycache__``); where that is not
writable (a read-only install) numba uses its user-wide cache directory instead
(``$NUMBA_CACHE_DIR``, else ``~/.cache/numba``). With ``NUMBA_DISABLE_JIT=1`` the very same
functions run as plain Python (tests use this to step through the kernel's source).
"""

from __future__ import annotations

import numba

prange = numba.prange


def jit(fn):
    """Compile ``fn`` (no Python objects inside, IEEE arithmetic: no fastmath)."""
    return numba.njit(cache=True, nogil=True)(fn)


def jit_parallel(fn):
    """Compile ``fn`` with its ``prange`` loops spread over the cores."""
    return numba.njit(cache=True, nogil=True, parallel=True)(fn)
