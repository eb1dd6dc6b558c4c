"""Operations on ordered boundary loops and polylines.

A loop is an ``(k, d)`` array of vertices in order; the last vertex connects
back to the first, which is not repeated.  Loops in the parameter plane
(``d = 2``) are counter-clockwise, with the surface on their left.
"""

from __future__ import annotations

import numpy as np

from foldmesh.errors import InputError
from foldmesh.geometry.resample import arc_lengths, ramps, resample_loop, resample_polyline  # noqa: F401
from foldmesh.geometry.validate import as_chain, as_length, as_points

__all__ = ["corners", "resample_loop", "resample_polyline", "loop_area", "points_in_loop"]

#: Loops with fewer vertices than this are taken as exact polygons by
#: :func:`corners`: their default scale measures the true vertex angles.
COARSE_LOOP_VERTICES = 16

#: Default :func:`corners` scale of a dense loop, in median edge lengths.
CORNER_SCALE_EDGES = 4.0

#: Half-width (arc length) of the non-maximum suppression of :func:`corners`, in scales.
CORNER_WINDOW = 1.0

# Offsets examined at once when walking along a loop in corners().
_REACH_BLOCK = 32

# Work arrays of points_in_loop hold at most this many point-edge pairs.
_CHUNK_PAIRS = 1 << 22


def loop_area(loop_uv) -> float:
    """Signed area of a 2D loop by the shoelace formula.

    Parameters
    ----------
    loop_uv : (k, 2) float

    Returns
    -------
    float
        Positive for a counter-clockwise loop.
    """
    vertices = as_chain(loop_uv, "loop_uv")
    # Relative to a local origin: the shoelace sum cancels badly at UTM offsets.
    vertices = vertices - vertices.mean(axis=0)
    following = np.roll(vertices, -1, axis=0)
    return 0.5 * float(np.sum(vertices[:, 0] * following[:, 1] - following[:, 0] * vertices[:, 1]))


def points_in_loop(points_uv, loop_uv) -> np.ndarray:
    """Which points lie inside a closed 2D loop (crossing-number test).

    Edges are bucketed by height, so each point is tested only against the
    edges that reach its height: the cost grows like ``n`` times the number
    of edges crossing a horizontal line, not ``n * k``.

    Parameters
    ----------
    points_uv : (n, 2) float
    loop_uv : (k, 2) float
        Closed loop, either orientation.

    Returns
    -------
    (n,) bool
        True inside.  Points exactly on the loop may fall either way.
    """
    query = as_points(points_uv, "points_uv")
    vertices = as_chain(loop_uv, "loop_uv")
    lower, upper = vertices.min(axis=0), vertices.max(axis=0)
    inside = np.zeros(len(query), dtype=bool)
    if upper[1] <= lower[1]:
        return inside
    # Relative to the loop: crossing abscissae lose digits at UTM offsets.
    origin = 0.5 * (lower + upper)
    lower, upper = lower - origin, upper - origin
    a = vertices - origin
    b = np.roll(a, -1, axis=0)
    candidates = np.flatnonzero(np.all((query - origin >= lower) & (query - origin <= upper), axis=1))
    px, py = (query[candidates] - origin).T

    # An edge straddles py when min(y) <= py < max(y); binning with the same
    # monotone arithmetic keeps every straddling edge in the point's bin.
    n_bins = len(a)
    height = (upper[1] - lower[1]) / n_bins

    def bin_of(y):
        return np.clip(np.floor((y - lower[1]) / height), 0, n_bins - 1).astype(np.int64)

    first_bin = bin_of(np.minimum(a[:, 1], b[:, 1]))
    spans = bin_of(np.maximum(a[:, 1], b[:, 1])) - first_bin + 1
    entry_edge = np.repeat(np.arange(len(a)), spans)
    entry_bin = np.repeat(first_bin, spans) + ramps(spans)
    order = np.argsort(entry_bin, kind="stable")
    entry_edge = entry_edge[order]
    bin_start = np.searchsorted(entry_bin[order], np.arange(n_bins + 1))

    point_bin = bin_of(py)
    per_point = bin_start[point_bin + 1] - bin_start[point_bin]
    bounds = np.searchsorted(np.cumsum(per_point), np.arange(0, per_point.sum(), _CHUNK_PAIRS), side="right")
    for lo, hi in zip(bounds, np.append(bounds[1:], len(candidates))):
        owner = np.repeat(np.arange(lo, hi), per_point[lo:hi])
        edge = entry_edge[np.repeat(bin_start[point_bin[lo:hi]], per_point[lo:hi]) + ramps(per_point[lo:hi])]
        ay, by = a[edge, 1], b[edge, 1]
        straddles = (ay > py[owner]) != (by > py[owner])
        dy = np.where(straddles, by - ay, 1.0)
        crossing_x = a[edge, 0] + (py[owner] - ay) * (b[edge, 0] - a[edge, 0]) / dy
        crosses = straddles & (px[owner] < crossing_x)
        counts = np.bincount(owner[crosses] - lo, minlength=hi - lo)
        inside[candidates[lo:hi]] = counts % 2 == 1
    return inside


