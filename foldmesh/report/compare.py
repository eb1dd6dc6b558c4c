"""TetGen against TetWild on the same PLC: the facts of the two meshes and the comparison page.

:func:`foldmesh.pipeline.compare` meshes a model once per mesher; this
module is given both results and only measures and renders them:
:func:`compare_meshes` builds the facts written to ``compare.json``,
:func:`write_comparison` writes ``report.html``, ``compare.json`` and both
meshes.  Stages 1-7 (load to assembled PLC) are deterministic — the input is
snapped to a scale-relative grid — so both runs mesh the identical PLC;
:func:`compare_meshes` checks that it is (``plc.identical`` in
``compare.json``).  A model with wells is meshed by TetWild without them (it
cannot keep them as edges), so its PLC then differs by the wells' vertices.
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.geometry.quality import tet_volumes
from foldmesh.io.output import RUN_OUTPUTS, move_into_place, staging_folder, write_json
from foldmesh.report import html
from foldmesh.report.bounds import quality_bounds
from foldmesh.report.facts import METRICS, boundary_distance, histogram_edges, mesh_facts, quality_arrays
from foldmesh.report.misfit import read_clouds, surface_misfit
from foldmesh.report.sections import (UNIT_NOTE, bounds_section, colors_of, histogram_section, misfit_section,
                                      quality_section, render_all, views_section)
from foldmesh.report.single import MeshFolder, interactive_views
from foldmesh.tol import Tolerance
from foldmesh.volume.regions import locate_points

__all__ = ["compare_meshes", "Comparison", "write_comparison", "comparison_page", "VOLUME_TOLERANCE", "COMPARED"]

VOLUME_TOLERANCE = 0.005  # largest relative difference of per-material volumes that counts as agreement
#: Mesher key ([mesh] mesher) -> label in the report, in the order they are run.
COMPARED = {"tetgen": "TetGen", "tetwild": "TetWild"}


@dataclass(frozen=True, eq=False)
class Comparison:
    """Both meshed results, their quality measures and the facts written to ``compare.json``.

    Attributes
    ----------
    results : dict
        Mesher key -> :class:`~foldmesh.pipeline.MeshResult`.
    quality : dict
        Label (:data:`COMPARED`) -> :func:`~foldmesh.report.facts.quality_arrays` of its mesh.
    data : dict
        The facts.
    """

    results: dict
    quality: dict[str, dict[str, np.ndarray]]
    data: dict

    @property
    def meshes(self) -> dict[str, TetMesh]:
        """Label -> mesh."""
        return {COMPARED[k]: r.mesh for k, r in self.results.items()}

    @property
    def agree(self) -> bool:
        """Whether every per-material volume agrees within :data:`VOLUME_TOLERANCE`."""
        return bool(self.data["volumes_agree"])


def compare_meshes(model, results: dict, *, run_times: dict[str, float]) -> Comparison:
    """The facts of a model meshed by TetGen and by TetWild, side by side.

    Parameters
    ----------
    model : Model
        The model as given (TetWild's run leaves out its wells).
    results : dict
        ``"tetgen"`` and ``"tetwild"`` -> MeshResult.
    run_times : dict
        Mesher key -> wall-clock seconds of its run.

    Returns
    -------
    Comparison
    """
    from foldmesh import __version__

    tol = Tolerance(scale=model.domain.diagonal)
    plc, other = results["tetgen"].plc, results["tetwild"].plc
    identical = bool(np.array_equal(plc.vertices[plc.triangles], other.vertices[other.triangles])
                     and np.array_equal(plc.markers, other.markers))
    quality = {COMPARED[k]: quality_arrays(r.mesh.points, r.mesh.tets) for k, r in results.items()}
    edges = {m: histogram_edges(m, [q[m] for q in quality.values()]) for m in METRICS}
    per = {key: _mesher_facts(result, quality[COMPARED[key]], edges, plc, run_times[key], tol)
           for key, result in results.items()}
    match = _match_materials(results["tetgen"].mesh, results["tetwild"].mesh)
    materials = _material_rows(per["tetgen"], per["tetwild"], match)
    largest = max((abs(m["relative_difference"]) for m in materials), default=0.0)
    data = {
        "foldmesh_version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "model": {"name": model.name, "path": str(model.path) if model.path else None,
                  "mesh": {**{k: getattr(model.mesh, k) for k in ("refine_length", "min_angle", "max_radius_edge",
                                                                  "max_volume", "preserve_surfaces")},
                           "radius_edge_bound": model.mesh.final_radius_edge_bound}},
        "tolerance": {"volume_relative": VOLUME_TOLERANCE, "scale": tol.scale,
                      "tetwild_envelope": tol.envelope_distance, "tetwild_envelope_relative": tol.envelope},
        "plc": {"vertices": int(len(plc.vertices)), "triangles": int(len(plc.triangles)), "identical": identical},
        "tetwild_without_wells": [w.name for w in model.wells],
        "meshers": per,
        "materials": materials,
        "surfaces": _surface_rows(per["tetgen"], per["tetwild"]),
        "total_volume": _difference(per["tetgen"]["total_volume"], per["tetwild"]["total_volume"]),
        "max_relative_volume_difference": largest,
        "volumes_agree": bool(largest <= VOLUME_TOLERANCE and all(m["matched"] for m in materials)),
    }
    return Comparison(results, quality, data)


def _mesher_facts(result, quality, edges, plc, run_time: float, tol: Tolerance) -> dict:
    """One mesher's facts: those of its mesh, its distance to the PLC, and what its run recorded."""
    facts = mesh_facts(result.mesh, material_names={m["material_id"]: m["name"] for m in result.materials},
                       surface_names=result.surface_names, quality=quality, edges=edges)
    facts["counts"]["compartments"] = result.summary["counts"]["compartments"]
    facts["boundary_distance"] = boundary_distance(result.mesh.points, result.mesh.faces, plc.vertices,
                                                   plc.triangles, scale=tol.scale)
    facts["run_time_s"] = round(run_time, 4)
    for key in ("timings_s", "checks", "warnings"):
        facts[key] = result.summary[key]
    clouds, missing = read_clouds(result.summary, result.surface_names)
    box = (result.summary.get("model", {}).get("domain") or {}).get("box")
    misfit = surface_misfit(result.mesh, clouds, box)
    facts["misfit"] = {str(m): {k: v for k, v in f.items() if k != "distances"} for m, f in misfit.items()}
    facts["misfit_missing"] = missing
    facts["quality_bounds"] = quality_bounds(result.summary.get("model", {}).get("mesh", {}), result.mesh, quality,
                                             tet_volumes(result.mesh.points, result.mesh.tets),
                                             result.summary.get("quality", {}).get("bounds_met"))
    return facts


def _difference(a: float, b: float) -> dict:
    return {"tetgen": a, "tetwild": b, "relative_difference": (b - a) / a if a else float("nan")}


def _match_materials(tetgen: TetMesh, tetwild: TetMesh) -> dict[int, int]:
    """TetGen material id of each TetWild material, found by location.

    Seeded units have the same ids in both meshes, but the fresh ids of
    unseeded compartments follow each mesher's compartment numbering; so each
    TetWild material is looked up in the TetGen mesh at the centroid of its
    largest tetrahedron (well inside: its inradius exceeds TetWild's envelope).
    """
    vols = tet_volumes(tetwild.points, tetwild.tets)
    ids = np.unique(tetwild.material_ids)
    # Largest tetrahedron of each material: sort by (material, volume) and take each group's last.
    order = np.lexsort((vols, tetwild.material_ids))
    last = order[np.searchsorted(tetwild.material_ids[order], ids, side="right") - 1]
    centroids = tetwild.points[tetwild.tets[last]].mean(axis=1)
    found = locate_points(tetgen.points, tetgen.tets, centroids)
    return {int(i): int(tetgen.material_ids[t]) if t >= 0 else -1 for i, t in zip(ids, found)}


def _material_rows(tg: dict, tw: dict, match: dict[int, int]) -> list[dict]:
    wild = {m["material_id"]: m for m in tw["materials"]}
    rows = []
    for m in tg["materials"]:
        mine = [wild[w] for w, g in match.items() if g == m["material_id"] and w in wild]
        volume = float(sum(w["volume"] for w in mine))
        rows.append({"material_id": m["material_id"], "name": m["name"], "tetgen_volume": m["volume"],
                     "tetwild_volume": volume, "tetgen_tets": m["tets"],
                     "tetwild_tets": int(sum(w["tets"] for w in mine)),
                     "tetwild_material_ids": [w["material_id"] for w in mine], "matched": len(mine) == 1,
                     "relative_difference": (volume - m["volume"]) / m["volume"] if m["volume"] else float("nan")})
        rows[-1]["agree"] = bool(rows[-1]["matched"] and abs(rows[-1]["relative_difference"]) <= VOLUME_TOLERANCE)
    return rows


def _surface_rows(tg: dict, tw: dict) -> list[dict]:
    wild = {s["marker"]: s for s in tw["surfaces"]}
    rows = []
    for s in tg["surfaces"]:
        area = wild.get(s["marker"], {"area": 0.0, "triangles": 0})
        rows.append({"marker": s["marker"], "name": s["name"], "tetgen_area": s["area"], "tetwild_area": area["area"],
                     "tetgen_triangles": s["triangles"], "tetwild_triangles": area["triangles"],
                     "relative_difference": (area["area"] - s["area"]) / s["area"] if s["area"] else float("nan")})
        rows[-1]["agree"] = bool(abs(rows[-1]["relative_difference"]) <= VOLUME_TOLERANCE)
    return rows


# --- writing ---------------------------------------------------------------------------------


def write_comparison(comparison: Comparison, outdir, *, progress=None) -> list[Path]:
    """Write ``report.html``, ``compare.json`` and both meshes (``tetgen/``, ``tetwild/``) into ``outdir``.

    Everything is written into a hidden folder first and renamed into place.

    Returns
    -------
    list of Path
    """
    outdir = Path(outdir)
    if progress:
        progress("render", "rendering views of both meshes (off-screen)")
    views = render_all(comparison.meshes, comparison.quality)
    found = {COMPARED[k]: MeshFolder(r.mesh, {m["material_id"]: m["name"] for m in r.materials}, r.surface_names,
                                     r.summary) for k, r in comparison.results.items()}
    clouds = read_clouds(comparison.results["tetgen"].summary, comparison.results["tetgen"].surface_names)[0]
    scene = interactive_views(found, comparison.quality, {label: clouds for label in found})
    if progress:
        progress("write", f"writing {outdir}")
    page = comparison_page(comparison, views, scene)
    with staging_folder(outdir) as staging:
        for key, result in comparison.results.items():
            result.write(staging / key)
        write_json(staging / "compare.json", comparison.data)
        (staging / "report.html").write_text(page, encoding="utf-8")
        return move_into_place(staging, outdir, [*comparison.results, "compare.json", "report.html"],
                               stale=RUN_OUTPUTS)


def comparison_page(comparison: Comparison, views: dict, scene: str = "") -> str:
    """The HTML page of a comparison (``scene``: the interactive section, if made)."""
    data = comparison.data
    tg, tw = data["meshers"]["tetgen"], data["meshers"]["tetwild"]
    agree = data["volumes_agree"]
    verdict = (f"Per-material volumes {'agree' if agree else 'DO NOT agree'} within "
               f"{100 * VOLUME_TOLERANCE:.2g} %: largest relative difference "
               f"{100 * data['max_relative_volume_difference']:.4f} %. "
               f"Both meshers got the same PLC: {'yes' if data['plc']['identical'] else 'NO'} "
               f"({data['plc']['triangles']} triangles, {data['plc']['vertices']} vertices)."
               + (f" TetWild meshed the model without its wells ({', '.join(data['tetwild_without_wells'])})."
                  if data["tetwild_without_wells"] else "") + " " + UNIT_NOTE)
    status = html.table(["check", "result"], [["volumes agree", "pass" if agree else "fail"]],
                        classes=[["text", "pass" if agree else "fail"]], caption="The comparison's verdict")
    return html.page(f"TetGen vs TetWild: {data['model']['name']}", _meta(data), [
        html.section("Verdict", status, note=verdict), _overview(data), scene, *_side_by_side(comparison),
        misfit_section({"TetGen": _misfit(tg), "TetWild": _misfit(tw)}, comparison.results["tetgen"].surface_names,
                       colors_of(comparison.meshes)[1], tg["misfit_missing"]),
        bounds_section({"TetGen": tg["quality_bounds"], "TetWild": tw["quality_bounds"]}),
        quality_section({"TetGen": tg, "TetWild": tw}), histogram_section({"TetGen": tg, "TetWild": tw}),
        views_section(views, comparison.meshes, {m["material_id"]: m["name"] for m in data["materials"]},
                      comparison.results["tetgen"].surface_names)])


def _meta(data: dict) -> str:
    return (f"foldmesh {data['foldmesh_version']} · {data['created']} · refine length "
            f"{data['model']['mesh']['refine_length']:g} m")


def _misfit(facts: dict) -> dict[int, dict]:
    return {int(m): f for m, f in facts["misfit"].items()}


def _overview(data: dict) -> str:
    tg, tw = data["meshers"]["tetgen"], data["meshers"]["tetwild"]
    rows = [
        ["nodes (count)", tg["counts"]["points"], tw["counts"]["points"]],
        ["tetrahedra (count)", tg["counts"]["tets"], tw["counts"]["tets"]],
        ["marked faces (count)", tg["counts"]["faces"], tw["counts"]["faces"]],
        ["compartments (count)", tg["counts"]["compartments"], tw["counts"]["compartments"]],
        ["total volume (m³)", tg["total_volume"], tw["total_volume"]],
        ["run time (s)", tg["run_time_s"], tw["run_time_s"]],
        ["volume stage (s)", tg["timings_s"].get("volume", float("nan")), tw["timings_s"].get("volume", float("nan"))],
        ["Hausdorff distance to PLC (m)", tg["boundary_distance"]["hausdorff"], tw["boundary_distance"]["hausdorff"]],
        ["mean distance to PLC (m)", tg["boundary_distance"]["mean"], tw["boundary_distance"]["mean"]],
    ]
    return html.section("Overview", html.table(["quantity (unit)", "TetGen", "TetWild"], rows,
                                               caption="Both meshes at a glance; each row names its unit"),
                        note=f"TetWild's envelope: {data['tolerance']['tetwild_envelope']:.4g} m "
                             f"({data['tolerance']['tetwild_envelope_relative']:g} of the domain diagonal). "
                             "Distances are two-sided between each mesh's marked faces and the PLC, sampled at "
                             "vertices, edge midpoints and centroids; the mean is area-weighted.")


def _side_by_side(comparison: Comparison) -> list[str]:
    """Per unit and per surface: both meshers' values, their difference and a verdict."""
    data = comparison.data
    mats_colors, surf_colors = colors_of(comparison.meshes)
    limit = f"within {100 * VOLUME_TOLERANCE:g} %"
    mat_rows, mat_classes = [], []
    for m in data["materials"]:
        mat_rows.append([m["name"], html.swatch(mats_colors.get(m["material_id"], "#888")), m["material_id"],
                         m["tetgen_volume"], m["tetwild_volume"], f"{100 * m['relative_difference']:+.4f}",
                         m["tetgen_tets"], m["tetwild_tets"], "agree" if m["agree"] else "DIFFER"])
        mat_classes.append(["text", "", "", "", "", "", "", "", "pass" if m["agree"] else "fail"])
    materials = html.section("Materials side by side", html.table(
        ["material", "colour", "id (MaterialIDs)", "TetGen volume (m³)", "TetWild volume (m³)", "difference (%)",
         "TetGen tets (count)", "TetWild tets (count)", f"verdict ({limit})"], mat_rows, classes=mat_classes,
        caption="Per unit: volumes of both meshes and their relative difference (TetWild - TetGen) / TetGen"))
    surf_rows, surf_classes = [], []
    for s in data["surfaces"]:
        surf_rows.append([s["name"], html.swatch(surf_colors.get(s["marker"], "#888")), s["marker"], s["tetgen_area"],
                          s["tetwild_area"], f"{100 * s['relative_difference']:+.4f}", s["tetgen_triangles"],
                          s["tetwild_triangles"], "agree" if s["agree"] else "DIFFER"])
        surf_classes.append(["text", "", "", "", "", "", "", "", "pass" if s["agree"] else "fail"])
    surfaces = html.section("Surfaces side by side", html.table(
        ["surface", "colour", "marker (FacetMarkers)", "TetGen area (m²)", "TetWild area (m²)", "difference (%)",
         "TetGen faces (count)", "TetWild faces (count)", f"verdict ({limit})"], surf_rows, classes=surf_classes,
        caption="Per surface: areas of both meshes and their relative difference"))
    return [materials, surfaces]
