"""The intersection network: polylines where surfaces meet, with their triple points.

Given the working meshes of all surfaces, every pair is intersected, the
segments are chained into polylines, the points where three surfaces meet
(triple points) are found and inserted into all three polylines at the same
coordinates, and every polyline is resampled at its target length between its
fixed nodes.  Both surfaces of a polyline later receive exactly these nodes as
constrained edges, which is what makes the assembled PLC conforming.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from foldmesh.geometry.intersect import chain_segments, intersect_meshes
from foldmesh.geometry.resample import resample_loop, resample_polyline
from foldmesh.geometry.segments import clip_polyline, polyline_segments, segment_crossings
from foldmesh.tol import TRIPLE_POINT_REACH

__all__ = ["Line", "intersection_lines", "insert_triple_points", "insert_nodes", "nearest_line", "resample_lines",
           "loop_lines", "snap_to_walls", "onto_walls"]

log = logging.getLogger(__name__)


@dataclass
class Line:
    """An intersection polyline between two surfaces (indices into the surface list).

    ``fixed`` holds indices of nodes that resampling must keep: end points and
    triple points.
    """

    pair: tuple[int, int]
    points: np.ndarray
    closed: bool
    fixed: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        if not self.closed and len(self.fixed) == 0:
            self.fixed = np.array([0, len(self.points) - 1], dtype=np.int64)


def intersection_lines(meshes, boxes, *, clip_lower, clip_upper, tol: float, quantize=None) -> list[Line]:
    """Intersect every pair of working meshes.

    Parameters
    ----------
    meshes : list of (vertices (n, 3), faces (m, 3))
    boxes : (s, 2, 3) float
        Axis-aligned bounds of each mesh, to skip pairs that cannot meet.
    clip_lower, clip_upper : (3,) float
        Only the parts of the lines inside this box are kept (plus the first
        node outside it, so lines reach past the box).
    tol : float
        Absolute length tolerance of the kernel.
    quantize : callable, optional
        Snaps coordinates relative to ``clip_lower`` to a scale-relative grid;
        used to give every line a canonical start and direction, so that a
        translated model yields the same lines in the same order.

    Returns
    -------
    list of Line
    """
    lines: list[Line] = []
    for i in range(len(meshes)):
        for j in range(i + 1, len(meshes)):
            if np.any(boxes[i, 0] > boxes[j, 1] + tol) or np.any(boxes[j, 0] > boxes[i, 1] + tol):
                continue
            segments, _ = intersect_meshes(*meshes[i], *meshes[j], tol=tol)
            if len(segments) == 0:
                continue
            pieces = [piece for points, closed in chain_segments(segments, tol=tol)
                      for piece in clip_polyline(points, closed, clip_lower, clip_upper)]
            keyed = [_canonical(points, closed, clip_lower, quantize) for points, closed in pieces]
            keyed.sort(key=lambda item: item[0])
            lines.extend(Line((i, j), points, closed) for _, points, closed in keyed)
    return lines


def _canonical(points: np.ndarray, closed: bool, origin, quantize):
    """Start and direction of a line fixed by its snapped coordinates, not by the last bits."""
    snapped = quantize(points - origin) if quantize is not None else points - origin
    keys = [tuple(row) for row in snapped.tolist()]
    if closed:
        start = min(range(len(keys)), key=keys.__getitem__)
        points, keys = np.roll(points, -start, axis=0), keys[start:] + keys[:start]
        if len(keys) > 2 and keys[-1] < keys[1]:
            points, keys = np.vstack([points[:1], points[1:][::-1]]), keys[:1] + keys[1:][::-1]
    elif keys[-1] < keys[0]:
        points, keys = points[::-1].copy(), keys[::-1]
    return keys[0], points, closed


def insert_triple_points(lines: list[Line], to_uv, *, tol: float, origin=(0.0, 0.0, 0.0),
                         names=None) -> tuple[list[Line], np.ndarray]:
    """Find where three surfaces meet and insert those points into all three lines.

    Two lines on the same surface ``a`` (with partners ``b`` and ``c``) cross
    at a point that lies on all three surfaces; it is found in the parameter
    plane of ``a`` and inserted, at identical coordinates, into the ``ab``,
    ``ac`` and ``bc`` lines.

    Parameters
    ----------
    lines : list of Line
    to_uv : sequence of callables
        ``to_uv[s](points (n, 3)) -> (n, 2)`` for each surface ``s``.
    tol : float
        Crossings and nodes closer than this are merged.

    Returns
    -------
    lines : list of Line
        New lines with triple points inserted and marked fixed.
    triple_points : (t, 3) float
    """
    by_surface: dict[int, list[int]] = {}
    for k, line in enumerate(lines):
        for s in line.pair:
            by_surface.setdefault(s, []).append(k)
    inserts: list[list[tuple[int, float, np.ndarray]]] = [[] for _ in lines]
    found: list[np.ndarray] = []
    for a, members in by_surface.items():
        segs = {k: polyline_segments(lines[k].points, lines[k].closed) for k in members}
        uv = {k: to_uv[a](s.reshape(-1, 3)).reshape(-1, 2, 2) for k, s in segs.items()}
        for x, kx in enumerate(members):
            for ky in members[x + 1:]:
                b, c = _other(lines[kx].pair, a), _other(lines[ky].pair, a)
                if b == c or a > min(b, c):
                    continue  # the same pair twice, or handled on the lowest surface of the triple
                hits = segment_crossings(uv[kx], uv[ky], eps=tol)
                kept: list[np.ndarray] = []
                for i, j, s, t in hits:
                    p = 0.5 * (_at(segs[kx][int(i)], s) + _at(segs[ky][int(j)], t))
                    # A crossing at a node is seen by both segments that share it.
                    if any(np.linalg.norm(p - q) <= tol for q in kept):
                        continue
                    kept.append(p)
                    found.append(p)
                    inserts[kx].append((int(i), s, p))
                    inserts[ky].append((int(j), t, p))
                    third = nearest_line((min(b, c), max(b, c)), p, lines, tol)
                    if third is None:
                        label = [names[k] if names else k for k in (a, b, c)]
                        log.warning("triple point %s of surfaces %s has no line between the other two",
                                    [float(f"{v:.10g}") for v in p + np.asarray(origin, dtype=float)], label)
                        continue
                    kz, seg, u = third
                    inserts[kz].append((seg, u, p))
    new_lines = [insert_nodes(line, ins, tol) for line, ins in zip(lines, inserts)]
    triple = np.array(found).reshape(-1, 3)
    return new_lines, triple


def _other(pair, s):
    return pair[1] if pair[0] == s else pair[0]


def _at(segment: np.ndarray, t: float) -> np.ndarray:
    return segment[0] + t * (segment[1] - segment[0])


def _nearest_segment(segments: np.ndarray, p: np.ndarray) -> tuple[int, float, float]:
    """The segment of (s, 2, 3) ``segments`` nearest to ``p``: its index, the parameter there, the distance."""
    d = segments[:, 1] - segments[:, 0]
    t = np.clip(np.einsum("ij,ij->i", p - segments[:, 0], d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
    dist = np.linalg.norm(segments[:, 0] + t[:, None] * d - p, axis=1)
    i = int(np.argmin(dist))
    return i, float(t[i]), float(dist[i])


def nearest_line(pair, p, lines, tol):
    """The line of ``pair`` nearest to ``p`` within ``TRIPLE_POINT_REACH * tol``: (line index, segment, parameter) or None."""
    best = None
    for k, line in enumerate(lines):
        if line.pair != pair:
            continue
        i, t, dist = _nearest_segment(polyline_segments(line.points, line.closed), p)
        if best is None or dist < best[0]:
            best = (dist, k, i, t)
    if best is None or best[0] > TRIPLE_POINT_REACH * tol:
        return None
    return best[1], best[2], best[3]


def insert_nodes(line: Line, inserts, tol: float) -> Line:
    """The line with the points of ``inserts`` ``[(segment, parameter, point (3,)), ...]`` as fixed nodes.

    A point within ``tol`` of a segment's end replaces that node; several points at one place give one node.
    """
    points = line.points.copy()
    fixed = set(int(f) for f in line.fixed)
    if not inserts:
        return Line(line.pair, points, line.closed, np.array(sorted(fixed), dtype=np.int64))
    n = len(points)
    segments = polyline_segments(points, line.closed)
    seg_len = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    new_nodes = []  # (position along the line, point, existing index or -1)
    for seg, t, p in inserts:
        if t * seg_len[seg] <= tol:
            points[seg] = p
            fixed.add(seg)
        elif (1 - t) * seg_len[seg] <= tol:
            points[(seg + 1) % n] = p
            fixed.add((seg + 1) % n)
        else:
            new_nodes.append((seg + t, p))
    position = np.concatenate([np.arange(n, dtype=float), [q for q, _ in new_nodes]])
    allpts = np.vstack([points] + [p[None] for _, p in new_nodes])
    is_fixed = np.concatenate([np.isin(np.arange(n), list(fixed)), np.ones(len(new_nodes), bool)])
    order = np.argsort(position, kind="stable")
    allpts, is_fixed = allpts[order], is_fixed[order]
    # Several crossings at one place (e.g. a box corner) must give one node.
    keep = np.ones(len(allpts), bool)
    keep[1:] = np.linalg.norm(np.diff(allpts, axis=0), axis=1) > tol
    if line.closed and len(allpts) > 1 and np.linalg.norm(allpts[-1] - allpts[0]) <= tol:
        keep[-1] = False
    merged_fixed = np.maximum.reduceat(is_fixed, np.flatnonzero(keep)) if keep.any() else is_fixed
    allpts = allpts[keep]
    fixed_idx = np.flatnonzero(merged_fixed)
    if not line.closed:
        fixed_idx = np.union1d(fixed_idx, [0, len(allpts) - 1])
    return Line(line.pair, allpts, line.closed, fixed_idx.astype(np.int64))


def resample_lines(lines: list[Line], lengths) -> list[Line]:
    """Resample every line between its fixed nodes at ``lengths[k]``; fixed nodes keep their coordinates."""
    out = []
    for line, length in zip(lines, lengths):
        resample = resample_loop if line.closed else resample_polyline
        points, fixed = resample(line.points, length, fixed=line.fixed)
        out.append(Line(line.pair, points, line.closed, fixed))
    return out


def snap_to_walls(lines: list[Line], lower, upper, *, tol: float, moves: dict | None = None) -> list[Line]:
    """Give every node within ``tol`` of a wall's plane that wall's coordinate exactly.

    The intersection kernel puts the nodes of a line on a wall within
    round-off (~1e-13 m) of its plane, on either side; snapped, every wall of
    the PLC (and of the mesh) is exactly planar, a simulator finds its nodes by
    ``x == xmin``, and a triple point shared by several lines stays one point.
    ``moves`` (from :func:`wall_moves`) first moves the nodes of wall lines that lie farther off their wall.
    """
    return [Line(line.pair, onto_walls(moved(line.points, moves), lower, upper, tol=tol), line.closed, line.fixed)
            for line in lines]


def wall_moves(lines: list[Line], walls: dict, *, tol: float, reach: float) -> dict:
    """Where the nodes of lines on walls that lie off their wall's plane (by ``tol`` to ``reach``) move to.

    Every node of a line on a wall lies on the wall by definition; a triple point of a curved surface, a fault
    and a wall is found in the surface's parameter plane, a little off the wall's plane.  ``walls``: sheet index
    -> (axis, coordinate).  Returns point (bytes of its (3,) float64 row) -> the point on its wall(s); applied to
    every line by :func:`moved`, so that a node shared by several lines stays one point.
    """
    moves: dict = {}
    for line in lines:
        for k in line.pair:
            if k not in walls:
                continue
            axis, value = walls[k]
            off = np.abs(line.points[:, axis] - value)
            for row in np.asarray(line.points, dtype=float)[(off > tol) & (off <= reach)]:
                target = moves.setdefault(row.tobytes(), row.copy())  # a node on two walls: both coordinates
                target[axis] = value
    return moves


def moved(points: np.ndarray, moves: dict | None) -> np.ndarray:
    """A copy of ``points`` (n, 3) with every point that ``moves`` names (exactly) replaced by its target."""
    points = np.array(points, dtype=float)
    if moves and len(points):
        for key, target in moves.items():
            points[np.all(points == np.frombuffer(key, dtype=float), axis=1)] = target
    return points


def onto_walls(points: np.ndarray, lower, upper, *, tol: float) -> np.ndarray:
    """A copy of ``points`` (n, 3) with every coordinate within ``tol`` of a wall's plane set to it exactly."""
    points = np.array(points, dtype=float)
    for side in np.array([lower, upper], dtype=float):
        on = np.abs(points - side) <= tol
        points[on] = np.broadcast_to(side, points.shape)[on]
    return points


