"""Segments and polylines: 2D segment crossings and clipping of polylines to a box."""

from __future__ import annotations

import numpy as np

from foldmesh.geometry.jit import njit

__all__ = ["segment_crossings", "self_crossings", "clip_polyline", "polyline_segments", "points_on_segments",
           "split_segments"]


def clip_polyline(points: np.ndarray, closed: bool, lower, upper):
    """Pieces of a polyline inside a box (Liang-Barsky clipping of every segment)."""
    seg = polyline_segments(points, closed)
    p, d = seg[:, 0], seg[:, 1] - seg[:, 0]
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lo = (lower - p) / d
        t_hi = (upper - p) / d
    t_enter = np.where(d == 0, np.where(p >= lower, -np.inf, np.inf), np.minimum(t_lo, t_hi))
    t_exit = np.where(d == 0, np.where(p <= upper, np.inf, -np.inf), np.maximum(t_lo, t_hi))
    a = np.clip(t_enter.max(axis=1), 0.0, 1.0)
    b = np.clip(t_exit.min(axis=1), 0.0, 1.0)
    valid = b > a
    if valid.all() and np.all(a == 0) and np.all(b == 1):
        return [(points, closed)]
    if not valid.any():
        return []
    # A piece continues from one segment to the next when both are kept whole at the joint.
    joins = valid[:-1] & valid[1:] & (b[:-1] == 1.0) & (a[1:] == 0.0)
    idx = np.flatnonzero(valid)
    starts = [i for i in idx if i == 0 or not joins[i - 1]]
    pieces = []
    for i in starts:
        j = i
        while j + 1 < len(seg) and joins[j]:
            j += 1
        body = [p[i] + a[i] * d[i]] + [seg[k, 1] for k in range(i, j)] + [p[j] + b[j] * d[j]]
        pieces.append(np.array(body))
    if closed and len(pieces) > 1 and valid[0] and valid[-1] and a[0] == 0.0 and b[-1] == 1.0:
        # The first and last pieces meet at the closing node.
        pieces[0] = np.vstack([pieces.pop()[:-1], pieces[0]])
    return [(piece, False) for piece in pieces]



@njit
def _crossings(a, b, eps):
    # a: (n, 2, 2) segments, b: (m, 2, 2) segments. Returns rows (i, j, s, t) of proper or end crossings.
    out = []
    for i in range(a.shape[0]):
        ax0 = min(a[i, 0, 0], a[i, 1, 0])
        ax1 = max(a[i, 0, 0], a[i, 1, 0])
        ay0 = min(a[i, 0, 1], a[i, 1, 1])
        ay1 = max(a[i, 0, 1], a[i, 1, 1])
        rx = a[i, 1, 0] - a[i, 0, 0]
        ry = a[i, 1, 1] - a[i, 0, 1]
        for j in range(b.shape[0]):
            if max(b[j, 0, 0], b[j, 1, 0]) < ax0 - eps or min(b[j, 0, 0], b[j, 1, 0]) > ax1 + eps:
                continue
            if max(b[j, 0, 1], b[j, 1, 1]) < ay0 - eps or min(b[j, 0, 1], b[j, 1, 1]) > ay1 + eps:
                continue
            sx = b[j, 1, 0] - b[j, 0, 0]
            sy = b[j, 1, 1] - b[j, 0, 1]
            den = rx * sy - ry * sx
            if den == 0.0:
                continue
            qx = b[j, 0, 0] - a[i, 0, 0]
            qy = b[j, 0, 1] - a[i, 0, 1]
            s = (qx * sy - qy * sx) / den
            t = (qx * ry - qy * rx) / den
            la = np.sqrt(rx * rx + ry * ry)
            lb = np.sqrt(sx * sx + sy * sy)
            if -eps / la <= s <= 1 + eps / la and -eps / lb <= t <= 1 + eps / lb:
                out.append((float(i), float(j), min(max(s, 0.0), 1.0), min(max(t, 0.0), 1.0)))
    res = np.empty((len(out), 4))
    for k in range(len(out)):
        res[k, 0], res[k, 1], res[k, 2], res[k, 3] = out[k]
    return res



def segment_crossings(a: np.ndarray, b: np.ndarray, *, eps: float) -> np.ndarray:
    """Crossings of two sets of 2D segments.

    Parameters
    ----------
    a : (n, 2, 2) float
    b : (m, 2, 2) float
    eps : float
        Segments that pass within about ``eps`` of each other's end count as
        crossing there.

    Returns
    -------
    (k, 4) float
        Rows ``(i, j, s, t)``: segment ``a[i]`` at parameter ``s`` meets
        ``b[j]`` at parameter ``t``.
    """
    if len(a) == 0 or len(b) == 0:
        return np.zeros((0, 4))
    return _crossings(np.ascontiguousarray(a, float), np.ascontiguousarray(b, float), float(eps))



