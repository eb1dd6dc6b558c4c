"""The facts a report shows about one tetrahedral mesh, as plain JSON-ready data.

Everything here is a function of a :class:`~foldmesh.datatypes.TetMesh` (or
of arrays), so a mesh just produced by :func:`foldmesh.mesh` and one read
back from ``mesh.vtu`` / ``surfaces.vtu`` give the same numbers.
"""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.geometry.proximity import closest_on_triangles
from foldmesh.geometry.quality import aspect_ratio, dihedral_angles, radius_edge_ratio, statistics, tet_volumes
from foldmesh.plc.checks import triangle_areas

__all__ = ["METRICS", "quality_arrays", "mesh_facts", "histogram", "histogram_edges", "boundary_distance"]

# metric key -> (label with its unit, fixed histogram range or None, "larger is worse")
METRICS = {
    "radius_edge_ratio": ("radius-edge ratio R / L_min (–)", None, True),
    "min_dihedral_deg": ("minimum dihedral angle (°)", (0.0, 72.0), False),
    "aspect_ratio": ("aspect ratio L_max / (2 sqrt 6 r_in) (–)", None, True),
}


def quality_arrays(points: np.ndarray, tets: np.ndarray) -> dict[str, np.ndarray]:
    """Per-tetrahedron quality measures of (m, 4) tets: each value has shape (m,)."""
    return {"radius_edge_ratio": radius_edge_ratio(points, tets),
            "min_dihedral_deg": dihedral_angles(points, tets).min(axis=1),
            "aspect_ratio": aspect_ratio(points, tets)}


def histogram(values: np.ndarray, edges: np.ndarray) -> dict:
    """Counts of ``values`` in bins ``edges`` (n + 1,); values beyond the last edge land in the last bin."""
    values = np.asarray(values, dtype=float)
    clipped = np.clip(values[np.isfinite(values)], edges[0], edges[-1])
    counts, _ = np.histogram(clipped, bins=edges)
    return {"edges": [float(e) for e in edges], "counts": [int(c) for c in counts]}


def histogram_edges(metric: str, arrays, bins: int = 40) -> np.ndarray:
    """Shared bin edges of one metric over several meshes, so their histograms compare bin by bin.

    Open-ended metrics (radius-edge ratio, aspect ratio) run from their best
    value to the largest 99.5th percentile, the worst tail folded into the last bin.
    """
    fixed = METRICS[metric][1]
    if fixed is not None:
        return np.linspace(*fixed, bins + 1)
    best = np.sqrt(6.0) / 4.0 if metric == "radius_edge_ratio" else 1.0
    tails = [np.percentile(a[np.isfinite(a)], 99.5) for a in arrays if np.any(np.isfinite(a))]
    top = max(tails + [best * 1.5])
    return np.linspace(best, top, bins + 1)


def mesh_facts(
    mesh: TetMesh,
    *,
    material_names: dict[int, str],
    surface_names: dict[int, str],
    quality: dict[str, np.ndarray] | None = None,
    edges: dict[str, np.ndarray] | None = None,
) -> dict:
    """Counts, per-material volumes, per-surface areas and quality of one mesh.

    Parameters
    ----------
    mesh : TetMesh
    material_names, surface_names : dict
        Id -> name.
    quality : dict, optional
        :func:`quality_arrays` of the mesh, if already computed.
    edges : dict, optional
        Histogram bin edges per metric (default: :func:`histogram_edges` of this mesh alone).

    Returns
    -------
    dict
        ``counts``, ``materials`` (id, name, tets, volume), ``total_volume``,
        ``surfaces`` (marker, name, triangles, area), ``quality`` (per metric:
        min / mean / p99 / max and ``histogram``).
    """
    points, tets, faces = mesh.points, mesh.tets, mesh.faces
    material_ids, facet_markers = mesh.material_ids, mesh.facet_markers
    vols = tet_volumes(points, tets)
    areas = triangle_areas(points, faces)
    quality = quality if quality is not None else quality_arrays(points, tets)
    mats = []
    for mid in sorted(set(np.unique(material_ids).tolist()) | set(material_names)):
        sel = material_ids == mid
        mats.append({"material_id": int(mid), "name": material_names.get(mid, f"material_{mid}"),
                     "tets": int(sel.sum()), "volume": float(vols[sel].sum())})
    surfs = []
    for marker in sorted(set(np.unique(facet_markers).tolist()) | set(surface_names)):
        sel = facet_markers == marker
        surfs.append({"marker": int(marker), "name": surface_names.get(marker, f"surface_{marker}"),
                      "triangles": int(sel.sum()), "area": float(areas[sel].sum())})
    q = {}
    for metric, values in quality.items():
        bins = edges[metric] if edges and metric in edges else histogram_edges(metric, [values])
        q[metric] = {**statistics(values[np.isfinite(values)]), "histogram": histogram(values, bins)}
    return {
        "counts": {"points": int(len(points)), "tets": int(len(tets)), "faces": int(len(faces)),
                   "materials": len(mats)},
        "materials": mats,
        "total_volume": float(vols.sum()),
        "surfaces": surfs,
        "quality": q,
    }


def _samples(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertices, edge midpoints and centroid of each triangle, shape (k, 7, 3)."""
    p = points[faces]
    mids = 0.5 * (p + np.roll(p, -1, axis=1))
    return np.concatenate([p, mids, p.mean(axis=1, keepdims=True)], axis=1)


def boundary_distance(points, faces, plc_vertices, plc_triangles, *, scale: float) -> dict:
    """Two-sided distance between a mesh's marked faces and the PLC.

    Each side is sampled at its triangles' vertices, edge midpoints and
    centroids; the mean is area-weighted.

    Parameters
    ----------
    points : (n, 3) float
    faces : (k, 3) int
    plc_vertices : (p, 3) float
    plc_triangles : (t, 3) int
    scale : float
        Model size (domain diagonal) for the relative values.

    Returns
    -------
    dict
        ``hausdorff``, ``mean`` (mesh to PLC), ``mesh_to_plc`` and
        ``plc_to_mesh`` (each ``max`` and ``mean``), and ``hausdorff_relative``.
    """
    # Centre both on the PLC so that single-precision distances keep their digits.
    center = 0.5 * (plc_vertices.min(axis=0) + plc_vertices.max(axis=0))
    a_pts, b_pts = points - center, plc_vertices - center

    def one_way(src_pts, src_faces, dst_pts, dst_faces):
        samples = _samples(src_pts, src_faces)
        d, _ = closest_on_triangles(dst_pts, dst_faces, samples.reshape(-1, 3))
        d = d.reshape(len(src_faces), -1)
        w = triangle_areas(src_pts, src_faces)
        return {"max": float(d.max()) if d.size else 0.0,
                "mean": float((d.mean(axis=1) * w).sum() / max(w.sum(), 1e-300))}

    there = one_way(a_pts, faces, b_pts, plc_triangles)
    back = one_way(b_pts, plc_triangles, a_pts, faces)
    hausdorff = max(there["max"], back["max"])
    return {"hausdorff": hausdorff, "mean": there["mean"], "mesh_to_plc": there, "plc_to_mesh": back,
            "hausdorff_relative": hausdorff / scale}
