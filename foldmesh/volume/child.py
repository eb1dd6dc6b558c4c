"""Run a mesher in a child process, so that an abort inside it becomes a :class:`MeshingError`.

TetGen aborts the process on some bad PLCs and fTetWild can too.  A worker
module (``foldmesh.volume.tetgen_worker``, ``foldmesh.volume.tetwild_worker``)
has a ``run(**inputs) -> dict of arrays`` and ends with
``sys.exit(serve(run, sys.argv[1:]))``; :func:`run_worker` starts it as
``python -m MODULE IN.npz OUT.npz`` in a scratch folder and reads its answer.

The child's output is read while it runs (:func:`follow`): a line that names
a phase (TetGen prints "Refining mesh..." and the like when it is not quiet)
is passed on as a progress message at once, other lines at most every
:data:`PROGRESS_INTERVAL` seconds, and a silent child is reported as still
running with its elapsed time.
"""

from __future__ import annotations

import ctypes
import queue
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np

from foldmesh.errors import MeshingError

__all__ = ["run_worker", "serve", "follow", "PROGRESS_INTERVAL"]

#: Seconds between two progress messages of a child that prints nothing new (or only counters).
PROGRESS_INTERVAL = 5.0


def run_worker(module: str, inputs: dict, *, mesher: str, hint: str, timeout: float | None = None,
               progress: Callable[[str], None] | None = None) -> dict[str, np.ndarray]:
    """Run ``module``'s ``run(**inputs)`` in a fresh interpreter, talking through .npz files.

    Parameters
    ----------
    module : str
        Importable worker module, e.g. ``"foldmesh.volume.tetgen_worker"``.
    inputs : dict
        Arrays and scalars (no ``None``); the worker gets them back as arrays
        and Python scalars.
    mesher : str
        Name for messages, e.g. ``"TetGen"``.
    hint : str
        The fix suggested when the worker fails.
    timeout : float, optional
        Seconds after which the worker is killed.
    progress : callable, optional
        ``progress(message)`` with the worker's phases and elapsed time while it runs (see :func:`follow`).

    Returns
    -------
    dict of str to ndarray
        What the worker's ``run`` returned.

    Raises
    ------
    MeshingError
        The worker exited with an error, was killed by a signal (the message
        names it) or ran past ``timeout``.
    """
    with tempfile.TemporaryDirectory(prefix=f"foldmesh-{mesher.lower()}-") as tmp:
        source, target = Path(tmp) / "plc.npz", Path(tmp) / "mesh.npz"
        np.savez(source, **inputs)
        proc = subprocess.Popen([sys.executable, "-m", module, str(source), str(target)], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, cwd=tmp, errors="replace")
        try:
            lines = follow(proc, mesher=mesher, timeout=timeout, progress=progress)
        except subprocess.TimeoutExpired:
            raise MeshingError(f"{mesher} did not finish within {timeout:g} s; {hint}") from None
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
            proc.stdout.close()
        if proc.returncode != 0 or not target.exists():
            tail = " | ".join(lines[-3:])
            how = (f"was killed by signal {signal.Signals(-proc.returncode).name}" if proc.returncode < 0
                   else f"exited with code {proc.returncode}")
            raise MeshingError(f"{mesher} {how} ({tail or 'no message'}); {hint}")
        with np.load(target) as data:
            return {key: data[key] for key in data.files}


def follow(proc: subprocess.Popen, *, mesher: str, timeout: float | None = None,
           progress: Callable[[str], None] | None = None) -> list[str]:
    """Read ``proc``'s output (text, one stream) until it ends; returns its last non-empty lines.

    A line ending in "..." (a phase) becomes ``progress(f"{mesher}: {phase} ({t} s)")`` at once; the latest
    other line, or "running", every :data:`PROGRESS_INTERVAL` seconds.

    Raises
    ------
    subprocess.TimeoutExpired
        ``proc`` ran longer than ``timeout`` seconds (it is left running for the caller to kill).
    """
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        try:
            for line in proc.stdout:
                lines.put(line.strip())
        except (ValueError, OSError):
            if not proc.stdout.closed:
                raise
            # The caller closed the pipe (interrupted, or past its timeout): nothing more to read.
        finally:
            lines.put(None)

    threading.Thread(target=read, daemon=True).start()
    start = last = time.monotonic()
    tail: deque[str] = deque(maxlen=20)
    latest = "running"
    while True:
        now = time.monotonic()
        if timeout is not None and now - start > timeout:
            raise subprocess.TimeoutExpired(proc.args, timeout)
        wait = PROGRESS_INTERVAL - (now - last)
        if timeout is not None:
            wait = min(wait, timeout - (now - start))
        try:
            line = lines.get(timeout=max(wait, 0.01))
        except queue.Empty:
            line = ""
        if line is None:
            return list(tail)
        now = time.monotonic()
        if line:
            tail.append(line)
        phase = line.endswith("...")
        latest = line.rstrip(".").strip() if phase else (line or latest)
        if progress is not None and (phase or now - last >= PROGRESS_INTERVAL):
            progress(f"{mesher}: {latest[:1].lower()}{latest[1:]} ({now - start:.0f} s)")
            last = now


def serve(run: Callable[..., dict], argv: list[str]) -> int:
    """The worker's side of :func:`run_worker`: ``argv`` is ``[IN.npz, OUT.npz]``; returns the exit code."""
    _line_buffered_stdout()
    source, target = argv
    with np.load(source) as data:
        inputs = {key: data[key].item() if data[key].ndim == 0 else data[key] for key in data.files}
    np.savez(target, **run(**inputs))
    return 0


def _line_buffered_stdout() -> None:
    """Make the C library's stdout line-buffered, so a mesher's printf lines reach the parent as they are printed.

    C stdio buffers a pipe in blocks of kilobytes: without this, TetGen's
    phases would arrive all at once when it exits.
    """
    sys.stdout.reconfigure(line_buffering=True)
    try:
        libc = ctypes.CDLL(None)
        libc.setvbuf(ctypes.c_void_p.in_dll(libc, "stdout"), None, 1, 0)  # 1 = _IOLBF
    except (OSError, AttributeError, ValueError):
        pass  # not glibc-like: progress then arrives when the mesher flushes
