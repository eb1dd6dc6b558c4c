"""The report of one mesh folder: ``foldmesh report OUT/``.

Reads ``OUT/mesh.vtu``, ``OUT/surfaces.vtu`` and ``OUT/summary.json`` (what
``foldmesh mesh`` writes) and writes ``OUT/report.html``: counts, the material
and surface tables, quality statistics and histograms, rendered views.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.errors import InputError
from foldmesh.io.output import move_into_place, staging_folder
from foldmesh.io.vtu import VTK_TETRA, VTK_TRIANGLE
from foldmesh.report import html
from foldmesh.report.facts import mesh_facts, quality_arrays
from foldmesh.report.sections import histogram_section, quality_section, render_all, views_section

__all__ = ["MeshFolder", "read_mesh_folder", "write_report"]


@dataclass(frozen=True, eq=False)
class MeshFolder:
    """What a ``foldmesh mesh`` output folder holds: the mesh, the names of its ids, and summary.json.

    Parameters
    ----------
    mesh : TetMesh
    material_names, surface_names : dict
        Material id / facet marker -> name.
    summary : dict
    """

    mesh: TetMesh
    material_names: dict[int, str]
    surface_names: dict[int, str]
    summary: dict


def _names(field_data, key: str) -> dict[int, str]:
    prefix = f"{key}:"
    return {int(np.asarray(field_data[name]).ravel()[0]): name[len(prefix):]
            for name in field_data.keys() if name.startswith(prefix)}


def read_mesh_folder(folder) -> MeshFolder:
    """The mesh and summary of a ``foldmesh mesh`` output folder.

    Raises
    ------
    InputError
        A file is missing or is not what ``foldmesh mesh`` writes.
    """
    import pyvista as pv

    folder = Path(folder)
    paths = {name: folder / name for name in ("mesh.vtu", "surfaces.vtu", "summary.json")}
    missing = [name for name, path in paths.items() if not path.is_file()]
    if missing:
        raise InputError(f"{folder}: {', '.join(missing)} not found; give a folder written by "
                         "`foldmesh mesh MODEL.toml -o FOLDER`")
    try:
        volume = pv.read(paths["mesh.vtu"])
        surfaces = pv.read(paths["surfaces.vtu"])
        summary = json.loads(paths["summary.json"].read_text())
    except (ValueError, OSError) as exc:
        raise InputError(f"{folder}: cannot read the mesh files ({exc}); write them again with foldmesh mesh") from exc
    cells = volume.cells_dict
    if set(cells) != {VTK_TETRA} or "MaterialIDs" not in volume.cell_data:
        raise InputError(f"{paths['mesh.vtu']}: expected tetrahedra with the cell array MaterialIDs")
    if set(surfaces.cells_dict) - {VTK_TRIANGLE} or "FacetMarkers" not in surfaces.cell_data:
        raise InputError(f"{paths['surfaces.vtu']}: expected triangles with the cell array FacetMarkers")
    points = np.asarray(volume.points, dtype=float)
    if not np.array_equal(np.asarray(surfaces.points, dtype=float), points):
        raise InputError(f"{paths['surfaces.vtu']}: its points differ from mesh.vtu's; both must come from one run")
    faces = surfaces.cells_dict.get(VTK_TRIANGLE, np.zeros((0, 3), dtype=np.int64))
    first = np.asarray(surfaces.cell_data.get("bulk_element_ids", np.full(len(faces), -1)), dtype=np.int64)
    other = np.asarray(surfaces.cell_data.get("opposite_element_ids", np.full(len(faces), -1)), dtype=np.int64)
    mesh = TetMesh(points, cells[VTK_TETRA], volume.cell_data["MaterialIDs"], faces, surfaces.cell_data["FacetMarkers"],
                   np.column_stack([first, other]))
    return MeshFolder(mesh, _names(volume.field_data, "Material"), _names(surfaces.field_data, "Surface"), summary)


def write_report(folder, *, progress=None) -> Path:
    """Write ``folder/report.html`` for the mesh in ``folder``; returns its path."""
    folder = Path(folder)
    if progress:
        progress("read", f"reading {folder}")
    found = read_mesh_folder(folder)
    if progress:
        progress("facts", "volumes, areas and element quality")
    quality = quality_arrays(found.mesh.points, found.mesh.tets)
    facts = mesh_facts(found.mesh, material_names=found.material_names, surface_names=found.surface_names,
                       quality=quality)
    if progress:
        progress("render", "rendering views (off-screen)")
    views = render_all({"mesh": found.mesh}, {"mesh": quality})
    page = _page(facts, found.summary, views)
    with staging_folder(folder) as staging:
        (staging / "report.html").write_text(page, encoding="utf-8")
        return move_into_place(staging, folder, ["report.html"])[0]


def _page(facts: dict, summary: dict, views: dict) -> str:
    model = summary.get("model", {})
    mesher = model.get("mesh", {}).get("mesher", "tetgen")
    c = facts["counts"]
    overview = [["nodes", c["points"]], ["tetrahedra", c["tets"]], ["marked faces", c["faces"]],
                ["materials", c["materials"]], ["total volume", facts["total_volume"]], ["mesher", mesher]]
    overview += [[f"stage {k} (s)", v] for k, v in summary.get("timings_s", {}).items()]
    checks = summary.get("checks", [])
    warnings = summary.get("warnings", [])
    mats = [[m["name"], m["material_id"], m["tets"], m["volume"]] for m in facts["materials"]]
    surfs = [[s["name"], s["marker"], s["triangles"], s["area"]] for s in facts["surfaces"]]
    sections = [
        html.section("Overview", html.table(["", "value"], overview),
                     note="Checks passed: " + (", ".join(checks) or "none recorded") + "."
                     + (" Warnings: " + " | ".join(warnings) if warnings else "")),
        html.section("Materials", html.table(["material", "id", "tetrahedra", "volume"], mats)),
        html.section("Surfaces", html.table(["surface", "marker", "faces", "area"], surfs)),
        quality_section({"mesh": facts}),
        histogram_section({"mesh": facts}),
        views_section(views),
    ]
    meta = f"foldmesh {summary.get('foldmesh_version', '?')} · mesher {mesher}"
    return html.page(f"foldmesh mesh report: {model.get('name', 'mesh')}", meta, sections)
