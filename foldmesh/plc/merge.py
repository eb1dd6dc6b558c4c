"""One consistent constraint set per finite surface: its lines merged with its own boundary loops.

A finite surface (a fault that ends inside the domain, a triangulated source)
is bounded by its loops; the intersection lines of other surfaces with it,
and the walls' lines where it pokes out of the box, end on those loops.  Real
tip lines are wavy: once both are resampled at the refine length, a line that
runs close to the loop crosses it, or touches it, between their nodes, and
Triangle cannot keep two constraints that cross without a shared vertex.
:func:`merge_loop_crossings` makes them consistent before any surface is
triangulated:

- where a line's chord crosses or touches (within :data:`~foldmesh.tol.LOOP_SNAP`
  of the surface's refine length) a chord of the loop, the point *on the
  line* becomes a node of both (the line lies on two surfaces and keeps its
  place; the loop is the free edge of one surface and moves by at most the
  snap distance);
- the line is cut at those nodes, and the pieces that run outside the loop
  (where the surface does not exist) are dropped.

The lines are shared by both surfaces they lie on, so the partner surface
(another fault, a wall) receives exactly the same nodes.
"""

from __future__ import annotations

import numpy as np

from foldmesh.boundary import points_in_loop
from foldmesh.geometry.pieces import interior_edges
from foldmesh.geometry.segments import points_on_segments, polyline_segments, segment_crossings
from foldmesh.plc.network import Line, insert_nodes, nearest_line
from foldmesh.surface import MeshSheet
from foldmesh.tol import LOOP_SNAP

#: Passes over all sheets: a node added on one sheet can make chords cross on its partner sheet.
MERGE_ROUNDS = 3
#: Nodes of different lines closer than this many snap distances are welded: a crossing found within one snap
#: distance of two nodes leaves them up to two apart, and an input edge between them crosses both chords.
WELD_REACH = 2.0

__all__ = ["merge_loop_crossings"]


def merge_loop_crossings(lines: list[Line], loops: list[Line], sheets, *, tol: float,
                         rounds: int = MERGE_ROUNDS) -> tuple[list[Line], list[Line], dict]:
    """Every finite sheet's constraint lines with their crossings as shared nodes, lines cut at its loops.

    On each finite sheet, every pair of its lines (intersection lines, wall lines
    and, for a finite sheet, its own loops) whose chords cross or touch
    (within :data:`~foldmesh.tol.LOOP_SNAP` of the sheet's refine length) away
    from a node they share gets a shared node there: the point on the line
    for a line and a loop; the mean of the two chord points for two lines
    (a triple point the intersection stage missed between the resampled
    lines; the third surfaces' line gets it too when it passes there).
    Lines that crossed a loop are then cut at it and their pieces outside
    the sheet dropped.  Nodes added on one sheet may make chords cross on the
    partner sheet, so this runs until nothing changes (at most ``rounds``).

    Parameters
    ----------
    lines : list of Line
        Intersection lines (each between two different sheets), resampled.
    loops : list of Line
        Boundary loops of finite sheets (``pair == (k, k)``), resampled.
    sheets : list
        For each sheet's parameter map (``to_uv``), refine length and finiteness.
    tol : float
        Absolute distance under which two nodes are one (the network's snap distance).

    Returns
    -------
    lines, loops : list of Line
        Lines split where they left a loop (the outside pieces dropped) and
        loops with the new nodes, all marked fixed.
    cuts : dict
        Sheet index -> number of line segments dropped outside its loops.
    """
    cuts: dict[int, int] = {}
    walls = frozenset(k for k, sheet in enumerate(sheets) if sheet.role == "boundary")
    for _ in range(rounds):
        changed = False
        for k, sheet in enumerate(sheets):
            every = lines + loops
            members = [q for q, line in enumerate(every) if k in line.pair]
            if not sheet.finite or len(members) < 2:
                continue
            for q in members:  # the loops keep every node: input boundary vertices and line ends
                if every[q].pair[0] != every[q].pair[1]:
                    every[q] = _dedupe(every[q], LOOP_SNAP * sheet.length)
            welded = _weld_nodes(every, members, WELD_REACH * LOOP_SNAP * sheet.length, tol, walls, sheet.to_uv)
            inserts = _sheet_crossings(every, members, sheet, tol)
            if welded:
                lines, loops = every[: len(lines)], every[len(lines):]
            if not inserts and not welded:
                continue
            changed = True
            # A loop (a free edge) moves onto the lines by up to the snap distance; the lines keep their places.
            every = [insert_nodes(line, inserts[q], _snap(line, LOOP_SNAP * sheet.length, tol)) if q in inserts
                     else line for q, line in enumerate(every)]
            lines, loops = every[: len(lines)], every[len(lines):]
        if not changed:
            break
    for k, sheet in enumerate(sheets):
        mine = [loop for loop in loops if loop.pair == (k, k)]
        if sheet.finite and mine:
            lines, cut = _cut_outside(lines, k, mine, sheet, tol)
            if cut:
                cuts[k] = cut
    return lines, loops, cuts


