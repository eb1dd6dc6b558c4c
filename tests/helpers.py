"""Small helpers shared by the tests (importable as ``helpers``)."""

from __future__ import annotations

import numpy as np

UTM = (5.5e5, 7.8e6, -1e4)


def tet_face_keys(tets: np.ndarray) -> np.ndarray:
    """Sorted vertex triples of every face of every tet, shape (4m, 3)."""
    faces = np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]])
    return np.sort(faces, axis=1)


def _segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(p, t) distances from (p, 3) points to the (t, 3) -> (t, 3) segments."""
    d = b - a
    t = np.einsum("ptk,tk->pt", points[:, None, :] - a[None], d) / np.maximum(np.einsum("tk,tk->t", d, d), 1e-300)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(a[None] + t[..., None] * d[None] - points[:, None, :], axis=2)


def distance_to_triangles(points, vertices, faces, *, chunk: int = 200) -> np.ndarray:
    """Exact (float64) distance from each of the (p, 3) points to a triangle set, shape (p,).

    Brute force over all triangles: the distance to the plane where the
    projection falls inside the triangle, else the distance to its edges.
    Coordinates are centred first, so UTM models keep their precision.
    """
    points, vertices = np.asarray(points, float), np.asarray(vertices, float)
    centre = vertices.mean(axis=0)
    a, b, c = (vertices[faces[:, k]] - centre for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    out = np.empty(len(points))
    for start in range(0, len(points), chunk):
        p = points[start:start + chunk] - centre
        height = np.einsum("ptk,tk->pt", p[:, None, :] - a[None], n)
        foot = p[:, None, :] - height[..., None] * n[None]
        inside = np.ones(height.shape, dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("ptk,tk->pt", np.cross(v - u, foot - u[None]), n) >= 0
        edges = np.minimum(np.minimum(_segment_distances(p, a, b), _segment_distances(p, b, c)),
                           _segment_distances(p, c, a))
        out[start:start + chunk] = np.where(inside, np.abs(height), edges).min(axis=1)
    return out


def distance_to_polylines(points, loops) -> np.ndarray:
    """Distance from each of the (p, 3) points to the nearest edge of closed (k, 3) loops, shape (p,)."""
    a = np.vstack([loop for loop in loops])
    b = np.vstack([np.roll(loop, -1, axis=0) for loop in loops])
    centre = a.mean(axis=0)
    return _segment_distances(np.asarray(points, float) - centre, a - centre, b - centre).min(axis=1)


def l_patch(length: float = 80.0, *, offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """A curved L-shaped patch (1000 x 1000, arms 400 wide) with a square cut-out, triangulated.

    Returns ``(vertices (n, 3), faces (m, 3))``: Triangle's quality mesh of the
    L with its hole at target edge ``length``, lifted onto a smooth surface
    that is a height field over the x-y plane.
    """
    import triangle

    outer = np.array([[0, 0], [1000, 0], [1000, 400], [400, 400], [400, 1000], [0, 1000]], float)
    hole = np.array([[100, 100], [300, 100], [300, 300], [100, 300]], float)
    ring_o, ring_h = np.arange(6), np.arange(4)
    segments = np.vstack([np.column_stack([ring_o, np.roll(ring_o, -1)]),
                          6 + np.column_stack([ring_h, np.roll(ring_h, -1)])])
    result = triangle.triangulate({"vertices": np.vstack([outer, hole]), "segments": segments,
                                   "holes": [[200.0, 200.0]]}, f"pq30a{0.433 * length**2:.6g}Q")
    uv = result["vertices"]
    z = 80 * np.sin(uv[:, 0] / 300) + 50 * np.cos(uv[:, 1] / 250) + 0.2 * uv[:, 0]
    return np.column_stack([uv, z]) + np.asarray(offset, float), np.asarray(result["triangles"], dtype=np.int64)
