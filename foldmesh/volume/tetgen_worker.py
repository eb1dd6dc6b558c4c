"""Runs TetGen in a child process: TetGen aborts the process on some bad PLCs.

Used as ``python -m foldmesh.volume.tetgen_worker IN.npz OUT.npz`` by
:func:`foldmesh.volume.child.run_worker`.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from foldmesh.volume.child import serve


def run(vertices: np.ndarray, triangles: np.ndarray, markers: np.ndarray, switches: str,
        segments: np.ndarray | None = None) -> dict:
    """Tetrahedralize a triangle PLC with tetgenpy; returns plain arrays (and ``seconds``, TetGen's own time).

    ``segments`` (e, 2) are edge constraints (wells): TetGen takes them as
    facets made of one two-vertex polygon each.
    """
    import tetgenpy

    plc = tetgenpy.PLC()
    plc.add_points(vertices)
    for marker in np.unique(markers):
        plc.add_facets(triangles[markers == marker].tolist(), facet_id=int(marker))
    if segments is not None and len(segments):
        plc.add_facets(np.asarray(segments).tolist(), facet_id=int(markers.max(initial=0)) + 1)
    start = time.perf_counter()
    out = tetgenpy.tetrahedralize(switches, plc.to_tetgenio())
    seconds = time.perf_counter() - start
    return {
        "seconds": np.float64(seconds),
        "points": np.asarray(out.points(), dtype=float),
        "tets": np.asarray(out.tetrahedra(), dtype=np.int64),
        "attributes": np.asarray(out.tetrahedronattributes(), dtype=float).reshape(-1),
        "faces": np.asarray(out.trifaces(), dtype=np.int64),
        "face_markers": np.asarray(out.trifacemarkers(), dtype=np.int64).reshape(-1),
        "face_tets": np.asarray(out.face2tets(), dtype=np.int64),
    }


if __name__ == "__main__":
    sys.exit(serve(run, sys.argv[1:]))
