"""Checks of the tetrahedral mesh after meshing: it fills the domain, and every well is a chain of its edges."""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.model import Box
from foldmesh.tol import Tolerance

__all__ = ["check_volume", "well_report", "TET_EDGES"]

#: The six edges of a tetrahedron, as pairs of its corner indices.
TET_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])


def check_volume(volumes: np.ndarray, box: Box, tol: Tolerance, *, mesher: str = "tetgen", points=None,
                 tets=None, origin=(0.0, 0.0, 0.0), optimize: str = "mmg") -> list[str]:
    """Every tetrahedron has positive volume and together they fill the box.

    Parameters
    ----------
    volumes : (m,) float
        Signed tetrahedron volumes.
    box : Box
    tol : Tolerance
    mesher : {"tetgen", "tetwild"}
        TetGen keeps the walls exactly; fTetWild's walls may stray by its envelope.
    points, tets : (n, 3) float and (m, 4) int, optional
        The mesh, for the place of a flat tetrahedron in the message (``origin`` added: the user's frame).
    optimize : str
        ``[mesh] optimize`` of the run: without the MMG stage's repair, the message says it would remove the flat
        tetrahedra TetGen can leave between coplanar marked triangles.

    Returns
    -------
    list of str
        The names of the checks that passed.

    Raises
    ------
    MeshingError
    """
    flat = np.flatnonzero(volumes <= 0)
    if len(flat):
        where = ""
        if points is not None and tets is not None:
            place = np.asarray(points)[np.asarray(tets)[flat[0]]].mean(axis=0) + np.asarray(origin, dtype=float)
            where = f", first near {[float(f'{c:.10g}') for c in place]}"
        if mesher != "tetgen":
            fix = 'try another refine_length, or mesher = "tetgen"'
        elif optimize != "mmg":
            fix = ('[mesh] optimize = "mmg" (the default) repairs the flat tetrahedra TetGen can leave between '
                   "coplanar marked triangles")
        else:
            fix = 'try another refine_length, or mesher = "tetwild"'
        raise MeshingError(f"{len(flat)} tetrahedra have zero or negative volume{where}; {fix}")
    total = float(volumes.sum())
    if mesher == "tetgen":
        allowed = tol.fill_volume * box.volume
    else:
        allowed = tol.envelope_distance * 2 * float(np.sum(box.extent * np.roll(box.extent, 1)))
    if abs(total - box.volume) > allowed:
        raise MeshingError(f"the tetrahedra fill {total:.6g} of the domain's {box.volume:.6g}: the mesh has holes "
                           "or overlaps; check the PLC")
    return ["positive_volumes", "fills_domain"]


def well_report(well_ids, crossing_counts: dict, points: np.ndarray, tets: np.ndarray, plc: PLC,
                tol: Tolerance) -> list[dict]:
    """Per well: its mesh nodes, segments, length, coverage by tetrahedron edges, surface crossings.

    Parameters
    ----------
    well_ids : list of (str, (q,) int)
        Well name and PLC vertex ids of each chain (TetGen keeps PLC vertices first, in order).
    crossing_counts : dict
        Well name -> {surface name: crossings}.
    points : (n, 3) float
    tets : (m, 4) int
    plc : PLC
    tol : Tolerance

    Raises
    ------
    MeshingError
        A well node moved, or a well segment is not an edge of the mesh.
    """
    if not well_ids:
        return []
    edges = np.sort(tets[:, TET_EDGES].reshape(-1, 2), axis=1)
    n = len(points)
    have = np.unique(edges[:, 0] * n + edges[:, 1])
    report = {}
    for name, ids in well_ids:
        if not np.allclose(points[ids], plc.vertices[ids], rtol=0, atol=tol.quantum()):
            raise MeshingError(f"well {name!r}: its nodes moved in the volume mesh; TetGen did not keep its input "
                               "vertices")
        seg = np.sort(np.column_stack([ids[:-1], ids[1:]]), axis=1)
        covered = np.isin(seg[:, 0] * n + seg[:, 1], have)
        entry = report.setdefault(name, {"name": name, "nodes": [], "segments": 0, "covered": 0, "length": 0.0})
        entry["nodes"].extend(ids.tolist())
        entry["segments"] += len(seg)
        entry["covered"] += int(covered.sum())
        entry["length"] += float(np.linalg.norm(np.diff(points[ids], axis=0), axis=1).sum())
    for entry in report.values():
        entry["coverage"] = entry["covered"] / max(entry["segments"], 1)
        if entry["coverage"] < 1.0:
            raise MeshingError(f"well {entry['name']!r}: {entry['segments'] - entry['covered']} of its segments are "
                               "not edges of the tetrahedral mesh")
        entry["surface_crossings"] = crossing_counts.get(entry["name"], {})
    return list(report.values())
