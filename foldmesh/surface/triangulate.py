"""Constrained Delaunay triangulation in a parameter plane (Shewchuk's Triangle)."""

from __future__ import annotations

import numpy as np
import triangle

from foldmesh.errors import SurfaceError
from foldmesh.geometry.isolate import run_isolated
from foldmesh.geometry.sizing import max_triangle_area

__all__ = ["triangulate", "check_pslg", "grid_mesh", "max_area_for"]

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
    stage: str = "surfaces",
    locate=None,
    context=None,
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
    stage : str
        The pipeline stage, for messages.
    context : callable, optional
        (2,) parameter point -> text naming what is there (the lines of which
        surfaces), added to the place in messages.
    locate : callable, optional
        Maps (k, 2) parameter points to (k, 3) points in the user's frame, so
        that messages give a place the user can find; without it they give
        the parameter point.

    Returns
    -------
    uv : (m, 2) float
        ``uv[:n]`` equals ``points``; later rows are Steiner points.
    triangles : (t, 3) int
        Counter-clockwise triangles.

    Raises
    ------
    SurfaceError
        The input is one Triangle cannot take (non-finite or coincident
        vertices, a segment of zero length or naming a missing vertex: checked
        first, since Triangle crashes on them), Triangle crashed anyway (it
        runs in a forked child, :func:`foldmesh.geometry.isolate.run_isolated`),
        or it had to split a constraint, which happens when two constraints
        cross away from a shared vertex.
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
    where = _where_function(locate, context)
    check_pslg(local, segments, name=name, stage=stage, where=where)

    def crashed(what: str) -> SurfaceError:
        return SurfaceError(f"surface {name!r} ({stage} stage): Triangle {what} on its {len(points)} vertices and "
                            f"{len(segments)} constraint edges; two of its lines are nearly coincident or cross "
                            "at a sliver — move the surface away from the surface or domain face it nearly "
                            "touches, or change refine_length")

    result = run_isolated(triangle.triangulate, pslg, switches, fail=crashed)
    if "triangles" not in result or len(result["triangles"]) == 0:
        raise SurfaceError(f"surface {name!r} ({stage} stage): Triangle made no triangles from its "
                           f"{len(points)} vertices; its outline encloses no area in its parameter plane")
    uv = np.array(result["vertices"], dtype=float)
    uv[: len(points)] = points
    tris = np.asarray(result["triangles"], dtype=np.int64)
    _check_segments(segments, tris, len(points), uv, name, where)
    return uv, tris


def _where_function(locate, context=None):
    """A function giving the message text of the place of one (2,) parameter point (and ``context(point)``)."""
    def where(point) -> str:
        point = np.asarray(point, dtype=float).reshape(1, 2)
        extra = f" ({context(point[0])})" if context is not None else ""
        if locate is None:
            return f"parameter point {[float(f'{c:.6g}') for c in point[0]]}{extra}"
        return f"{[float(f'{c:.10g}') for c in np.asarray(locate(point), dtype=float)[0]]}{extra}"
    return where


def check_pslg(points: np.ndarray, segments: np.ndarray, *, name: str, stage: str = "surfaces", where=None) -> None:
    """Refuse a planar straight-line graph that Triangle would crash on (it segfaults on coincident vertices).

    Parameters
    ----------
    points : (n, 2) float
        The vertices as Triangle gets them (snapped).
    segments : (s, 2) int
    name, stage : str
        For messages.
    where : callable, optional
        (2,) parameter point -> its place as text.

    Raises
    ------
    SurfaceError
        Non-finite vertices, two vertices at the same place, a segment naming a
        missing vertex, or one of zero length; naming the surface, the stage
        and the place.
    """
    where = where or _where_function(None)
    label = f"surface {name!r} ({stage} stage)"
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3 or not np.all(np.isfinite(points)):
        raise SurfaceError(f"{label}: {len(points)} parameter point(s), some not finite; at least 3 finite points "
                           "are needed — the surface's data or its fit are degenerate")
    if len(segments) and (segments.min() < 0 or segments.max() >= len(points)):
        raise SurfaceError(f"{label}: a constraint edge names a vertex that does not exist (internal error)")
    _, first, counts = np.unique(points, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 1):
        twice = first[np.flatnonzero(counts > 1)[0]]
        raise SurfaceError(f"{label}: {int((counts > 1).sum())} place(s) hold two constraint vertices, first near "
                           f"{where(points[twice])}: two of its intersection lines coincide there — the surface lies "
                           "on (or within round-off of) another surface or a domain face; move it, or remove one "
                           "of the two")
    if len(segments):
        zero = segments[:, 0] == segments[:, 1]
        if np.any(zero):
            raise SurfaceError(f"{label}: a constraint edge of zero length near "
                               f"{where(points[segments[np.flatnonzero(zero)[0], 0]])} (internal error)")


def _check_segments(segments: np.ndarray, tris: np.ndarray, n_input: int, uv: np.ndarray, name: str,
                    where) -> None:
    edges = np.sort(np.vstack([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    n = max(int(tris.max(initial=0)) + 1, n_input)
    have = np.unique(edges[:, 0] * n + edges[:, 1])
    want = np.sort(segments.astype(np.int64), axis=1)
    missing = ~np.isin(want[:, 0] * n + want[:, 1], have)
    if np.any(missing):
        place = uv[want[missing][0]].mean(axis=0)
        raise SurfaceError(
            f"surface {name!r}: {int(missing.sum())} constraint edge(s) could not be kept "
            f"(first near {where(place)}); two constraint lines cross or touch "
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
