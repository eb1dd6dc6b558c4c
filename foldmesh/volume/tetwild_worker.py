"""Runs fTetWild (pytetwild) in a child process: it can abort the process, and it
writes ``__tracked_surface.stl`` into the working directory.

Used as ``python -m foldmesh.volume.tetwild_worker IN.npz OUT.npz`` by
:func:`foldmesh.volume.child.run_worker`.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from foldmesh.volume.child import serve


def run(vertices: np.ndarray, triangles: np.ndarray, *, edge_length: float, epsilon: float,
        threads: int = 0, optimize: bool = True) -> dict:
    """fTetWild on a triangle soup, keeping its whole background mesh.

    Filtering is disabled: fTetWild's winding-number filter deletes tetrahedra
    along curved internal surfaces, so the caller recovers the compartments
    itself from the unfiltered mesh of the bounding box.

    Returns
    -------
    dict
        ``points (n, 3)`` float and ``tets (m, 4)`` int64, as fTetWild orders them.
    """
    import pytetwild

    start = time.perf_counter()
    points, tets = pytetwild.tetrahedralize(
        np.ascontiguousarray(vertices, dtype=np.float64), np.ascontiguousarray(triangles, dtype=np.int32),
        edge_length_abs=float(edge_length), epsilon=float(epsilon), optimize=bool(optimize),
        num_threads=int(threads), disable_filtering=True, quiet=True)
    return {"points": np.asarray(points, dtype=np.float64), "tets": np.asarray(tets, dtype=np.int64),
            "seconds": np.float64(time.perf_counter() - start)}


if __name__ == "__main__":
    sys.exit(serve(run, sys.argv[1:]))
