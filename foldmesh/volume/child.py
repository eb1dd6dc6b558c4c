"""Run a mesher in a child process, so that an abort inside it becomes a :class:`MeshingError`.

TetGen aborts the process on some bad PLCs and fTetWild can too.  A worker
module (``foldmesh.volume.tetgen_worker``, ``foldmesh.volume.tetwild_worker``)
has a ``run(**inputs) -> dict of arrays`` and ends with
``sys.exit(serve(run, sys.argv[1:]))``; :func:`run_worker` starts it as
``python -m MODULE IN.npz OUT.npz`` in a scratch folder and reads its answer.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from foldmesh.errors import MeshingError

__all__ = ["run_worker", "serve"]


def run_worker(module: str, inputs: dict, *, mesher: str, hint: str, timeout: float | None = None) -> dict[str, np.ndarray]:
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
        try:
            proc = subprocess.run([sys.executable, "-m", module, str(source), str(target)],
                                  capture_output=True, text=True, cwd=tmp, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise MeshingError(f"{mesher} did not finish within {timeout:g} s; {hint}") from None
        if proc.returncode != 0 or not target.exists():
            tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
            how = (f"was killed by signal {signal.Signals(-proc.returncode).name}" if proc.returncode < 0
                   else f"exited with code {proc.returncode}")
            raise MeshingError(f"{mesher} {how} ({tail or 'no message'}); {hint}")
        with np.load(target) as data:
            return {key: data[key] for key in data.files}


def serve(run: Callable[..., dict], argv: list[str]) -> int:
    """The worker's side of :func:`run_worker`: ``argv`` is ``[IN.npz, OUT.npz]``; returns the exit code."""
    source, target = argv
    with np.load(source) as data:
        inputs = {key: data[key].item() if data[key].ndim == 0 else data[key] for key in data.files}
    np.savez(target, **run(**inputs))
    return 0
