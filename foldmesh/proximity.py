"""Closest points on a triangle set (as trimesh.proximity): used by TetWild's
marker recovery and by the reports' boundary distances."""

from __future__ import annotations

import numpy as np

__all__ = ["closest_on_triangles", "closest_points_on_triangles"]


def closest_on_triangles(vertices: np.ndarray, triangles: np.ndarray,
                         queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each query point to a triangle set, and the nearest triangle.

    Open3D's ray-casting scene (Embree, single precision) finds the nearest
    triangle; the distance to it is then computed again in double precision
    (:func:`closest_points_on_triangles`).  Centre the coordinates on the
    model first: a near tie between two triangles is decided to about 1e-7 of
    the coordinates' size.

    Parameters
    ----------
    vertices : (p, 3) float
    triangles : (t, 3) int
    queries : (q, 3) float

    Returns
    -------
    distance : (q,) float
    nearest : (q,) int
        Index of the nearest triangle.
    """
    import open3d as o3d

    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    queries = np.asarray(queries, dtype=float).reshape(-1, 3)
    if len(queries) == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.ascontiguousarray(vertices, dtype=np.float32)),
                        o3d.core.Tensor(np.ascontiguousarray(triangles, dtype=np.uint32)))
    hit = scene.compute_closest_points(o3d.core.Tensor(np.ascontiguousarray(queries, dtype=np.float32)))
    nearest = hit["primitive_ids"].numpy().astype(np.int64)
    corners = vertices[triangles[nearest]]
    closest = closest_points_on_triangles(queries, corners[:, 0], corners[:, 1], corners[:, 2])
    return np.linalg.norm(queries - closest, axis=1), nearest


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


def closest_points_on_triangles(points, a, b, c) -> np.ndarray:
    """Closest point of each triangle ``(a, b, c)`` to its point (Ericson's regions), shape (q, 3).

    Parameters
    ----------
    points, a, b, c : (q, 3) float
    """
    ab, ac = b - a, c - a
    d1, d2 = _dot(ab, points - a), _dot(ac, points - a)
    d3, d4 = _dot(ab, points - b), _dot(ac, points - b)
    d5, d6 = _dot(ab, points - c), _dot(ac, points - c)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        out = a + ab * (vb / denom)[:, None] + ac * (vc / denom)[:, None]
        # Later assignments win: the order is the reverse of Ericson's tests.
        regions = [
            ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
             lambda: b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]),
            ((vb <= 0) & (d2 >= 0) & (d6 <= 0), lambda: a + ac * (d2 / (d2 - d6))[:, None]),
            ((d6 >= 0) & (d5 <= d6), lambda: c),
            ((vc <= 0) & (d1 >= 0) & (d3 <= 0), lambda: a + ab * (d1 / (d1 - d3))[:, None]),
            ((d3 >= 0) & (d4 <= d3), lambda: b),
            ((d1 <= 0) & (d2 <= 0), lambda: a),
        ]
        for mask, where in regions:
            if np.any(mask):
                out[mask] = where()[mask]
    # A degenerate triangle (zero area) falls back to its nearest vertex.
    bad = ~np.all(np.isfinite(out), axis=1)
    if np.any(bad):
        corners = np.stack([a[bad], b[bad], c[bad]], axis=1)
        k = np.argmin(np.linalg.norm(corners - points[bad, None], axis=2), axis=1)
        out[bad] = corners[np.arange(len(k)), k]
    return out
