"""numba compilation of foldmesh's kernels, cached on disk so that a second process does not compile again.

Every kernel is decorated with :func:`njit` from here (``cache=True``, and
registered in :data:`KERNELS`).  numba writes its cache next to the source
(``__pycache__``) or, when that folder cannot be written (a system-wide
install), in the user's cache folder; when neither can be written this
module points ``NUMBA_CACHE_DIR`` at a folder in the system's temporary
directory before numba is imported, so caching never fails.

:func:`kernels_cached` says, before anything is compiled, whether the cache
holds every kernel: the pipeline then says "compiling kernels (first run
only)" and compiles them in a stage of their own (``./run.sh setup`` does it
once after installing).
"""

from __future__ import annotations

import os
import pickle
import tempfile
from pathlib import Path

__all__ = ["njit", "KERNELS", "kernels_cached", "cache_folder"]


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (created if missing)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def cache_folder() -> Path | None:
    """The folder numba is told to cache in (``NUMBA_CACHE_DIR``), or ``None`` for its default (in-tree)."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    return Path(given) if given else None


def _ensure_cache_folder() -> None:
    if os.environ.get("NUMBA_CACHE_DIR") or _writable(Path(__file__).resolve().parent / "__pycache__"):
        return
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "numba"
    if _writable(user):
        return
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    os.environ["NUMBA_CACHE_DIR"] = str(Path(tempfile.gettempdir()) / f"foldmesh-numba-cache-{uid}")


_ensure_cache_folder()

import numba  # noqa: E402  (after the cache folder is settled: numba reads NUMBA_CACHE_DIR on import)

if not os.environ.get("NUMBA_THREADING_LAYER") and not os.environ.get("NUMBA_THREADING_LAYER_PRIORITY"):
    # numba tries TBB first; an older libtbb on the system (Debian's) then prints a NumbaWarning at the end of
    # every run.  OpenMP, then numba's own workqueue, need nothing outside the wheel.
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]

#: Every foldmesh kernel compiled with :func:`njit`, in definition order.
KERNELS: list = []


def njit(function=None, **options):
    """``numba.njit`` with ``cache=True`` by default; the kernel is listed in :data:`KERNELS`."""
    options.setdefault("cache", True)

    def decorate(func):
        kernel = numba.njit(**options)(func)
        KERNELS.append(kernel)
        return kernel

    return decorate(function) if function is not None else decorate


def _cached(kernel) -> bool:
    """Whether ``kernel`` is compiled in this process, or numba's on-disk index holds it for the current source.

    numba stamps its index with a hash of the source file: the index is read
    the way numba reads it, so a checkout that only touched the file's time
    still counts as cached, and an edited source does not.
    """
    if kernel.signatures:
        return True
    try:
        return bool(kernel._cache._cache_file._load_index())
    except (AttributeError, OSError, EOFError, ValueError, pickle.UnpicklingError):
        return False  # no cache for this kernel, or one numba cannot read: it will compile


def kernels_cached() -> bool:
    """Whether every kernel in :data:`KERNELS` is in numba's on-disk cache (so none will be compiled)."""
    return all(_cached(kernel) for kernel in KERNELS)
