"""Writers of the simulators' contract: mesh.vtu, surfaces.vtu, summary.json.

All files of one run are first written into a hidden temporary folder next
to their destination and then renamed into place, so a failed run leaves no
partial output files.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["write_result", "write_mesh_vtu", "write_surfaces_vtu"]

VTK_TETRA = 10
VTK_TRIANGLE = 5


def _grid(points: np.ndarray, cells: np.ndarray, cell_type: int):
    import pyvista as pv

    n = cells.shape[1]
    connectivity = np.hstack([np.full((len(cells), 1), n), cells]).astype(np.int64).ravel()
    return pv.UnstructuredGrid(connectivity, np.full(len(cells), cell_type, dtype=np.uint8), points)


def _names_field(grid, key: str, mapping: dict[int, str]) -> None:
    # One int32 field array per name ("Material:Reservoir" = [2]): string arrays
    # would be neater, but meshio cannot read VTU files that contain them.
    for ident, name in sorted(mapping.items()):
        grid.field_data[f"{key}:{name}"] = np.array([ident], dtype=np.int32)


def write_mesh_vtu(path, points, tets, material_ids, material_names: dict[int, str]) -> None:
    """Tetrahedra with the int32 cell array ``MaterialIDs`` (as OpenGeoSys reads it)."""
    grid = _grid(points, tets, VTK_TETRA)
    grid.cell_data["MaterialIDs"] = np.asarray(material_ids, dtype=np.int32)
    _names_field(grid, "Material", material_names)
    grid.save(str(path), binary=True)


def write_surfaces_vtu(path, points, faces, facet_markers, face_tets, surface_names: dict[int, str]) -> None:
    """Marked triangles with ``FacetMarkers`` (int32) and ``bulk_element_ids`` (uint64, adjacent tet).

    ``opposite_element_ids`` (int64) holds the tetrahedron on the other side of
    an internal face, -1 on the domain boundary.
    """
    face_tets = np.asarray(face_tets, dtype=np.int64)
    first = np.where(face_tets[:, 0] >= 0, face_tets[:, 0], face_tets[:, 1])
    other = np.where(face_tets[:, 0] >= 0, face_tets[:, 1], -1)
    grid = _grid(points, faces, VTK_TRIANGLE)
    grid.cell_data["FacetMarkers"] = np.asarray(facet_markers, dtype=np.int32)
    grid.cell_data["bulk_element_ids"] = first.astype(np.uint64)
    grid.cell_data["opposite_element_ids"] = other
    _names_field(grid, "Surface", surface_names)
    grid.save(str(path), binary=True)


def write_result(result, outdir, *, formats=("vtu",)) -> list[Path]:
    """Write a :class:`~foldmesh.pipeline.MeshResult` into ``outdir``; returns the written paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".foldmesh-", dir=outdir))
    try:
        material_names = {m["material_id"]: m["name"] for m in result.materials}
        write_mesh_vtu(staging / "mesh.vtu", result.points, result.tets, result.material_ids, material_names)
        write_surfaces_vtu(staging / "surfaces.vtu", result.points, result.faces, result.facet_markers,
                           result.face_tets, result.surface_names)
        summary = dict(result.summary)
        summary["files"] = ["mesh.vtu", "surfaces.vtu", "summary.json"]
        (staging / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
        written = []
        for name in summary["files"]:
            os.replace(staging / name, outdir / name)
            written.append(outdir / name)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