def _snap(line: Line, eps: float, tol: float) -> float:
    """Distance within which an inserted node replaces a node of ``line``: ``eps`` for a loop, ``tol`` for a line."""
    return eps if line.pair[0] == line.pair[1] else tol


def _weld_nodes(every: list[Line], members: list[int], eps: float, tol: float, walls=frozenset(),
                to_uv=lambda p: p) -> bool:
    """Give nodes of lines of different surface pairs on one sheet within ``eps`` of each other one place, in place.

    Each cluster of such nodes moves to its first node on a wall line (a
    line on one of the sheets ``walls``: it stays on the plane of the wall),
    else on an intersection line, else on a loop, and becomes fixed; nodes of
    one line that end up at one place are merged.  Returns whether anything
    moved.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    points = np.vstack([every[q].points for q in members])
    owner = np.repeat(np.arange(len(members)), [len(every[q].points) for q in members])
    # Close in the sheet's parameter plane, where Triangle sees them (a steep sheet's nodes may differ more in 3D).
    pairs = cKDTree(to_uv(points)).query_pairs(eps, output_type="ndarray")
    if len(pairs) == 0:
        return False
    gap = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    # Two lines of one pair of surfaces are exact intersection curves: where they come close, they do.
    pair_of = np.array([min(every[q].pair) * 1_000_003 + max(every[q].pair) for q in members])[owner]
    pairs = pairs[(gap > 0) & (pair_of[pairs[:, 0]] != pair_of[pairs[:, 1]])]
    if len(pairs) == 0:
        return False
    n = len(points)
    _, label = connected_components(coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)),
                                    directed=False)
    kind = np.array([2 if every[q].pair[0] == every[q].pair[1] else 0 if set(every[q].pair) & walls else 1
                     for q in members])[owner]
    moved = np.unique(pairs.ravel())
    rank = kind * n + np.arange(n)
    best = np.full(n, 3 * n)
    np.minimum.at(best, label[moved], rank[moved])
    target = points[best[label[moved]] % n]
    points[moved] = target
    starts = np.concatenate([[0], np.cumsum([len(every[q].points) for q in members])])
    for x, q in enumerate(members):
        mine = moved[(moved >= starts[x]) & (moved < starts[x + 1])] - starts[x]
        if len(mine):
            line = every[q]
            every[q] = _dedupe(Line(line.pair, points[starts[x]:starts[x + 1]].copy(), line.closed,
                                    np.union1d(line.fixed, mine).astype(np.int64)), tol)
    return True


def _dedupe(line: Line, tol: float) -> Line:
    """The line with consecutive nodes closer than ``tol`` merged (each group at its first node; the end of an
    open line stays where it is)."""
    if len(line.points) < 3:
        return line
    keep = np.ones(len(line.points), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(line.points, axis=0), axis=1) > tol
    if line.closed and np.linalg.norm(line.points[-1] - line.points[0]) <= tol:
        keep[-1] = False
    if keep.all():
        return line
    is_fixed = np.zeros(len(line.points), dtype=bool)
    is_fixed[line.fixed] = True
    group = np.cumsum(keep) - 1
    fixed = np.unique(group[is_fixed])
    points = line.points[keep]
    if not line.closed:
        points[-1] = line.points[-1]
    if not line.closed:
        fixed = np.union1d(fixed, [0, len(points) - 1])
    return Line(line.pair, points, line.closed, fixed.astype(np.int64))


def _sheet_crossings(every: list[Line], members: list[int], sheet, tol: float) -> dict[int, list]:
    """Line index -> ``[(segment, parameter, point), ...]`` to insert for the crossings of ``members`` on ``sheet``."""
    eps = LOOP_SNAP * sheet.length
    segs = {q: polyline_segments(every[q].points, every[q].closed) for q in members}
    uv = {q: sheet.to_uv(segs[q].reshape(-1, 3)).reshape(-1, 2, 2) for q in members}
    inserts: dict[int, list] = {}
    if isinstance(sheet, MeshSheet) and sheet.keeps_input:
        _input_edge_crossings(every, members, sheet, segs, uv, eps, tol, inserts)
    for x, qx in enumerate(members):
        for qy in members[x + 1:]:
            loop_x, loop_y = every[qx].pair[0] == every[qx].pair[1], every[qy].pair[0] == every[qy].pair[1]
            if loop_x and loop_y:
                continue  # two loops of one sheet (outer and hole) do not meet
            for i, j, s, t in segment_crossings(uv[qx], uv[qy], eps=eps):
                i, j = int(i), int(j)
                if _shared_node(s, t, segs[qx][i], segs[qy][j], tol):
                    continue
                px = segs[qx][i, 0] + s * (segs[qx][i, 1] - segs[qx][i, 0])
                py = segs[qy][j, 0] + t * (segs[qy][j, 1] - segs[qy][j, 0])
                p = py if loop_x else px if loop_y else 0.5 * (px + py)
                inserts.setdefault(qx, []).append((i, s, p))
                inserts.setdefault(qy, []).append((j, t, p))
                if not (loop_x or loop_y):
                    _third_line(every, qx, qy, p, tol, inserts)
            if loop_x != loop_y:
                line, loop = (qy, qx) if loop_x else (qx, qy)
                _along_loop(every, line, loop, segs, uv, eps, inserts)
            elif not (loop_x or loop_y):
                _end_on_line(every, qx, qy, segs, uv, eps, inserts)
                _end_on_line(every, qy, qx, segs, uv, eps, inserts)
    return inserts


def _end_on_line(every: list[Line], end_of: int, on: int, segs: dict, uv: dict, eps: float, inserts: dict) -> None:
    """An end of line ``end_of`` within ``eps`` of a chord of line ``on`` (a T-junction) becomes a node of it."""
    line = every[end_of]
    if line.closed:
        return
    ends = np.vstack([uv[end_of][0, 0], uv[end_of][-1, 1]])
    for j, p, t in points_on_segments(uv[on], ends, eps=eps):
        point = line.points[0] if int(p) == 0 else line.points[-1]
        inserts.setdefault(on, []).append((int(j), float(t), point))


def _along_loop(every: list[Line], line: int, loop: int, segs: dict, uv: dict, eps: float, inserts: dict) -> None:
    """Where a line runs along its sheet's loop (a fault's tip edge laid on the surface that ends it), share nodes.

    A line node within ``eps`` of a loop chord becomes a loop node; a loop
    node within ``eps`` of a line chord moves onto the line (the foot point
    becomes a node of both).  The coincident stretch is then made of the same
    segments on both.
    """
    line_nodes = np.vstack([uv[line][:, 0], uv[line][-1:, 1]])
    for j, p, t in points_on_segments(uv[loop], line_nodes, eps=eps):
        point = every[line].points[int(p)]
        inserts.setdefault(loop, []).append((int(j), float(t), point))
    loop_nodes = uv[loop][:, 0]
    for i, _, t in points_on_segments(uv[line], loop_nodes, eps=eps):
        i = int(i)
        foot = segs[line][i, 0] + t * (segs[line][i, 1] - segs[line][i, 0])
        inserts.setdefault(line, []).append((i, float(t), foot))
        inserts.setdefault(loop, []).append((int(_) % len(loop_nodes), 0.0, foot))


def _input_edge_crossings(every, members, sheet, segs, uv, eps: float, tol: float, inserts: dict) -> None:
    """Crossings of lines with a triangulated sheet's interior input edges away from the lines' nodes.

    The conform stage keeps the input edges as constraints; a line chord
    that crosses one between the line's nodes (a node merged onto a loop, a
    chord between a triple point and its neighbour) gets a node there.
    """
    edges = interior_edges(sheet.faces)
    edge_uv = sheet.to_uv(np.asarray(sheet.vertices, dtype=float)[edges].reshape(-1, 3)).reshape(-1, 2, 2)
    for q in members:
        if every[q].pair[0] == every[q].pair[1]:
            continue  # the loops are the input boundary
        lengths = np.linalg.norm(uv[q][:, 1] - uv[q][:, 0], axis=1)
        for i, _, s, _ in segment_crossings(uv[q], edge_uv, eps=eps):
            i = int(i)
            # The line's own nodes lie on the input edges; an edge passing within eps of a node is split there.
            if min(s, 1.0 - s) * lengths[i] > eps:
                inserts.setdefault(q, []).append((i, s, segs[q][i, 0] + s * (segs[q][i, 1] - segs[q][i, 0])))


def _third_line(every: list[Line], qx: int, qy: int, p: np.ndarray, tol: float, inserts: dict) -> None:
    """Give the line between the two partner surfaces of lines ``qx`` and ``qy`` the triple point ``p`` too."""
    shared = set(every[qx].pair) & set(every[qy].pair)
    others = sorted((set(every[qx].pair) | set(every[qy].pair)) - shared)
    if len(others) != 2:
        return
    found = nearest_line(tuple(others), p, every, tol)
    if found is not None:
        q, segment, t = found
        inserts.setdefault(q, []).append((segment, t, p))


def _shared_node(s: float, t: float, segment: np.ndarray, ring_segment: np.ndarray, tol: float) -> bool:
    """Whether a crossing at parameters ``s``, ``t`` of two segments needs no new node.

    It is at a node both already share, or at an end of both: two nodes close
    to each other, which Triangle keeps as they are (and :func:`_weld_nodes`
    merges when they are closer than the snap distance).
    """
    at_end = [min(u, 1.0 - u) * float(np.linalg.norm(seg[1] - seg[0])) <= tol
              for u, seg in ((s, segment), (t, ring_segment))]
    return all(at_end)


def _cut_outside(lines: list[Line], k: int, loops: list[Line], sheet, eps: float) -> tuple[list[Line], int]:
    """The lines, those on finite sheet ``k`` without their segments outside its loops (in its parameter plane).

    A segment is outside when its midpoint lies outside the outer loop or
    inside a hole, farther than ``eps`` from every loop (a segment on the
    loop -- a wall line where the surface's edge lies on the wall, sharing
    the loop's nodes -- is kept).
    Returns the lines in their order, each of ``k``'s split into the runs of
    its kept segments, and how many segments were dropped.
    """
    outer = sheet.to_uv(loops[0].points)
    holes = [sheet.to_uv(loop.points) for loop in loops[1:]]
    ring = np.vstack([polyline_segments(sheet.to_uv(loop.points), True) for loop in loops])
    out, dropped = [], 0
    for line in lines:
        if k not in line.pair:
            out.append(line)
            continue
        segs = polyline_segments(line.points, line.closed)
        middle = sheet.to_uv(0.5 * (segs[:, 0] + segs[:, 1]))
        inside = points_in_loop(middle, outer)
        for hole in holes:
            inside &= ~points_in_loop(middle, hole)
        if not inside.all():
            inside |= _distance_to_segments(middle, ring) <= eps
        if inside.all():
            out.append(line)
            continue
        dropped += int((~inside).sum())
        out.extend(_runs(line, inside))
    return out, dropped


def _distance_to_segments(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance from (n, 2) points to the nearest of (m, 2, 2) segments, shape (n,)."""
    a, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    t = np.clip(np.einsum("nmk,mk->nm", points[:, None] - a[None], d) / np.maximum(np.einsum("mk,mk->m", d, d),
                                                                               1e-300), 0.0, 1.0)
    return np.linalg.norm(a[None] + t[..., None] * d[None] - points[:, None], axis=2).min(axis=1)


def _runs(line: Line, keep: np.ndarray) -> list[Line]:
    """Open lines made of the runs of consecutive kept segments (``keep`` per segment) of ``line``."""
    n = len(line.points)
    keep = np.asarray(keep, dtype=bool)
    if line.closed and keep.any():
        start = int(np.flatnonzero(~keep)[0]) + 1  # open the ring after a dropped segment
        order = (np.arange(n + 1) + start) % n
        keep = np.roll(keep, -start)
    else:
        order = np.arange(n)
    fixed = set(int(f) for f in line.fixed)
    pieces, k = [], 0
    while k < len(keep):
        if not keep[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(keep) and keep[j + 1]:
            j += 1
        idx = order[k:j + 2]
        piece_fixed = [i for i, v in enumerate(idx) if int(v) in fixed or i in (0, len(idx) - 1)]
        pieces.append(Line(line.pair, line.points[idx].copy(), False, np.array(piece_fixed, dtype=np.int64)))
        k = j + 1
    return pieces
