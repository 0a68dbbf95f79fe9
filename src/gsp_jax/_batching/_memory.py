"""Handing freed heap memory back to the operating system between chunks."""

import ctypes
import ctypes.util
import gc
from functools import cache


@cache
def _malloc_trim():
    """glibc's ``malloc_trim``, or None elsewhere (macOS, Windows, musl)."""
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


def release_freed_memory(collect: bool = False) -> None:
    """Hand the heap memory freed by a chunk's arrays back to the operating system: glibc keeps
    it in the arenas of the threads that freed it (XLA's), and over a long batch the process
    grows by that (as Dask's workers do, we trim after each chunk).

    ``collect``: first free what only reference cycles still hold (a traced or lowered program's
    closures keep the arrays of its first call until the cycle collector runs, which a long log's
    next phase may not wait for); a tenth of a second with JAX loaded, so once per phase of a
    long computation rather than per chunk."""
    if collect:
        gc.collect()
    trim = _malloc_trim()
    if trim is not None:
        trim(0)
