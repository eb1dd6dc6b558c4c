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
import sys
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
    """Whether ``kernel`` is compiled in this process, or numba's cache holds an index newer than its source."""
    if kernel.signatures:
        return True
    cache = getattr(kernel, "_cache", None)
    folder = getattr(cache, "cache_path", None)
    if folder is None:
        return False
    func = kernel.py_func
    source = Path(func.__code__.co_filename)
    module = source.stem
    pattern = f"{module}.{func.__qualname__}-{func.__code__.co_firstlineno}.py{sys.version_info[0]}{sys.version_info[1]}*.nbi"
    try:
        stamp = source.stat().st_mtime
        return any(index.stat().st_mtime >= stamp for index in Path(folder).glob(pattern))
    except OSError:
        return False


def kernels_cached() -> bool:
    """Whether every kernel in :data:`KERNELS` is in numba's on-disk cache (so none will be compiled)."""
    return all(_cached(kernel) for kernel in KERNELS)