def _reach(vertices: np.ndarray, scale: float, step: int) -> np.ndarray:
    """Offset from each vertex to the first loop point at distance ``scale``, walking ``step`` (+1 or -1).

    Walking stops at the first crossing of the circle of radius ``scale``, so
    a notch narrower and shallower than ``scale`` is stepped over.  Where the
    loop never leaves the circle within half its vertices, the vertex half
    way round is used.
    """
    k = len(vertices)
    limit = max(1, k // 2)
    rows = np.arange(k)
    reached = np.zeros_like(vertices)
    inner = vertices.copy()  # last vertex seen inside the circle
    pending = rows
    for first in range(1, limit + 1, _REACH_BLOCK):
        offsets = np.arange(first, min(first + _REACH_BLOCK, limit + 1))
        ring = vertices[np.mod(pending[:, None] + step * offsets, k)]
        outside = np.linalg.norm(ring - vertices[pending, None], axis=2) >= scale
        hit = outside.any(axis=1)
        col = outside.argmax(axis=1)[hit]
        inside_pt = np.where((col > 0)[:, None], ring[hit, np.maximum(col - 1, 0)], inner[pending[hit]])
        # The crossing on segment inside_pt -> outside_pt, from |a + t e| = scale.
        a = inside_pt - vertices[pending[hit]]
        e = ring[hit, col] - inside_pt
        qa = np.einsum("ij,ij->i", e, e)
        qb = np.einsum("ij,ij->i", a, e)
        qc = np.einsum("ij,ij->i", a, a) - scale**2
        root = np.sqrt(np.maximum(qb * qb - qa * qc, 0.0))
        t = np.divide(root - qb, qa, out=np.ones_like(qa), where=qa > 0)
        reached[pending[hit]] = a + np.clip(t, 0.0, 1.0)[:, None] * e
        inner[pending[~hit]] = ring[~hit, -1]
        pending = pending[~hit]
        if not len(pending):
            break
    reached[pending] = inner[pending] - vertices[pending]
    return reached


def _interior_angles(vertices: np.ndarray, scale: float) -> np.ndarray:
    """Interior angle (degrees, 0..360 for a CCW loop) at each vertex, between the chords of length ``scale``."""
    ahead = _reach(vertices, scale, 1)
    back = _reach(vertices, scale, -1)
    cross = ahead[:, 0] * back[:, 1] - ahead[:, 1] * back[:, 0]
    dot = np.einsum("ij,ij->i", ahead, back)
    return np.mod(np.degrees(np.arctan2(cross, dot)), 360.0)


def _window_minima(values: np.ndarray, arc: np.ndarray, total: float, half_width: float) -> np.ndarray:
    """Whether each vertex has the smallest value (ties: smallest index) within ``half_width`` arc length."""
    k = len(values)
    rank = np.empty(k, dtype=np.int64)
    rank[np.lexsort((np.arange(k), values))] = np.arange(k)
    extended = np.concatenate([arc - total, arc, arc + total])
    lo = np.searchsorted(extended, arc - half_width, side="left")
    hi = np.searchsorted(extended, arc + half_width, side="right")
    columns = lo[:, None] + np.arange(int((hi - lo).max()))
    window = np.where(columns < hi[:, None], rank[np.mod(columns, k)], k)
    return rank == window.min(axis=1)


def corners(loop_uv, *, max_angle: float = 135.0, scale: float | None = None) -> np.ndarray:
    """Corner vertices of a closed 2D loop.

    The interior angle at a vertex is measured between the chords to the
    first points of the loop at distance ``scale`` before and after it.  This
    averages out the zig-zag of loops traced through noisy point clouds and
    steps over notches smaller than ``scale``.  Among vertices closer than
    ``scale`` along the loop only the sharpest is kept, so one geometric
    corner gives one index (and corners closer than ``scale`` merge).

    Parameters
    ----------
    loop_uv : (k, 2) float
        Ordered closed loop, counter-clockwise (a clockwise loop is measured
        as its reverse, so interior angles stay interior).
    max_angle : float
        Vertices whose interior angle is below this (degrees) are corners.
        Reflex vertices (above 180) never are.
    scale : float, optional
        Chord length of the angle measurement, in model units.  By default
        :data:`CORNER_SCALE_EDGES` (4) median edge lengths, at most 1/8 of
        the loop length; for loops of fewer than
        :data:`COARSE_LOOP_VERTICES` (16) vertices, taken as exact polygons,
        half the shortest edge, which measures the true vertex angles.  Pass
        it explicitly for a loop that mixes long edges and short real
        features, or a smaller one for a clean (e.g. resampled) loop.  At most
        half the loop length.

    Returns
    -------
    (c,) int64
        Indices into ``loop_uv`` of the corners, increasing.
    """
    vertices = as_chain(loop_uv, "loop_uv")
    vertices = vertices - vertices.mean(axis=0)
    if not 0 < max_angle <= 360:
        raise InputError(f"max_angle must be in (0, 360] degrees, got {max_angle!r}")
    edges, cumulative = arc_lengths(np.vstack([vertices, vertices[:1]]))
    total = cumulative[-1]
    if total <= 0:
        raise InputError(f"loop_uv has zero length (all {len(vertices)} vertices coincide); it has no corners")
    if scale is None:
        if len(vertices) < COARSE_LOOP_VERTICES:
            scale = 0.5 * edges[edges > 0].min()
        else:
            scale = min(CORNER_SCALE_EDGES * float(np.median(edges)), total / 8)
    scale = min(as_length(scale, "scale"), total / 2)

    angles = _interior_angles(vertices, scale)
    if loop_area(vertices) < 0:
        angles = 360.0 - angles
    sharpest = _window_minima(angles, cumulative[:-1], total, CORNER_WINDOW * scale)
    return np.flatnonzero(sharpest & (angles < max_angle)).astype(np.int64)
