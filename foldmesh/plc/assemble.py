"""Weld remeshed surfaces into one PLC with a facet marker per surface."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from foldmesh.datatypes import PLC

__all__ = ["weld", "edge_incidence", "unique_rows"]


def unique_rows(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exactly equal rows merged, in the order of their first appearance.

    Sorting by raw coordinates would order near-ties differently once the
    model is translated, and Triangle's and TetGen's results depend on the
    order of their input: first appearance keeps them translation invariant.

    Returns
    -------
    unique : (k, d) array
    inverse : (n,) int
        ``unique[inverse] == points``.
    """
    _, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return points[first[order]], rank[inverse.ravel()]


def weld(pieces, *, tol: float) -> PLC:
    """Concatenate triangle sets and merge vertices closer than ``tol``.

    Parameters
    ----------
    pieces : iterable of (vertices (n, 3), triangles (m, 3), marker int)
    tol : float
        Absolute weld distance.

    Returns
    -------
    PLC
        Unreferenced vertices dropped, triangles that collapsed removed.
    """
    verts, tris, marks, offset = [], [], [], 0
    for vertices, triangles, marker in pieces:
        verts.append(vertices)
        tris.append(triangles + offset)
        marks.append(np.full(len(triangles), marker, dtype=np.int64))
        offset += len(vertices)
    vertices = np.vstack(verts)
    triangles = np.vstack(tris)
    markers = np.concatenate(marks)
    # Exact duplicates first (shared polyline nodes), then a tolerance weld for rounding.
    vertices, inverse = unique_rows(vertices)
    triangles = inverse[triangles]
    pairs = cKDTree(vertices).query_pairs(tol, output_type="ndarray")
    if len(pairs):
        n = len(vertices)
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        _, labels = connected_components(graph, directed=False)
        first = np.full(labels.max() + 1, -1)
        first[labels[::-1]] = np.arange(n)[::-1]
        vertices = vertices[first]
        triangles = labels[triangles]
    ok = (triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2]) & (triangles[:, 0] != triangles[:, 2])
    triangles, markers = triangles[ok], markers[ok]
    # The same triangle from two surfaces (coincident surfaces) is kept once.
    key = np.sort(triangles, axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    first = np.sort(first)
    triangles, markers = triangles[first], markers[first]
    used, new_index = np.unique(triangles, return_inverse=True)
    return PLC(vertices[used], new_index.reshape(-1, 3), markers)


def edge_incidence(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique edges of a triangle set and how many triangles use each.

    Returns
    -------
    edges : (e, 2) int
    counts : (e,) int
    tri_edges : (m, 3) int
        Index into ``edges`` of each triangle's three edges.
    """
    all_edges = np.sort(np.stack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]], axis=1), axis=2)
    edges, inverse, counts = np.unique(all_edges.reshape(-1, 2), axis=0, return_inverse=True, return_counts=True)
    return edges, counts, inverse.reshape(-1, 3)
