"""summary.json: what a run did, built from the stages' results.

The pipeline hands over its intermediate results; this module only measures
and describes them (counts, areas, extension of each surface, materials,
the model as run).
"""

from __future__ import annotations

import numpy as np

from foldmesh import boundary, plc
from foldmesh.model import Model

__all__ = ["build_summary", "model_dict"]


def build_summary(model, sheets, fitted, lines, triple, complex_, points, tets, vols, material_ids, materials,
                  compartments, faces, markers, quality, checks, warnings, timings, tol) -> dict:
    """The summary of one run (local coordinates), as written to summary.json."""
    from foldmesh import __version__

    areas = plc.triangle_areas(points, faces)
    surfaces = []
    for k, sheet in enumerate(sheets):
        mine = markers == sheet.marker
        entry = {"name": sheet.name, "marker": sheet.marker, "role": sheet.role,
                 "triangles": int(mine.sum()), "area": float(areas[mine].sum())}
        if k < len(fitted):
            entry.update(fit_report(fitted[k], points, faces[mine]))
        surfaces.append(entry)
    mats = []
    for m in materials:
        sel = material_ids == m["material_id"]
        mats.append({**m, "tets": int(sel.sum()), "volume": float(vols[sel].sum())})
    return {
        "foldmesh_version": __version__,
        "model": model_dict(model),
        "counts": {"points": int(len(points)), "tets": int(len(tets)), "faces": int(len(faces)),
                   "plc_vertices": int(len(complex_.vertices)), "plc_triangles": int(len(complex_.triangles)),
                   "intersection_lines": len(lines), "triple_points": int(len(triple)),
                   "compartments": int(len(np.unique(compartments)))},
        "surfaces": surfaces,
        "materials": mats,
        "total_volume": float(vols.sum()),
        "quality": quality,
        "checks": checks,
        "warnings": warnings,
        "timings_s": {k: round(v, 4) for k, v in timings.items()},
        "tolerance": {"scale": tol.scale, "merge": tol.merge_distance, "snap": tol.snap_distance},
    }


def fit_report(fit: dict, points, faces) -> dict:
    """Per-surface facts: data, routing and how far the surface was extended beyond its data."""
    sheet = fit["sheet"]
    tri = points[faces]
    centroid_uv = sheet.to_uv(tri.mean(axis=1))
    area = plc.triangle_areas(points, faces)
    outside = ~boundary.points_in_loop(centroid_uv, fit["data_loop"])
    vertex_uv = sheet.to_uv(points[np.unique(faces)]) if len(faces) else np.zeros((0, 2))
    reach = float(sheet.distance_to_data(vertex_uv).max()) if len(vertex_uv) else 0.0
    total = float(area.sum()) or 1.0
    extension_area = float(area[outside].sum())
    return {
        "points": fit["points"], "duplicates_merged": fit["duplicates"]["merged"],
        "planarity_ratio": fit["planarity"], "point_spacing": fit["spacing"],
        "boundary": fit["boundary"], "unfold": sheet.unfold, "interpolation": sheet.height.method,
        "routing": fit.get("routing"),
        "extension": {"extended": bool(extension_area > 1e-3 * total), "area": extension_area,
                      "fraction": extension_area / total, "max_distance_to_data": reach},
    }


def model_dict(model: Model) -> dict:
    """The model as it was run, for summary.json."""
    box = model.domain
    return {
        "name": model.name,
        "path": str(model.path) if model.path else None,
        "domain": {"box": list(box.lower) + list(box.upper)} if box else None,
        "mesh": {k: getattr(model.mesh, k) for k in model.mesh.__dataclass_fields__},
        "surfaces": [{"name": s.name, "role": s.role, "source": str(s.source) if s.source else None,
                      "refine_length": model.refine_length(s), "interpolation": s.interpolation,
                      "boundary": s.boundary, "unfold": s.unfold} for s in model.surfaces],
        "units": [{"name": u.name, "material_id": u.material_id, "seeds": [list(p) for p in u.seeds]}
                  for u in model.units],
        "export": list(model.export),
    }
