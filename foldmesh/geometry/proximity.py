"""Closest points on a triangle set (as trimesh.proximity): lifting onto input
surfaces, TetWild's marker recovery and the reports' boundary distances."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["closest_on_triangles", "closest_points_on_triangles", "closest_points", "barycentric_closest"]

#: Triangles examined per query point by :func:`closest_points` (nearest by centroid).
CANDIDATES = 12
#: Query-triangle pairs up to which :func:`closest_on_triangles` measures every pair in double precision with
#: numpy (a handful of unit seeds against a PLC: milliseconds) instead of building Open3D's scene — whose import
#: alone took about 1 s of a 10 s run.
EXACT_PAIRS = 2_000_000
#: Pairs measured at once by the exact path (bounds its temporaries to tens of MB).
_PAIR_BLOCK = 200_000


def closest_on_triangles(vertices: np.ndarray, triangles: np.ndarray, queries: np.ndarray, *,
                         exact_pairs: int = EXACT_PAIRS) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each query point to a triangle set, and the nearest triangle.

    Up to ``exact_pairs`` query-triangle pairs every pair is measured
    (:func:`closest_points_on_triangles`, double precision; ties go to the
    lowest triangle index).  Above, Open3D's ray-casting scene (Embree, single
    precision) finds the nearest triangle and the distance to it is computed
    again in double precision.  Centre the coordinates on the model first: a
    near tie between two triangles is decided to about 1e-7 of the
    coordinates' size there.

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
    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    queries = np.asarray(queries, dtype=float).reshape(-1, 3)
    if len(queries) == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    if len(queries) * len(triangles) <= exact_pairs:
        return _every_pair(vertices, triangles, queries)
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.ascontiguousarray(vertices, dtype=np.float32)),
                        o3d.core.Tensor(np.ascontiguousarray(triangles, dtype=np.uint32)))
    hit = scene.compute_closest_points(o3d.core.Tensor(np.ascontiguousarray(queries, dtype=np.float32)))
    nearest = hit["primitive_ids"].numpy().astype(np.int64)
    corners = vertices[triangles[nearest]]
    closest = closest_points_on_triangles(queries, corners[:, 0], corners[:, 1], corners[:, 2])
    return np.linalg.norm(queries - closest, axis=1), nearest


def _every_pair(vertices: np.ndarray, triangles: np.ndarray, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`closest_on_triangles` by measuring every pair (few queries: bounded by :data:`EXACT_PAIRS`)."""
    corners = vertices[triangles]
    distance = np.empty(len(queries))
    nearest = np.empty(len(queries), dtype=np.int64)
    step = max(1, _PAIR_BLOCK // len(triangles))
    for start in range(0, len(queries), step):  # blocks of query-triangle pairs, at most EXACT_PAIRS in all
        block = queries[start:start + step]
        p = np.repeat(block, len(triangles), axis=0)
        t = np.tile(corners, (len(block), 1, 1))
        d = np.linalg.norm(p - closest_points_on_triangles(p, t[:, 0], t[:, 1], t[:, 2]), axis=1)
        d = d.reshape(len(block), len(triangles))
        nearest[start:start + step] = np.argmin(d, axis=1)
        distance[start:start + step] = d[np.arange(len(block)), nearest[start:start + step]]
    return distance, nearest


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


def closest_points(points: np.ndarray, vertices: np.ndarray, triangles: np.ndarray,
                   tree: cKDTree | None = None, candidates: int = CANDIDATES):
    """Nearest triangle of a mesh to each point, with barycentric coordinates of the closest point on it.

    Parameters
    ----------
    points : (n, 3) float
    vertices : (v, 3) float
    triangles : (t, 3) int
    tree : cKDTree, optional
        Over the triangle centroids.
    candidates : int
        Triangles examined per point (nearest by centroid).

    Returns
    -------
    triangle : (n,) int64
    barycentric : (n, 3) float
        Of the closest point on that triangle; all in [0, 1], summing to 1.
    distance : (n,) float
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    corners = vertices[triangles]
    tree = tree or cKDTree(corners.mean(axis=1))
    k = int(min(candidates, len(triangles)))
    _, cand = tree.query(points, k=k)
    cand = cand.reshape(len(points), k)
    a, b, c = (corners[cand, i] for i in range(3))  # (n, k, 3)
    p = points[:, None, :]
    bary, dist = barycentric_closest(p, a, b, c)
    best = np.argmin(dist, axis=1)
    rows = np.arange(len(points))
    return cand[rows, best].astype(np.int64), bary[rows, best], dist[rows, best]



def barycentric_closest(p, a, b, c):
    """Barycentric coordinates (..., 3) of the closest point on triangles (a, b, c) to p, and the distance."""
    ab, ac, ap = b - a, c - a, p - a
    d00 = np.sum(ab * ab, axis=-1)
    d01 = np.sum(ab * ac, axis=-1)
    d11 = np.sum(ac * ac, axis=-1)
    d20 = np.sum(ap * ab, axis=-1)
    d21 = np.sum(ap * ac, axis=-1)
    denom = d00 * d11 - d01 * d01
    with np.errstate(divide="ignore", invalid="ignore"):
        v = (d11 * d20 - d01 * d21) / denom
        w = (d00 * d21 - d01 * d20) / denom
    u = 1.0 - v - w
    bary = np.stack([u, v, w], axis=-1)
    inside = np.all(bary >= 0, axis=-1) & np.isfinite(denom) & (denom > 0)
    # Outside: the nearest point on the nearest of the three edges.
    best_d = np.full(np.broadcast_shapes(p.shape[:-1], a.shape[:-1]), np.inf)
    best_b = np.zeros(best_d.shape + (3,))
    for i, (s, e) in enumerate(((a, b), (b, c), (c, a))):
        d = e - s
        dd = np.sum(d * d, axis=-1)
        t = np.clip(np.sum((p - s) * d, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        dist = np.linalg.norm(s + t[..., None] * d - p, axis=-1)
        better = dist < best_d
        edge_b = np.zeros(best_b.shape)
        edge_b[..., i] = 1.0 - t
        edge_b[..., (i + 1) % 3] = t
        best_d = np.where(better, dist, best_d)
        best_b = np.where(better[..., None], edge_b, best_b)
    foot = bary[..., :1] * a + bary[..., 1:2] * b + bary[..., 2:] * c
    plane_d = np.linalg.norm(foot - p, axis=-1)
    bary = np.where(inside[..., None], bary, best_b)
    return bary, np.where(inside, plane_d, best_d)
