"""Constrained Delaunay tetrahedralization of a PLC with TetGen."""

from __future__ import annotations

import logging
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.tol import VERTEX_SLACK
from foldmesh.volume import _tetgen_worker

__all__ = ["tetrahedralize", "tetgen_switches"]

log = logging.getLogger(__name__)


def tetgen_switches(*, max_radius_edge: float, max_volume: float | None, preserve_surfaces: bool = True) -> str:
    """TetGen switches: PLC, quality, volume bound, regions, face-to-tet adjacency, quiet."""
    switches = f"pq{max_radius_edge:.6g}"
    if max_volume is not None:
        switches += f"a{max_volume:.17g}"
    if preserve_surfaces:
        switches += "Y"
    return switches + "AnnQ"


def tetrahedralize(
    plc: PLC,
    *,
    max_radius_edge: float = 1.2,
    max_volume: float | None = None,
    preserve_surfaces: bool = True,
    isolate: bool = True,
    snap=None,
) -> dict[str, np.ndarray]:
    """Mesh a checked PLC with TetGen.

    Parameters
    ----------
    plc : PLC
    max_radius_edge : float
        Quality bound on circumradius / shortest edge.
    max_volume : float, optional
        Largest tetrahedron volume.
    preserve_surfaces : bool
        No Steiner points on the facets (TetGen ``Y``): the PLC triangles are
        exactly the marked faces of the mesh.
    isolate : bool
        Run TetGen in a child process so that an abort inside it becomes a
        :class:`MeshingError` instead of killing the caller.
    snap : callable, optional
        Rounds centred coordinates onto a scale-relative grid
        (:meth:`foldmesh.tol.Tolerance.quantize`), so that a translated model gives
        the same mesh.

    Returns
    -------
    dict
        ``points (n, 3)``, ``tets (m, 4)``, ``attributes (m,)`` (one value per
        closed compartment), ``faces (k, 3)``, ``face_markers (k,)``,
        ``face_tets (k, 2)`` (-1 where no tetrahedron).
    """
    switches = tetgen_switches(max_radius_edge=max_radius_edge, max_volume=max_volume,
                               preserve_surfaces=preserve_surfaces)
    # Centre the model: TetGen's predicates are exact, but its tolerances and
    # Steiner point positions are not, and UTM offsets waste digits.
    center = 0.5 * (plc.vertices.min(axis=0) + plc.vertices.max(axis=0))
    local = plc.vertices - center
    sent = snap(local) if snap is not None else local
    args = (sent, plc.triangles, plc.markers, switches, plc.segments)
    log.info("TetGen %s on %d vertices, %d triangles", switches, len(plc.vertices), len(plc.triangles))
    result = _run_isolated(*args) if isolate else _tetgen_worker.run(*args)
    if len(result["tets"]) == 0:
        raise MeshingError("TetGen returned no tetrahedra: the PLC encloses no volume; check that the surfaces "
                           "and the domain box form closed compartments")
    points = result["points"] + center
    # TetGen keeps the input vertices first; give them back their exact
    # coordinates (TetGen saw them snapped), so surfaces and wells stay exact.
    n = len(plc.vertices)
    moved = np.abs(points[:n] - plc.vertices).max(initial=0.0) if len(points) >= n else np.inf
    bound = 2 * np.abs(sent - local).max(initial=0.0) + VERTEX_SLACK * np.ptp(plc.vertices, axis=0).max()
    if moved > bound:
        raise MeshingError(f"TetGen did not keep the {n} input vertices in place (moved by {moved:.3g}); "
                           "the PLC has duplicate or near-duplicate vertices")
    points[:n] = plc.vertices
    result["points"] = points
    return result


def _run_isolated(vertices, triangles, markers, switches: str, segments) -> dict[str, np.ndarray]:
    """TetGen in a fresh interpreter, talking through .npz files."""
    with tempfile.TemporaryDirectory(prefix="foldmesh-tetgen-") as tmp:
        source, target = Path(tmp) / "plc.npz", Path(tmp) / "mesh.npz"
        np.savez(source, vertices=vertices, triangles=triangles, markers=markers, switches=switches,
                 segments=segments)
        proc = subprocess.run([sys.executable, "-m", "foldmesh.volume._tetgen_worker", str(source), str(target)],
                              capture_output=True, text=True, cwd=tmp)
        if proc.returncode != 0 or not target.exists():
            tail = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-3:])
            how = (f"was killed by signal {signal.Signals(-proc.returncode).name}" if proc.returncode < 0
                   else f"exited with code {proc.returncode}")
            raise MeshingError(
                f"TetGen {how} ({tail or 'no message'}); a PLC that passed foldmesh.plc.check_plc can still "
                "have a near-degenerate feature — try another refine_length, or mesher = \"tetwild\""
            )
        with np.load(target) as data:
            return {key: data[key] for key in data.files}
