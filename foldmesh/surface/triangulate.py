"""Constrained Delaunay triangulation in a parameter plane (Shewchuk's Triangle)."""

from __future__ import annotations

import numpy as np
import triangle

from foldmesh.errors import SurfaceError
from foldmesh.geometry.sizing import max_triangle_area

__all__ = ["triangulate", "grid_mesh", "max_area_for"]

#: Triangle's area bound for a target edge length (the name this stage has used).
max_area_for = max_triangle_area


def triangulate(
    points: np.ndarray,
    segments: np.ndarray,
    *,
    length: float,
    min_angle: float = 25.0,
    snap=None,
    name: str = "surface",
    holes: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Quality conforming triangulation of a planar straight-line graph.

    Input vertices keep their positions and indices (they are the first
    ``len(points)`` output vertices) and no segment is split (Triangle's ``Y``
    switch), so that two surfaces sharing a polyline share its edges exactly.

    Parameters
    ----------
    points : (n, 2) float
        Vertices, without duplicates.
    segments : (s, 2) int
        Constrained edges; the outermost closed chain bounds the domain.
    length : float
        Target edge length; the maximum triangle area follows from it.
    min_angle : float
        Minimum angle in degrees for the quality refinement.
    snap : callable, optional
        Rounds local coordinates onto a scale-relative grid
        (:meth:`foldmesh.tol.Tolerance.quantize`) so that translated input gives
        the same triangulation.
    name : str
        Surface name for messages.
    holes : (h, 2) float, optional
        A point inside each hole: the region around it, up to the enclosing
        segments, is left empty.

    Returns
    -------
    uv : (m, 2) float
        ``uv[:n]`` equals ``points``; later rows are Steiner points.
    triangles : (t, 3) int
        Counter-clockwise triangles.

    Raises
    ------
    SurfaceError
        If Triangle had to split a constraint, which happens when two
        constraints cross away from a shared vertex.
    """
    points = np.ascontiguousarray(points, dtype=float)
    segments = np.ascontiguousarray(segments, dtype=np.int32)
    # Parameter coordinates are local to the surface's frame already; snapping
    # them removes the last-bit noise that a translation of the model adds.
    local = snap(points) if snap is not None else points
    switches = f"pq{min_angle:.6g}a{max_area_for(length):.17g}YYQ"
    pslg = {"vertices": local, "segments": segments}
    if holes is not None and len(holes):
        pslg["holes"] = np.ascontiguousarray(snap(holes) if snap is not None else holes, dtype=float)
    result = triangle.triangulate(pslg, switches)
    uv = np.array(result["vertices"], dtype=float)
    uv[: len(points)] = points
    tris = np.asarray(result["triangles"], dtype=np.int64)
    _check_segments(segments, tris, len(points), uv, name)
    return uv, tris


def _check_segments(segments: np.ndarray, tris: np.ndarray, n_input: int, uv: np.ndarray, name: str) -> None:
    edges = np.sort(np.vstack([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    n = max(int(tris.max(initial=0)) + 1, n_input)
    have = np.unique(edges[:, 0] * n + edges[:, 1])
    want = np.sort(segments.astype(np.int64), axis=1)
    missing = ~np.isin(want[:, 0] * n + want[:, 1], have)
    if np.any(missing):
        where = uv[want[missing][0]].mean(axis=0)
        raise SurfaceError(
            f"surface {name!r}: {int(missing.sum())} constraint edge(s) could not be kept "
            f"(first near parameter point {where.round(3).tolist()}); two constraint lines cross or touch "
            "there without a shared vertex — refine_length may be too coarse for lines this close"
        )


def grid_mesh(lower: np.ndarray, upper: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """A regular triangle grid covering a rectangle.

    Parameters
    ----------
    lower, upper : (2,) float
        Corners of the rectangle.
    spacing : float
        Target cell size.

    Returns
    -------
    uv : (n, 2) float
    triangles : (m, 3) int
    """
    nu = max(int(np.ceil((upper[0] - lower[0]) / spacing)), 1)
    nv = max(int(np.ceil((upper[1] - lower[1]) / spacing)), 1)
    u = np.linspace(lower[0], upper[0], nu + 1)
    v = np.linspace(lower[1], upper[1], nv + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    uv = np.column_stack([uu.ravel(), vv.ravel()])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * (nv + 1) + j).ravel()
    b, c, d = a + (nv + 1), a + (nv + 2), a + 1
    # Alternate the diagonal so the grid has no preferred direction.
    flip = ((i + j) % 2 == 1).ravel()
    t1 = np.where(flip[:, None], np.column_stack([a, b, d]), np.column_stack([a, b, c]))
    t2 = np.where(flip[:, None], np.column_stack([b, c, d]), np.column_stack([a, c, d]))
    return uv, np.vstack([t1, t2])
