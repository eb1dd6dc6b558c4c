"""The report of one mesh folder: ``foldmesh report OUT/``.

Reads ``OUT/mesh.vtu``, ``OUT/surfaces.vtu`` and ``OUT/summary.json`` (what
``foldmesh mesh`` writes) and writes ``OUT/report.html``: counts, the
interactive 3D view, the material and surface tables with their colours,
the misfit of the input data (read again from the model's sources), the
quality bounds asked vs met, quality statistics and histograms, rendered views.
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
from foldmesh.geometry.quality import tet_volumes
from foldmesh.report import html
from foldmesh.report.bounds import quality_bounds
from foldmesh.report.facts import mesh_facts, quality_arrays
from foldmesh.report.interactive import scene_figure, scene_html
from foldmesh.report.misfit import read_clouds, surface_misfit
from foldmesh.report.sections import (UNIT_NOTE, bounds_section, colors_of, histogram_section, interactive_section,
                                      misfit_section, fit_section, quality_section, render_all,
                                      views_section)

__all__ = ["MeshFolder", "read_mesh_folder", "write_report", "interactive_views"]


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
    mesh, summary = found.mesh, found.summary
    if progress:
        progress("facts", "volumes, areas, element quality and the misfit of the input data")
    quality = quality_arrays(mesh.points, mesh.tets)
    facts = mesh_facts(mesh, material_names=found.material_names, surface_names=found.surface_names,
                       quality=quality)
    clouds, missing = read_clouds(summary, found.surface_names)
    box = (summary.get("model", {}).get("domain") or {}).get("box")
    misfit = surface_misfit(mesh, clouds, box)
    bounds = quality_bounds(summary.get("model", {}).get("mesh", {}), mesh, quality,
                            tet_volumes(mesh.points, mesh.tets), summary.get("quality", {}).get("bounds_met"))
    if progress:
        progress("render", "rendering views (off-screen) and the interactive 3D view")
    views = render_all({"mesh": mesh}, {"mesh": quality})
    scene = interactive_views({"mesh": found}, {"mesh": quality}, {"mesh": clouds})
    page = _page(facts, summary, views, found, misfit, missing, bounds, scene)
    with staging_folder(folder) as staging:
        (staging / "report.html").write_text(page, encoding="utf-8")
        return move_into_place(staging, folder, ["report.html"])[0]


def interactive_views(found: dict[str, MeshFolder], quality: dict, clouds: dict) -> str:
    """The interactive section for one or more meshes (plotly.js inlined once)."""
    meshes = {label: f.mesh for label, f in found.items()}
    mats, surfs = colors_of(meshes)
    parts, notes = [], []
    for k, (label, f) in enumerate(found.items()):
        fig, shown = scene_figure(f.mesh, material_names=f.material_names, surface_names=f.surface_names,
                                  material_colors=mats, surface_colors=surfs,
                                  min_dihedral=quality[label]["min_dihedral_deg"], clouds=clouds.get(label),
                                  title=label if len(found) > 1 else "")
        parts.append(scene_html(fig, div_id=f"view3d-{k}", include_js=k == 0))
        notes.append(f"{label}: decimated for display to {shown.triangles_drawn} of {shown.triangles_full} "
                     f"triangles and {shown.points_drawn} of {shown.points_full} input points; every number on "
                     "this page is computed on the full mesh.")
    return interactive_section(parts, notes)


def _page(facts: dict, summary: dict, views: dict, found: MeshFolder, misfit: dict, missing: dict, bounds: list,
          scene: str) -> str:
    model = summary.get("model", {})
    mesher = model.get("mesh", {}).get("mesher", "tetgen")
    mats_colors, surf_colors = colors_of({"mesh": found.mesh})
    c = facts["counts"]
    overview = [["nodes (count)", c["points"]], ["tetrahedra (count)", c["tets"]],
                ["marked faces (count)", c["faces"]], ["materials (count)", c["materials"]],
                ["total volume (m³)", facts["total_volume"]], ["refine length (m)", model.get("mesh", {}).get(
                    "refine_length")], ["mesher (name)", mesher]]
    overview += [[f"stage {k} (s)", v] for k, v in summary.get("timings_s", {}).items()]
    checks = summary.get("checks", [])
    warnings = summary.get("warnings", [])
    described = {m["material_id"]: m.get("description", "") for m in summary.get("materials", [])}
    mats = [[m["name"], html.swatch(mats_colors.get(m["material_id"], "#888")), m["material_id"], m["tets"],
             m["volume"], described.get(m["material_id"], "")] for m in facts["materials"]]
    surfs = [[s["name"], html.swatch(surf_colors.get(s["marker"], "#888")), s["marker"], s["triangles"], s["area"]]
             for s in facts["surfaces"]]
    sections = [
        html.section("Overview", html.table(["quantity (unit)", "value"], overview,
                                            caption="The mesh at a glance; each row names its unit"),
                     note="Checks passed: " + (", ".join(checks) or "none recorded") + "."
                     + (" Warnings: " + " | ".join(warnings) if warnings else "") + " " + UNIT_NOTE),
        scene,
        html.section("Materials", html.table(["material", "colour", "id (MaterialIDs)", "tetrahedra (count)",
                                              "volume (m³)", "description"], mats,
                                             caption="Materials: the colour is the material's in every view")),
        html.section("Surfaces", html.table(["surface", "colour", "marker (FacetMarkers)", "faces (count)",
                                             "area (m²)"], surfs,
                                            caption="Surfaces: marked faces of the mesh per model surface")),
        misfit_section({"mesh": misfit}, found.surface_names, surf_colors, missing),
        fit_section(summary),
        bounds_section({"mesh": bounds}),
        quality_section({"mesh": facts}),
        histogram_section({"mesh": facts}),
        views_section(views, {"mesh": found.mesh}, found.material_names, found.surface_names),
    ]
    meta = f"foldmesh {summary.get('foldmesh_version', '?')} · mesher {mesher}"
    return html.page(f"foldmesh mesh report: {model.get('name', 'mesh')}", meta, sections)