def loop_lines(lines: list[Line], rings: dict[int, list[np.ndarray]], *, tol: float) -> tuple[list[Line], dict]:
    """The boundary loops of finite sheets as closed lines, with the ends of lines that stop on them.

    A line between a finite sheet ``k`` and another surface ends where it
    leaves ``k``: on one of ``k``'s loops.  That end point becomes a fixed
    node of the loop, so the loop, the line and the other surface share it.

    Parameters
    ----------
    lines : list of Line
    rings : dict
        Sheet index -> its loops (k, 3), outer first.
    tol : float
        End points within this distance of a loop lie on it.

    Returns
    -------
    loops : list of Line
        Closed lines with ``pair == (k, k)``.
    ends : dict
        Sheet index -> number of line ends on its loops (free tips and walls).
    """
    out, ends = [], {}
    for k, loops in rings.items():
        points = [line.points[[0, -1]] for line in lines if k in line.pair and not line.closed]
        points = np.vstack(points) if points else np.zeros((0, 3))
        count = 0
        for loop in loops:
            segs = polyline_segments(loop, True)
            inserts = []
            for p in points:
                i, t, dist = _nearest_segment(segs, p)
                if dist <= tol:
                    inserts.append((i, t, p))
            count += len(inserts)
            out.append(insert_nodes(Line((k, k), loop, True, np.zeros(0, dtype=np.int64)), inserts, tol))
        ends[k] = count
    return out, ends
