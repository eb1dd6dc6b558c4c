"""Constrained Delaunay tetrahedralization of a PLC with TetGen."""

from __future__ import annotations

import logging

import numpy as np

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.tol import VERTEX_SLACK
from foldmesh.volume import tetgen_worker
from foldmesh.volume.child import run_worker
from foldmesh.volume.volume_mesh import VolumeMesh

__all__ = ["tetrahedralize", "tetgen_switches"]

log = logging.getLogger(__name__)


def tetgen_switches(*, max_radius_edge: float, max_volume: float | None, preserve_surfaces: bool = True,
                    quiet: bool = False, min_dihedral: float | None = None) -> str:
    """TetGen switches: PLC, quality, volume bound, regions, face-to-tet adjacency; ``Q`` when ``quiet``.

    Not quiet, TetGen prints its phases ("Refining mesh...") and counters,
    which :func:`foldmesh.volume.child.follow` turns into progress messages;
    the mesh is the same either way.  ``min_dihedral`` (degrees) turns on
    TetGen's own optimisation: the quality bound ``q<ratio>/<angle>`` and the
    strongest ``-O10/7`` (flips, smoothing, vertex insertion and deletion).
    """
    switches = f"pq{max_radius_edge:.6g}"
    if min_dihedral is not None:
        switches += f"/{min_dihedral:.6g}O10/7"
    if max_volume is not None:
        switches += f"a{max_volume:.17g}"
    if preserve_surfaces:
        switches += "Y"
    return switches + "Ann" + ("Q" if quiet else "")


def tetrahedralize(
    plc: PLC,
    *,
    max_radius_edge: float = 1.2,
    max_volume: float | None = None,
    preserve_surfaces: bool = True,
    isolate: bool = True,
    snap=None,
    progress=None,
    min_dihedral: float | None = None,
    timeout: float | None = None,
) -> VolumeMesh:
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
    progress : callable, optional
        ``progress(message)`` with TetGen's phases while it runs (``isolate`` only).
    min_dihedral : float, optional
        Turns on TetGen's own optimisation towards this angle (``[mesh] optimize = "tetgen"``).
    timeout : float, optional
        Seconds after which the child process is killed (MeshingError); with ``isolate`` only.

    Returns
    -------
    VolumeMesh
        The input vertices first, at their exact coordinates; one attribute
        value per closed compartment.
    """
    switches = tetgen_switches(max_radius_edge=max_radius_edge, max_volume=max_volume,
                               preserve_surfaces=preserve_surfaces, quiet=not isolate, min_dihedral=min_dihedral)
    # Centre the model: TetGen's predicates are exact, but its tolerances and
    # Steiner point positions are not, and UTM offsets waste digits.
    center = 0.5 * (plc.vertices.min(axis=0) + plc.vertices.max(axis=0))
    local = plc.vertices - center
    sent = snap(local) if snap is not None else local
    inputs = {"vertices": sent, "triangles": plc.triangles, "markers": plc.markers, "switches": switches,
              "segments": plc.segments}
    log.info("TetGen %s on %d vertices, %d triangles", switches, len(plc.vertices), len(plc.triangles))
    if isolate:
        result = run_worker("foldmesh.volume.tetgen_worker", inputs, mesher="TetGen", hint=(
            "a PLC that passed foldmesh.plc.check_plc can still have a near-degenerate feature — try another "
            "refine_length, or mesher = \"tetwild\""), progress=progress, timeout=timeout)
    else:
        result = tetgen_worker.run(**inputs)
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
    return VolumeMesh(points, result["tets"], result["attributes"], result["faces"], result["face_markers"],
                      result["face_tets"], mesher_seconds=float(result["seconds"]))
