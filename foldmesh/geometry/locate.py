"""Which tetrahedron of a mesh holds each query point (seeds, material look-ups)."""

from __future__ import annotations

import numpy as np

from foldmesh.geometry.jit import njit

__all__ = ["locate_points"]


def locate_points(points: np.ndarray, tets: np.ndarray, queries: np.ndarray, *, tol: float = 1e-12) -> np.ndarray:
    """Index of a tetrahedron containing each query point, or -1.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
    queries : (q, 3) float
    tol : float
        Relative barycentric tolerance, so points on a face still count.

    Returns
    -------
    (q,) int
    """
    queries = np.ascontiguousarray(queries, dtype=float).reshape(-1, 3)
    out = np.full(len(queries), -1, dtype=np.int64)
    # Only tets whose bounding box (grown by tol) holds the point need barycentric coordinates.
    which, candidates = _box_candidates(np.ascontiguousarray(points, dtype=float),
                                        np.ascontiguousarray(tets, dtype=np.int64), queries, float(tol))
    for k, q in enumerate(queries):
        cand = candidates[which == k]
        if len(cand) == 0:
            continue
        c = points[tets[cand]]
        edges = np.stack([c[:, 1] - c[:, 0], c[:, 2] - c[:, 0], c[:, 3] - c[:, 0]], axis=2)
        good = np.abs(np.linalg.det(edges)) > 0
        if not np.any(good):
            continue
        cand, c, edges = cand[good], c[good], edges[good]
        lam = np.linalg.solve(edges, (q - c[:, 0])[..., None])[..., 0]
        bary = np.column_stack([1 - lam.sum(axis=1), lam])
        inside = np.flatnonzero(np.all(bary >= -tol, axis=1))
        if len(inside):
            out[k] = cand[inside[np.argmax(bary[inside].min(axis=1))]]
    return out


@njit
def _box_candidates(points, tets, queries, tol):
    """(query, tet) pairs whose tet's bounding box, grown by ``tol`` times its largest side, holds the query."""
    which, found = [], []
    lower, upper = np.empty(3), np.empty(3)
    for t in range(tets.shape[0]):
        for j in range(3):
            lower[j] = upper[j] = points[tets[t, 0], j]
        for k in range(1, 4):
            for j in range(3):
                lower[j] = min(lower[j], points[tets[t, k], j])
                upper[j] = max(upper[j], points[tets[t, k], j])
        slack = tol * max(upper[0] - lower[0], upper[1] - lower[1], upper[2] - lower[2])
        for q in range(queries.shape[0]):
            inside = True
            for j in range(3):
                if queries[q, j] < lower[j] - slack or queries[q, j] > upper[j] + slack:
                    inside = False
                    break
            if inside:
                which.append(q)
                found.append(t)
    return np.array(which, dtype=np.int64), np.array(found, dtype=np.int64)
