"""Resampling of ordered chains of points (loops and polylines) at a target edge length.

A core module: the boundary stage resamples data loops with it, the PLC
stage intersection lines, loops of finite surfaces and wells.  A loop is an
``(k, d)`` array whose last vertex connects back to the first (not
repeated); a polyline is open.
"""

from __future__ import annotations

import numpy as np

from foldmesh.errors import InputError
from foldmesh.geometry.validate import as_chain, as_fixed, as_length

__all__ = ["resample_loop", "resample_polyline", "subdivide_loop", "arc_lengths", "ramps"]


def arc_lengths(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge lengths ``(p-1,)`` and cumulative arc length ``(p,)`` of a chain of vertices."""
    edges = np.linalg.norm(np.diff(vertices, axis=0), axis=1)
    return edges, np.concatenate([[0.0], np.cumsum(edges)])


def _interpolate(vertices: np.ndarray, cumulative: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Points at arc lengths ``at`` along a chain of ``vertices`` with arc lengths ``cumulative``."""
    seg = np.clip(np.searchsorted(cumulative, at, side="right") - 1, 0, len(cumulative) - 2)
    edge = cumulative[seg + 1] - cumulative[seg]
    frac = np.divide(at - cumulative[seg], edge, out=np.zeros_like(at), where=edge > 0)
    frac = np.clip(frac, 0.0, 1.0)[:, None]
    return vertices[seg] + frac * (vertices[seg + 1] - vertices[seg])


def _parts(piece_lengths: np.ndarray, length: float, minimum: int) -> np.ndarray:
    """Number of equal parts of each piece: ``round(piece / length)``, at least 1, at least ``minimum`` in all."""
    parts = np.maximum(1, np.floor(piece_lengths / length + 0.5)).astype(np.int64)
    while parts.sum() < minimum:
        parts[np.argmax(piece_lengths / parts)] += 1
    return parts


def _piece_positions(starts: np.ndarray, piece_lengths: np.ndarray, parts: np.ndarray) -> np.ndarray:
    """Arc lengths of the output vertices: ``parts[p]`` equal steps from ``starts[p]``."""
    return np.repeat(starts, parts) + ramps(parts) * np.repeat(piece_lengths / parts, parts)


def resample_loop(loop_xyz, length: float, *, fixed=None) -> tuple[np.ndarray, np.ndarray]:
    """Resample a closed loop at a target edge length.

    The loop is cut at the fixed vertices into pieces; each piece is divided
    into ``round(piece_length / length)`` (at least 1) parts of equal arc
    length, with the new vertices on the input loop.  A loop never gets
    fewer than 3 vertices.

    Parameters
    ----------
    loop_xyz : (k, d) float
        Ordered closed loop, ``d`` 2 or 3.
    length : float
        Target edge length, in model units.
    fixed : (f,) int, optional
        Indices of vertices to keep exactly (corners).  Without them the loop
        is one piece starting at vertex 0.  Two fixed vertices at the same
        place give a zero-length edge.

    Returns
    -------
    points : (m, d) float
        The new loop.  It starts at the first fixed vertex (the smallest
        index), or at vertex 0 when nothing is fixed.
    fixed_out : (f,) int64
        Output index of each fixed vertex, in loop order, i.e. of
        ``np.unique(fixed)``; their coordinates are copied exactly.
    """
    vertices = as_chain(loop_xyz, "loop_xyz", dims=(2, 3))
    length = as_length(length, "length")
    fixed_in = as_fixed(fixed, len(vertices))
    closed = np.vstack([vertices, vertices[:1]])
    _, cumulative = arc_lengths(closed)
    total = cumulative[-1]
    if total <= 0:
        raise InputError(f"loop_xyz has zero length (all {len(vertices)} vertices coincide); nothing to resample")

    starts = fixed_in if len(fixed_in) else np.zeros(1, dtype=np.int64)
    begin = cumulative[starts]
    piece_lengths = np.diff(np.append(begin, begin[0] + total))
    parts = _parts(piece_lengths, length, 3)
    points = _interpolate(closed, cumulative, np.mod(_piece_positions(begin, piece_lengths, parts), total))
    first = np.cumsum(parts) - parts
    points[first] = vertices[starts]
    return points, (first if len(fixed_in) else np.zeros(0, dtype=np.int64))


def resample_polyline(points, length: float, *, fixed=None) -> tuple[np.ndarray, np.ndarray]:
    """Resample an open polyline at a target edge length.

    As :func:`resample_loop`, with both end points always fixed.

    Parameters
    ----------
    points : (p, d) float
        Ordered polyline, ``d`` 2 or 3.
    length : float
        Target edge length, in model units.
    fixed : (f,) int, optional
        Indices of further vertices to keep exactly.

    Returns
    -------
    points : (m, d) float
        The new polyline, from ``points[0]`` to ``points[-1]``.
    fixed_out : (g,) int64
        Output index of each fixed vertex in order along the polyline, end
        points included, i.e. of ``np.unique([0, *fixed, p - 1])``.
    """
    vertices = as_chain(points, "points", dims=(2, 3), minimum=2)
    length = as_length(length, "length")
    fixed_in = np.unique(np.concatenate([[0, len(vertices) - 1], as_fixed(fixed, len(vertices))]))
    _, cumulative = arc_lengths(vertices)
    if cumulative[-1] <= 0:
        raise InputError(f"points has zero length (all {len(vertices)} vertices coincide); nothing to resample")

    begin = cumulative[fixed_in]
    piece_lengths = np.diff(begin)
    parts = _parts(piece_lengths, length, 1)
    at = np.append(_piece_positions(begin[:-1], piece_lengths, parts), cumulative[-1])
    resampled = _interpolate(vertices, cumulative, at)
    fixed_out = np.append(np.cumsum(parts) - parts, len(at) - 1)
    resampled[fixed_out] = vertices[fixed_in]
    return resampled, fixed_out.astype(np.int64)


def ramps(lengths: np.ndarray) -> np.ndarray:
    """``0, 1, .., l-1`` for each ``l`` in ``lengths``, concatenated."""
    return np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)


def subdivide_loop(points: np.ndarray, length: float) -> np.ndarray:
    """Split every edge of a closed (k, d) loop into equal parts no longer than ``length``.

    The loop's own points are kept, in order (the first is not repeated);
    new points lie on the straight edges, so a loop of a triangulated
    surface stays exactly on its boundary edges.

    Returns
    -------
    (p, d) float
    """
    points = np.asarray(points, dtype=float)
    nxt = np.roll(points, -1, axis=0)
    counts = np.maximum(np.ceil(np.linalg.norm(nxt - points, axis=1) / length).astype(np.int64), 1)
    owner = np.repeat(np.arange(len(points)), counts)
    t = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)) / np.repeat(counts, counts)
    out = points[owner] + t[:, None] * (nxt[owner] - points[owner])
    out[t == 0] = points[owner[t == 0]]  # exact copies, not a + 0 * (b - a)
    return out