@njit
def _sweep_crossings(seg, order, eps):
    # seg: (n, 2, 2); order: indices sorted by the segments' smallest x.  Rows (i, j, s, t), i < j.
    out = []
    n = seg.shape[0]
    for a in range(n):
        i = order[a]
        ax1 = max(seg[i, 0, 0], seg[i, 1, 0])
        ay0 = min(seg[i, 0, 1], seg[i, 1, 1])
        ay1 = max(seg[i, 0, 1], seg[i, 1, 1])
        rx = seg[i, 1, 0] - seg[i, 0, 0]
        ry = seg[i, 1, 1] - seg[i, 0, 1]
        for b in range(a + 1, n):
            j = order[b]
            if min(seg[j, 0, 0], seg[j, 1, 0]) > ax1 + eps:
                break  # sorted by smallest x: no later segment reaches back
            if max(seg[j, 0, 1], seg[j, 1, 1]) < ay0 - eps or min(seg[j, 0, 1], seg[j, 1, 1]) > ay1 + eps:
                continue
            sx = seg[j, 1, 0] - seg[j, 0, 0]
            sy = seg[j, 1, 1] - seg[j, 0, 1]
            den = rx * sy - ry * sx
            if den == 0.0:
                continue
            qx = seg[j, 0, 0] - seg[i, 0, 0]
            qy = seg[j, 0, 1] - seg[i, 0, 1]
            s = (qx * sy - qy * sx) / den
            t = (qx * ry - qy * rx) / den
            la = np.sqrt(rx * rx + ry * ry)
            lb = np.sqrt(sx * sx + sy * sy)
            if -eps / la <= s <= 1 + eps / la and -eps / lb <= t <= 1 + eps / lb:
                s = min(max(s, 0.0), 1.0)
                t = min(max(t, 0.0), 1.0)
                if i < j:
                    out.append((float(i), float(j), s, t))
                else:
                    out.append((float(j), float(i), t, s))
    res = np.empty((len(out), 4))
    for k in range(len(out)):
        res[k, 0], res[k, 1], res[k, 2], res[k, 3] = out[k]
    return res


def self_crossings(segments: np.ndarray, *, eps: float) -> np.ndarray:
    """Crossings among one set of 2D segments (a sweep over their x extents, no all-pairs test).

    Parameters
    ----------
    segments : (n, 2, 2) float
    eps : float
        As for :func:`segment_crossings`.

    Returns
    -------
    (k, 4) float
        Rows ``(i, j, s, t)`` with ``i < j``, sorted: ``segments[i]`` at ``s`` meets ``segments[j]`` at ``t``
        (segments sharing an end meet there too; the caller tells them apart).
    """
    segments = np.ascontiguousarray(segments, dtype=float).reshape(-1, 2, 2)
    if len(segments) < 2:
        return np.zeros((0, 4))
    order = np.argsort(segments[:, :, 0].min(axis=1), kind="stable")
    rows = _sweep_crossings(segments, order.astype(np.int64), float(eps))
    return rows[np.lexsort((rows[:, 1], rows[:, 0]))] if len(rows) else rows


def polyline_segments(points: np.ndarray, closed: bool) -> np.ndarray:
    nxt = np.roll(points, -1, axis=0) if closed else points[1:]
    return np.stack([points[: len(nxt)], nxt], axis=1)


def points_on_segments(segments: np.ndarray, points: np.ndarray, *, eps: float, near_ends: bool = False) -> np.ndarray:
    """Which points lie on which 2D segments, away from their ends.

    Parameters
    ----------
    segments : (m, 2, 2) float
    points : (n, 2) float
    eps : float
        A point within ``eps`` of a segment lies on it, unless it is within
        ``eps`` of one of the segment's ends (``near_ends``: those count too).

    Returns
    -------
    (k, 3) float
        Rows ``(segment, point, t)``, ``t`` the parameter along the segment, sorted by segment then ``t``.
    """
    from scipy.spatial import cKDTree

    segments, points = np.asarray(segments, float).reshape(-1, 2, 2), np.asarray(points, float).reshape(-1, 2)
    if len(segments) == 0 or len(points) == 0:
        return np.zeros((0, 3))
    a, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    length = np.linalg.norm(d, axis=1)
    near = cKDTree(points).query_ball_point(a + 0.5 * d, 0.5 * length + eps)
    counts = np.fromiter((len(n) for n in near), dtype=np.int64, count=len(near))
    seg = np.repeat(np.arange(len(segments)), counts)
    pt = np.fromiter((i for n in near for i in n), dtype=np.int64, count=int(counts.sum()))
    t = np.einsum("kd,kd->k", points[pt] - a[seg], d[seg]) / np.maximum(length[seg] ** 2, 1e-300)
    foot = a[seg] + t[:, None] * d[seg]
    margin = -eps if near_ends else eps
    on = (np.linalg.norm(points[pt] - foot, axis=1) <= eps) & (t * length[seg] > margin) \
        & ((1 - t) * length[seg] > margin)
    t = np.clip(t, 0.0, 1.0)
    rows = np.column_stack([seg[on], pt[on], t[on]])
    return rows[np.lexsort((rows[:, 2], rows[:, 0]))]


def split_segments(segments: np.ndarray, on: np.ndarray) -> np.ndarray:
    """(m, 2) int segments split at the points ``on`` lies on (rows ``(segment, point, t)`` sorted, as
    :func:`points_on_segments` gives them, ``point`` a vertex index): (m', 2) int."""
    segments = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
    if len(on) == 0:
        return segments
    seg, pt = on[:, 0].astype(np.int64), on[:, 1].astype(np.int64)
    # Each split segment becomes the chain start, its points in order, end.
    counts = np.bincount(seg, minlength=len(segments))
    chain_len = counts + 2
    starts = np.concatenate([[0], np.cumsum(chain_len)[:-1]])
    chain = np.empty(int(chain_len.sum()), dtype=np.int64)
    chain[starts] = segments[:, 0]
    chain[starts + chain_len - 1] = segments[:, 1]
    offset = np.cumsum(counts) - counts
    order_in_seg = np.arange(len(seg)) - offset[seg]
    chain[starts[seg] + 1 + order_in_seg] = pt
    last = np.zeros(len(chain), dtype=bool)
    last[starts + chain_len - 1] = True
    return np.column_stack([chain[:-1][~last[:-1]], chain[1:][~last[:-1]]])
