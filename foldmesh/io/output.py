"""Writers of the simulators' contract: mesh.vtu, surfaces.vtu, summary.json, and the export formats.

All files of one run are first written into a hidden temporary folder next
to their destination and then renamed into place, so a failed run leaves no
partial output files.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["write_result", "write_mesh_vtu", "write_surfaces_vtu", "write_wells_vtu", "EXPORTERS", "Export"]

VTK_TETRA = 10
VTK_TRIANGLE = 5
VTK_LINE = 3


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
    """Write a :class:`~foldmesh.pipeline.MeshResult` into ``outdir`` atomically; returns the written paths.

    ``mesh.vtu``, ``surfaces.vtu`` and ``summary.json`` are always written;
    ``formats`` adds any of :data:`EXPORTERS` (``"exodus"`` -> ``mesh.exo``,
    ``"gmsh"`` -> ``mesh.msh``, ``"ogs"`` -> ``ogs/<surface>.vtu``, ``"stl"`` /
    ``"obj"`` -> ``surfaces/<surface>.stl`` / ``.obj``).  Everything is written
    into a hidden folder first and renamed into place only when all writers
    succeeded; the folders ``ogs/`` and ``surfaces/`` are replaced whole, and
    the outputs of formats not chosen this time (an older ``mesh.exo``,
    ``mesh.msh``, ``ogs/``, ``surfaces/``) are removed, so the folder never
    mixes two meshes.  ``summary.json`` lists the files, the time each format
    took and the file sizes (``export``).

    Raises
    ------
    InputError
        An unknown format; the message lists the choices.
    """
    chosen = _formats(formats)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".foldmesh-", dir=outdir))
    try:
        files, timings = [], {}
        job = Export(result)
        for name in chosen:
            start = time.perf_counter()
            files += [f for f in EXPORTERS[name](job, staging) if f not in files]
            timings[name] = round(time.perf_counter() - start, 4)
        summary = dict(result.summary)
        summary["files"] = files + ["summary.json"]
        summary["export"] = {"formats": list(chosen), "timings_s": timings,
                             "bytes": {f: (staging / f).stat().st_size for f in files}}
        (staging / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
        return _move_into_place(staging, outdir, summary["files"])
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _formats(formats) -> list[str]:
    from foldmesh.errors import InputError

    if isinstance(formats, str):
        formats = [formats]
    unknown = sorted(set(formats) - set(EXPORTERS))
    if unknown:
        raise InputError(f"export format(s) {unknown} are not available; choose from {list(EXPORTERS)} "
                         "(mesh.vtu, surfaces.vtu and summary.json are always written)")
    return ["vtu"] + [f for f in dict.fromkeys(formats) if f != "vtu"]


#: What each format writes at the top of the output folder; left-overs of an older run are removed.
_OUTPUTS = ("mesh.exo", "mesh.msh", "ogs", "surfaces", "wells.vtu")


def _move_into_place(staging: Path, outdir: Path, files: list[str]) -> list[Path]:
    # Folders of per-surface files are swapped whole (the old one is left in
    # staging and removed with it); single files are renamed over the old ones.
    folders = sorted({f.split("/", 1)[0] for f in files if "/" in f})
    for folder in folders:
        if (outdir / folder).is_dir():
            os.replace(outdir / folder, staging / f".old-{folder}")
        os.replace(staging / folder, outdir / folder)
    for name in files:
        if "/" not in name:
            os.replace(staging / name, outdir / name)
    tops = {f.split("/", 1)[0] for f in files}
    for name in _OUTPUTS:
        if name not in tops and (outdir / name).exists():
            os.replace(outdir / name, staging / f".old-{name}")
    return [outdir / f for f in files]


# --- exporters: each writes into the staging folder and returns the relative file names --------


class Export:
    """One result being exported: what the writers share, computed once."""

    def __init__(self, result):
        self.result = result
        self.material_names = {m["material_id"]: m["name"] for m in result.materials}

    @functools.cached_property
    def sides(self):
        """:class:`~foldmesh.io.sides.BulkSides` of the marked faces (OGS, Exodus and Gmsh use the same)."""
        from foldmesh.io.sides import bulk_sides

        r = self.result
        return bulk_sides(r.points, r.tets, r.faces, r.facet_markers, r.face_tets)


def export_vtu(job: Export, staging: Path) -> list[str]:
    """``mesh.vtu`` and ``surfaces.vtu``."""
    result = job.result
    write_mesh_vtu(staging / "mesh.vtu", result.points, result.tets, result.material_ids, job.material_names)
    write_surfaces_vtu(staging / "surfaces.vtu", result.points, result.faces, result.facet_markers,
                       result.face_tets, result.surface_names)
    segments = getattr(result, "well_segments", None) or {}
    if not segments:
        return ["mesh.vtu", "surfaces.vtu"]
    write_wells_vtu(staging / "wells.vtu", result.points, segments)
    return ["mesh.vtu", "surfaces.vtu", "wells.vtu"]


def write_wells_vtu(path, points, segments: dict[str, np.ndarray]) -> None:
    """Well segments as lines on the mesh nodes: cell array ``WellIDs`` (int32, 0.. in order).

    The points are all mesh nodes, so a line's point ids are mesh node ids;
    field data ``Well:<name>`` = ``[id]`` names them.
    """
    names = list(segments)
    cells = np.vstack([segments[n] for n in names])
    ids = np.concatenate([np.full(len(segments[n]), k, dtype=np.int32) for k, n in enumerate(names)])
    grid = _grid(points, cells, VTK_LINE)
    grid.cell_data["WellIDs"] = ids
    _names_field(grid, "Well", dict(enumerate(names)))
    grid.save(str(path), binary=True)


def export_exodus(job: Export, staging: Path) -> list[str]:
    """``mesh.exo``: element block per material, side set per surface, node set per well."""
    from foldmesh.io.exodus import write_exodus

    result, sides = job.result, job.sides
    side_sets = []
    for marker in np.unique(result.facet_markers):
        sel = result.facet_markers == marker
        side_sets.append((int(marker), result.surface_names.get(int(marker), f"surface_{int(marker)}"),
                          sides.bulk[sel], sides.exodus_sides[sel]))
    wells = getattr(result, "well_nodes", None) or {}
    node_sets = [(name, np.asarray(nodes, dtype=np.int64)) for name, nodes in wells.items()]
    write_exodus(staging / "mesh.exo", result.points, result.tets, result.material_ids, job.material_names,
                 side_sets, node_sets, title=f"foldmesh {result.summary.get('model', {}).get('name', '')}".strip())
    return ["mesh.exo"]


def export_gmsh(job: Export, staging: Path) -> list[str]:
    """``mesh.msh`` (Gmsh 4.1): physical groups per material (3D) and surface (2D)."""
    from foldmesh.io.gmsh import write_gmsh

    result = job.result
    faces = job.sides.nodes  # wound outward from the bulk tetrahedron
    write_gmsh(staging / "mesh.msh", result.points, result.tets, result.material_ids, job.material_names,
               faces, result.facet_markers, result.surface_names)
    return ["mesh.msh"]


def export_ogs(job: Export, staging: Path) -> list[str]:
    """``ogs/<surface>.vtu``: OpenGeoSys boundary meshes with bulk node, element and face ids."""
    from foldmesh.io.ogs import write_boundary_meshes

    result = job.result
    paths = write_boundary_meshes(staging / "ogs", result.points, result.material_ids, result.facet_markers,
                                  job.sides, result.surface_names)
    return [f"ogs/{p.name}" for p in paths]


def _export_triangles(extension: str):
    def export(job: Export, staging: Path) -> list[str]:
        from foldmesh.io.extract import surface_triangles, write_triangles
        from foldmesh.io.ogs import surface_file_stems

        result = job.result
        (staging / "surfaces").mkdir(exist_ok=True)
        stems = surface_file_stems({int(m): result.surface_names.get(int(m), f"surface_{int(m)}")
                                    for m in np.unique(result.facet_markers)})
        faces = job.sides.nodes
        files = []
        for marker, stem in stems.items():
            vertices, triangles = surface_triangles(result.points, faces[result.facet_markers == marker])
            write_triangles(staging / "surfaces" / f"{stem}{extension}", vertices, triangles)
            files.append(f"surfaces/{stem}{extension}")
        return files

    export.__doc__ = f"``surfaces/<surface>{extension}``: each surface's triangles."
    return export


#: Export format -> writer(Export, staging_folder) -> relative file names.  "vtu" is always written.
EXPORTERS = {
    "vtu": export_vtu,
    "exodus": export_exodus,
    "gmsh": export_gmsh,
    "ogs": export_ogs,
    "stl": _export_triangles(".stl"),
    "obj": _export_triangles(".obj"),
}


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
