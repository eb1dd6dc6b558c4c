"""summary.json: what a run did, built from the stages' results.

The pipeline hands over its intermediate results; this module only measures
and describes them (counts, areas, extension of each surface, materials,
the model as run).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from foldmesh.boundary import points_in_loop
from foldmesh.model import Model, model_hash
from foldmesh.plc.checks import triangle_areas
from foldmesh.tol import EXTENDED_AREA

__all__ = ["build_summary", "fit_report", "piece_report", "model_dict", "column_report"]


def build_summary(model: Model, fitted, sheets, sides: dict, network, assembled, tetra, regions, volumes, quality,
                  checks, wells, timings, tol, optimized=None, column=None, data=None, origin=(0.0, 0.0, 0.0),
                  pieces=(), meshed=None, plc_misfit=None) -> dict:
    """The summary of one run (local coordinates), as written to summary.json.

    Parameters
    ----------
    model : Model
    fitted : list of FittedSurface
        The model's surfaces, in order.
    sheets : list
        Every sheet (model surfaces, then box faces), in marker order.
    sides : dict
        Surface index -> [(bounding fault index, side)].
    network : Network
    assembled : AssembledPLC
    tetra : VolumeMesh
    regions : Regions
    volumes : (m,) float
        Tetrahedron volumes.
    quality : dict
    checks : list of str
    wells : list of dict
        Per-well report.
    timings : dict
        Stage -> seconds.
    tol : Tolerance
    optimized : Optimized, optional
        The optimisation stage's result: ``quality.optimization`` and its warnings.
    column : Column, optional
        The stratigraphic column as applied (:func:`foldmesh.surface.resolve_column`): ``stratigraphy``.
    data : list of PointCloud or TriSurface, optional
        Each model surface's data (local coordinates): ``surfaces[k].misfit``, the distance of the data inside
        the domain to the meshed surface.
    origin : (3,) float
        The local origin: places are reported in user coordinates.
    pieces : tuple of dict
        :attr:`foldmesh.io.load.Sources.pieces`: the multi-piece sources and how they were split.
    meshed : sequence of SurfaceSpec, optional
        The surfaces as meshed, in the order of ``fitted`` (a multi-piece source split into its pieces); default
        ``model.surfaces``.
    plc_misfit : dict, optional
        :func:`mesh_misfit` of the PLC's triangles (measured while the mesher ran): used when the marked faces are
        those triangles (:func:`same_faces`), else the misfit is measured on the faces.
    """
    from foldmesh import __version__

    points, faces, markers = tetra.points, regions.faces, regions.facet_markers
    areas = triangle_areas(points, faces)
    origin = np.asarray(origin, dtype=float)
    box = model.domain.shifted(-origin)
    if not data:
        misfit = {}
    elif plc_misfit is not None and same_faces(points, faces, markers, assembled.plc):
        misfit = plc_misfit  # measured on the PLC while the mesher ran: its triangles are the mesh's marked faces
    else:
        misfit = mesh_misfit(points, faces, markers, sheets, data, box)
    surfaces = []
    for k, sheet in enumerate(sheets):
        if any(entry["marker"] == sheet.marker for entry in surfaces):
            continue  # a further piece of a merged multi-piece source: counted in its first piece's entry
        mine = markers == sheet.marker
        entry = {"name": assembled.names.get(sheet.marker, sheet.name), "marker": sheet.marker, "role": sheet.role,
                 "triangles": int(mine.sum()), "area": float(areas[mine].sum())}
        if k < len(fitted):
            entry.update(fit_report(fitted[k], points, faces[mine], origin=origin,
                                    requested=(model.surfaces if meshed is None else meshed)[k].smoothing))
            if sheet.marker in misfit:
                m = misfit[sheet.marker]
                entry["misfit"] = {key: m[key] for key in ("points", "inside", "rms", "p99", "max", "mean")}
                entry["misfit"]["where"] = (np.asarray(m["where"]) + origin).tolist()
            entry["bounded_by"] = [sheets[j].name for j, _ in sides.get(k, [])]
            entry["finite"] = sheet.finite
            if sheet.finite:
                entry["line_ends_on_boundary"] = network.tips.get(k, 0)
        surfaces.append(entry)
    pieces = [piece_report(source, surfaces) for source in pieces]
    mats = []
    for m in regions.materials:
        sel = regions.material_ids == m["material_id"]
        mats.append({**m, "tets": int(sel.sum()), "volume": float(volumes[sel].sum())})
    complex_ = assembled.plc
    return {
        "foldmesh_version": __version__,
        "model": model_dict(model),
        "model_hash": model_hash(model),
        "counts": {"points": int(len(points)), "tets": int(len(tetra.tets)), "faces": int(len(faces)),
                   "plc_vertices": int(len(complex_.vertices)), "plc_triangles": int(len(complex_.triangles)),
                   "intersection_lines": len(network.lines), "triple_points": int(len(network.triple_points)),
                   "compartments": int(len(np.unique(regions.compartments)))},
        "surfaces": surfaces,
        **({"pieces": pieces} if pieces else {}),
        "materials": mats,
        "total_volume": float(volumes.sum()),
        "quality": quality,
        "optimization": {"requested": model.mesh.optimize, "applied": optimized.method if optimized else "none"},
        "checks": checks,
        "stratigraphy": column_report(model, column),
        "warnings": (list(column.warnings) if column else []) + list(regions.warnings)
                    + (list(optimized.warnings) if optimized else []),
        "timings_s": {k: round(v, 4) for k, v in timings.items()},
        "mesher_s": round(tetra.mesher_seconds, 4) if tetra.mesher_seconds is not None else None,
        "tolerance": {"scale": tol.scale, "merge": tol.merge_distance, "snap": tol.snap_distance},
        "wells": wells,
    }


def mesh_misfit(points, faces, markers, sheets, data, box) -> dict:
    """Facet marker -> distance statistics of the surface's data inside the domain to its meshed triangles.

    The numbers depend only on the triangles as sets of points: each triangle's vertices are taken in sorted order
    and the distances measured about the box's centre, so the PLC's triangles (measured while the mesher runs)
    give the mesh's marked faces' misfit bit for bit.
    """
    from foldmesh.datatypes import PointCloud
    from foldmesh.report.misfit import surface_misfit

    clouds = {sheets[k].marker: (d.points if isinstance(d, PointCloud) else d.vertices) for k, d in enumerate(data)}
    mesh = SimpleNamespace(points=points, faces=np.sort(faces, axis=1), facet_markers=markers)
    centre = 0.5 * (np.asarray(box.lower, dtype=float) + np.asarray(box.upper, dtype=float))
    return surface_misfit(mesh, clouds, list(box.lower) + list(box.upper), center=centre)


def same_faces(points, faces, markers, plc) -> bool:
    """Whether the marked faces are the PLC's triangles with their markers, on the PLC's vertices (TetGen with
    preserved facets, and the optimisation after it, keep them; fTetWild does not)."""
    n = len(plc.vertices)
    if len(faces) != len(plc.triangles) or len(points) < n or not np.array_equal(points[:n], plc.vertices):
        return False
    if len(faces) and int(faces.max()) >= n:
        return False

    def rows(triangles, ids):
        table = np.column_stack([np.sort(triangles, axis=1), ids]).astype(np.int64)
        return table[np.lexsort(table.T[::-1])]

    return bool(np.array_equal(rows(faces, markers), rows(plc.triangles, plc.markers)))


def column_report(model: Model, column) -> dict | None:
    """``stratigraphy`` of summary.json: the column as applied and what it changed."""
    if column is None:
        return None
    spec = model.stratigraphy
    return {"order": list(column.order), "order_inferred": column.inferred,
            "relations": {name: spec.relation(name) for name in column.order}, "on_crossing": spec.on_crossing,
            "changes": [dict(c) for c in column.changes], "not_in_column": list(column.left_out)}


def piece_report(source: dict, surfaces: list[dict]) -> dict:
    """summary.json's entry for one multi-piece source; its pieces' surface entries get ``piece_of`` and ``input_area``.

    ``areas`` are the meshed areas of the pieces (clipped to the domain), ``input_areas`` those of the input.
    """
    entries = {e["name"]: e for e in surfaces}
    out = dict(source)
    if source["merged"]:
        entry = entries[source["name"]]
        entry.update(pieces=source["pieces"], input_area=float(sum(source["input_areas"])))
        out["areas"] = [entry["area"]]
        return out
    for name, area in zip(source["surfaces"], source["input_areas"]):
        entries[name].update(piece_of=source["name"], input_area=area)
    out["areas"] = [entries[name]["area"] for name in source["surfaces"]]
    return out


def fit_report(fit, points, faces, *, origin=(0.0, 0.0, 0.0), requested=None) -> dict:
    """Per-surface facts of a FittedSurface: data, routing, smoothing, data misfit of the fit and its extension."""
    sheet = fit.sheet
    tri = points[faces]
    centroid_uv = sheet.to_uv(tri.mean(axis=1))
    area = triangle_areas(points, faces)
    outside = ~points_in_loop(centroid_uv, fit.data_loop)
    vertex_uv = sheet.to_uv(points[np.unique(faces)]) if len(faces) else np.zeros((0, 2))
    reach = float(sheet.distance_to_data(vertex_uv).max()) if len(vertex_uv) else 0.0
    total = float(area.sum()) or 1.0
    extension_area = float(area[outside].sum())
    out = {
        "points": fit.points, "duplicates_merged": fit.duplicates_merged,
        "planarity_ratio": fit.planarity, "point_spacing": fit.spacing,
        "boundary": fit.boundary, "unfold": sheet.unfold, "interpolation": sheet.height.method,
        "routing": fit.routing,
        "extension": {"extended": bool(extension_area > EXTENDED_AREA * total), "area": extension_area,
                      "fraction": extension_area / total, "max_distance_to_data": reach},
    }
    if fit.loops:
        out["loops"] = list(fit.loops)
    if fit.smoothing is not None:
        out["smoothing"] = {"requested": requested, "used": fit.smoothing}
    if fit.fit_misfit is not None:
        out["fit_misfit"] = {"rms": fit.fit_misfit["rms"], "max": fit.fit_misfit["max"],
                             "points": fit.fit_misfit.get("points"),
                             "where": (np.asarray(fit.fit_misfit["where"]) + np.asarray(origin)).tolist()}
    return out


def model_dict(model: Model) -> dict:
    """The model as it was run, for summary.json."""
    box = model.domain
    return {
        "name": model.name,
        "path": str(model.path) if model.path else None,
        "domain": {"box": list(box.lower) + list(box.upper)} if box else None,
        "mesh": {**{k: getattr(model.mesh, k) for k in model.mesh.__dataclass_fields__},
                 "radius_edge_bound": model.mesh.final_radius_edge_bound},
        "surfaces": [{"name": s.name, "role": s.role, "source": str(s.source) if s.source else None,
                      "refine_length": model.refine_length(s), "interpolation": s.interpolation,
                      "boundary": s.boundary, "unfold": s.unfold, "smoothing": s.smoothing,
                      **({"merge_pieces": True} if s.merge_pieces else {}),
                      **({"depth_sigma": s.depth_sigma, "correlation_length": s.correlation_length}
                         if s.depth_sigma is not None else {})} for s in model.surfaces],
        "units": [{"name": u.name, "material_id": u.material_id, "seeds": [list(p) for p in u.seeds]}
                  for u in model.units],
        "export": list(model.export),
        "stratigraphy": {"order": list(model.stratigraphy.order) if model.stratigraphy.order else None,
                         "relations": dict(model.stratigraphy.relations),  # stored as pairs
                         "on_crossing": model.stratigraphy.on_crossing},
        "realization": ({"seed": model.realization.seed, "index": model.realization.index}
                        if model.realization else None),
    }
