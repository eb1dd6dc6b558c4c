"""Closest points on a triangle set (as trimesh.proximity): lifting onto input
surfaces, TetWild's marker recovery and the reports' boundary distances."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["closest_on_triangles", "closest_points_on_triangles", "closest_points", "barycentric_closest"]

#: Triangles examined per query point by :func:`closest_points` (nearest by centroid).
CANDIDATES = 12
#: Nearest triangles (by centroid) measured first for each query: their smallest distance bounds the search.
FIRST_GUESS = 8
#: Triangles are searched in classes of bounding-sphere radius within this factor of each other, so that a few large
#: triangles (coarse walls next to a fine surface) do not widen the search for all the others.
RADIUS_CLASS = 4.0
#: Query-candidate pairs measured at once (bounds the temporaries to tens of MB).
_PAIR_BLOCK = 200_000


def closest_on_triangles(vertices: np.ndarray, triangles: np.ndarray,
                         queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each query point to a triangle set, and the nearest triangle; exact, in double precision.

    Every triangle that can be nearest is measured
    (:func:`closest_points_on_triangles`): the distance to the
    :data:`FIRST_GUESS` triangles with the nearest centroids bounds it from
    above, and a triangle whose centroid lies farther than that bound plus its
    bounding sphere's radius cannot be nearer (k-d trees over the centroids,
    one per class of radius).  Ties go to the lowest triangle index, so the
    answer is the one measuring every pair would give.

    Parameters
    ----------
    vertices : (p, 3) float
    triangles : (t, 3) int
        At least one.
    queries : (q, 3) float

    Returns
    -------
    distance : (q,) float
    nearest : (q,) int
        Index of the nearest triangle.
    """
    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    queries = np.asarray(queries, dtype=float).reshape(-1, 3)
    if len(queries) == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    corners = vertices[triangles]
    centroids = corners.mean(axis=1)
    radius = np.linalg.norm(corners - centroids[:, None], axis=2).max(axis=1)
    extent = float(np.ptp(np.vstack([centroids, queries]), axis=0).max()) or 1.0
    slack = 1e-9 * extent  # round-off of the bounds: a candidate too many is measured, never one too few
    k = min(FIRST_GUESS, len(triangles))
    _, guess = cKDTree(centroids).query(queries, k=k)
    guess = guess.reshape(len(queries), k)
    rows = np.repeat(np.arange(len(queries)), k)
    first = _distances(queries, corners, rows, guess.ravel())
    bound = first.reshape(len(queries), k).min(axis=1)
    pairs_q, pairs_t, pairs_d = [rows], [guess.ravel()], [first]
    for members in _radius_classes(radius):
        q, t = _within(cKDTree(centroids[members]), queries, bound + radius[members].max() + slack)
        t = members[t]
        near = np.linalg.norm(queries[q] - centroids[t], axis=1) - radius[t] <= bound[q] + slack
        q, t = q[near], t[near]
        pairs_q.append(q), pairs_t.append(t), pairs_d.append(_distances(queries, corners, q, t))
    q, t, d = np.concatenate(pairs_q), np.concatenate(pairs_t), np.concatenate(pairs_d)
    order = np.lexsort((t, d, q))  # per query: the smallest distance, then the lowest triangle index
    best = order[np.searchsorted(q[order], np.arange(len(queries)))]
    return d[best], t[best]


def _within(tree: cKDTree, queries: np.ndarray, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(query, point) index pairs with the tree's point within ``reach[query]``: k nearest, k doubled until the
    k-th lies beyond the reach (vectorised; no loop over queries)."""
    out_q, out_t = [], []
    todo = np.arange(len(queries))
    k = min(16, tree.n)
    while len(todo):
        dist, idx = tree.query(queries[todo], k=k)
        dist, idx = dist.reshape(len(todo), k), idx.reshape(len(todo), k)
        inside = dist <= reach[todo, None]
        done = ~inside[:, -1] | (k == tree.n)
        rows, cols = np.nonzero(inside & done[:, None])
        out_q.append(todo[rows]), out_t.append(idx[rows, cols])
        todo = todo[~done]
        k = min(2 * k, tree.n)
    return np.concatenate(out_q), np.concatenate(out_t).astype(np.int64)


def _radius_classes(radius: np.ndarray) -> list[np.ndarray]:
    """Triangle indices grouped by bounding-sphere radius, each group's radii within :data:`RADIUS_CLASS`."""
    positive = radius[radius > 0]
    smallest = float(positive.min()) if len(positive) else 1.0
    level = np.floor(np.log(np.maximum(radius, smallest) / smallest) / np.log(RADIUS_CLASS)).astype(np.int64)
    return [np.flatnonzero(level == v) for v in np.unique(level)]


def _distances(queries: np.ndarray, corners: np.ndarray, q: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Distance from ``queries[q]`` to triangles ``corners[t]``, pair by pair, in blocks."""
    out = np.empty(len(q))
    for start in range(0, len(q), _PAIR_BLOCK):
        qq, tt = q[start:start + _PAIR_BLOCK], t[start:start + _PAIR_BLOCK]
        p, c = queries[qq], corners[tt]
        out[start:start + _PAIR_BLOCK] = np.linalg.norm(
            p - closest_points_on_triangles(p, c[:, 0], c[:, 1], c[:, 2]), axis=1)
    return out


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
