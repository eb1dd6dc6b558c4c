"""Topology of a triangulated surface: its separate pieces (split largest first) and its interior edges.

A GOCAD fault file of a community fault model often holds several separate
patches of one fault in one TSurf (the Newport-Inglewood fault of the SCEC
CFM has eight).  A piece is a set of triangles connected through shared
vertices; pieces are ordered by area, largest first (ties: by their first
triangle in the input), and each keeps its triangles in input order and its
vertices in input order, renumbered from 0.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from foldmesh.geometry.quality import triangle_areas

__all__ = ["piece_labels", "split_pieces", "interior_edges"]


def piece_labels(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Piece of each triangle, shape (m,) int: 0 is the largest piece by area, then 1, ...

    Triangles sharing a vertex are in one piece.
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        return np.zeros(0, dtype=np.int64)
    n = int(max(len(vertices), faces.max() + 1))
    graph = coo_matrix((np.ones(2 * len(faces)), (faces[:, [0, 1]].ravel(), faces[:, [1, 2]].ravel())), shape=(n, n))
    _, vertex_label = connected_components(graph, directed=False)
    raw = vertex_label[faces[:, 0]]
    _, first, compact = np.unique(raw, return_index=True, return_inverse=True)
    area = np.bincount(compact, weights=triangle_areas(np.asarray(vertices, dtype=float), faces))
    # Largest area first; equal areas by the first triangle's position (a stable, reproducible order).
    order = np.lexsort((first, -area))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    return rank[compact]


def split_pieces(vertices: np.ndarray, faces: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The separate pieces of a triangulated surface, largest first: ``[(vertices (n_i, 3), faces (m_i, 3)), ...]``.

    Each piece keeps the coordinates of its vertices exactly; unused vertices
    are dropped.  A surface of one piece gives one entry.
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    labels = piece_labels(vertices, faces)
    out = []
    for k in range(int(labels.max()) + 1 if len(labels) else 0):
        mine = faces[labels == k]
        used = np.unique(mine)
        renumber = np.full(len(vertices), -1, dtype=np.int64)
        renumber[used] = np.arange(len(used))
        out.append((vertices[used], renumber[mine]))
    return out


def interior_edges(faces: np.ndarray) -> np.ndarray:
    """The (e, 2) vertex pairs (sorted) of a triangulation's edges shared by two or more triangles."""
    edges = np.sort(np.asarray(faces, dtype=np.int64)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    return unique[counts > 1]
