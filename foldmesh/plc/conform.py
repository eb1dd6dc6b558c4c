"""Stage 6: every surface remeshed so that it contains every intersection line and its boundary as edges.

:func:`conform_surfaces` triangulates each sheet in its parameter plane with
its lines (and well crossings) as constraints, lifts the result, keeps the
exact coordinates of the constraint nodes, and clips it to the domain and to
the kept side of its bounding faults.
"""

from __future__ import annotations

import numpy as np

from scipy.spatial import cKDTree

from foldmesh import boundary
from foldmesh.geometry.pieces import interior_edges
from foldmesh.geometry.quality import signed_areas
from foldmesh.geometry.segments import points_on_segments, segment_crossings, split_segments
from foldmesh.model import Box
from foldmesh.plc.assemble import unique_rows
from foldmesh.plc.build import Network
from foldmesh.plc.arrangement import WELD_REACH
from foldmesh.surface import MeshSheet, kept_side, triangulate
from foldmesh.tol import LOOP_SNAP, Tolerance

__all__ = ["surface_constraints", "conform_surfaces", "conform_sheet", "kept_against", "with_input_edges",
           "lines_near", "unfold_line_slivers"]

#: How many of the nearest lines an error names.
NAMED_LINES = 3


def conform_surfaces(sheets, network: Network, sides: dict, box: Box, *, min_angle: float,
                     tol: Tolerance, origin=(0.0, 0.0, 0.0)) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """Each sheet remeshed with its constraints and clipped: ``(vertices, triangles, marker)`` per sheet.

    Parameters
    ----------
    sheets : list
        Model surfaces then box faces, in marker order.
    network : Network
        From :func:`foldmesh.plc.build.build_network`.
    sides : dict
        Surface index -> bounding faults and sides (:func:`foldmesh.surface.fault_blocks`).
    box : Box
        The domain in local coordinates.
    min_angle : float
        Triangle's minimum angle, degrees.
    tol : Tolerance
    origin : (3,) float
        The local frame's origin in the user's frame (messages give places there).
    """
    corners = box.grown(tol.outline_reach * max(s.length for s in sheets)).corners
    pieces = []
    for k, sheet in enumerate(sheets):
        vertices, triangles = conform_sheet(sheet, k, network.lines, corners, min_angle=min_angle, tol=tol,
                                            points=network.wells.crossings.get(k), origin=origin,
                                            names=[s.name for s in sheets])
        centroids = vertices[triangles].mean(axis=1)
        faults = [(j, sign) for j, sign in sides.get(k, []) if sheets[j].role != "horizon"]
        keep = box.contains(centroids, tol=tol.snap_distance) & kept_side(centroids, faults, sheets)
        for j, sign in sides.get(k, []):
            if sheets[j].role == "horizon":
                keep &= kept_against(vertices, triangles, sheets[j], sign, _line_edges(network.lines, k, j),
                                     within=keep, tol=tol)
        pieces.append((vertices, triangles[keep], sheet.marker))
    return pieces


def _line_edges(lines, a: int, b: int) -> list[np.ndarray]:
    """The (n, 3) node chains of the lines where sheets ``a`` and ``b`` meet."""
    return [np.vstack([line.points, line.points[:1]]) if line.closed else line.points
            for line in lines if set(line.pair) == {a, b}]


def kept_against(vertices: np.ndarray, triangles: np.ndarray, other, sign: float, chains, *, within=None,
                 tol: Tolerance) -> np.ndarray:
    """Which triangles of a surface that ends against the horizon ``other`` are kept: shape (t,) bool.

    The surface's triangulation contains the lines where it meets ``other``
    (``chains``, (n, 3) node chains) as edges.  They cut it into regions, and
    each region is kept whole or dropped whole, by the side of ``other`` its
    vertices lie on (area-weighted; ``sign`` is the kept side of
    ``other.offset``).  Two horizons meet at a small angle, so a triangle's
    centroid (off the smooth surface) can lie on the wrong side of the other
    near the line; a whole region cannot.  Regions are taken among the
    triangles ``within`` ((t,) bool, those inside the domain): the lines end
    a little past the walls, the triangulation reaches farther.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    if len(triangles) == 0:
        return np.zeros(0, dtype=bool)
    cut = set()
    if chains:
        nodes = np.vstack(chains)
        dist, index = cKDTree(vertices).query(nodes)
        index = np.where(dist <= tol.merge_distance, index, -1)
        start = 0
        for chain in chains:
            ids = index[start:start + len(chain)]
            start += len(chain)
            pairs = np.column_stack([ids[:-1], ids[1:]])
            pairs = np.sort(pairs[(pairs >= 0).all(axis=1)], axis=1)
            cut.update(map(tuple, pairs.tolist()))
    edges = np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    owner = np.repeat(np.arange(len(triangles)), 3)
    keys, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    open_edge = np.array([tuple(e) not in cut for e in keys.tolist()]) if cut else np.ones(len(keys), bool)
    order = np.argsort(inverse, kind="stable")
    grouped, owners = inverse[order], owner[order]
    inner = np.ones(len(triangles), dtype=bool) if within is None else np.asarray(within, dtype=bool)
    same = (grouped[1:] == grouped[:-1]) & open_edge[grouped[1:]] & inner[owners[1:]] & inner[owners[:-1]]
    a, b = owners[:-1][same], owners[1:][same]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(triangles),) * 2)
    _, label = connected_components(graph, directed=False)
    corner = vertices[triangles]
    area = 0.5 * np.linalg.norm(np.cross(corner[:, 1] - corner[:, 0], corner[:, 2] - corner[:, 0]), axis=1)
    side = other.offset(vertices) * sign
    vote = np.bincount(label, area * side[triangles].mean(axis=1))
    return vote[label] > 0


def conform_sheet(sheet, index: int, lines, outline_corners: np.ndarray, *, min_angle: float, tol: Tolerance,
                  points=None, origin=(0.0, 0.0, 0.0), names=None) -> tuple[np.ndarray, np.ndarray]:
    """One sheet triangulated with its lines as constraints and lifted; constraint nodes keep their coordinates.

    A finite sheet is bounded by its own loops (which are among its lines);
    an unbounded one by its outline around ``outline_corners``.  ``names``
    (surface index -> name) lets an error name the surfaces whose lines meet
    at the place (:func:`lines_near`).  Triangles in
    the holes of a sheet with several loops are dropped.  A triangulated
    source keeps every input vertex and edge (:func:`with_input_edges`): its
    triangles are a refinement of the input triangles, so it lies exactly on
    the input surface and meets the other surfaces exactly along its lines.

    Returns
    -------
    vertices : (n, 3) float
    triangles : (m, 3) int
    """
    outline = np.zeros((0, 2)) if sheet.finite else sheet.outline(outline_corners, sheet.length)
    uv, xyz, segments = surface_constraints(lines, index, sheet.to_uv, outline, points=points)
    if sheet.finite:
        loops = [line for line in lines if line.pair == (index, index)]
        if loops:
            segments = segments[_inside(uv, segments, [sheet.to_uv(line.points) for line in loops])]
    if isinstance(sheet, MeshSheet) and sheet.keeps_input:
        uv, xyz, segments = with_input_edges(sheet, uv, xyz, segments, eps=LOOP_SNAP * sheet.length,
                                             reach=WELD_REACH * LOOP_SNAP * sheet.length)
    tri_uv, triangles = triangulate(uv, segments, length=sheet.length, min_angle=min_angle, snap=tol.quantize,
                                    name=sheet.name, stage="conform",
                                    locate=lambda p: sheet.lift(p) + np.asarray(origin, dtype=float),
                                    context=lambda p: lines_near(p, lines, index, sheet, names))
    triangles = unfold_line_slivers(tri_uv, triangles, segments, _line_nodes(lines, index, xyz))
    if len(sheet.loops) > 1:
        centroids = tri_uv[triangles].mean(axis=1)
        in_hole = np.zeros(len(triangles), dtype=bool)
        for hole in sheet.loops[1:]:
            in_hole |= boundary.points_in_loop(centroids, sheet.to_uv(hole))
        triangles = triangles[~in_hole]
    vertices = sheet.lift(tri_uv)
    fixed = np.all(np.isfinite(xyz), axis=1)
    vertices[: len(xyz)][fixed] = xyz[fixed]
    return vertices, triangles


def _line_nodes(lines, surface: int, xyz: np.ndarray) -> list[np.ndarray]:
    """The vertex ids of each intersection line of ``surface`` (not its loops), each (k,) int.

    ``xyz`` holds the constraint vertices' coordinates (line nodes exactly as the lines have them; NaN rows for
    vertices without them).
    """
    own = [line for line in lines if surface in line.pair and line.pair[0] != line.pair[1] and len(line.points) >= 3]
    known = np.flatnonzero(np.all(np.isfinite(xyz), axis=1))
    if not own or len(known) == 0:
        return []
    points = np.vstack([line.points for line in own])
    # Each line point's row in xyz: the first of its group among xyz's rows then the points.
    _, first, inverse = np.unique(np.vstack([xyz[known], points]), axis=0, return_index=True, return_inverse=True)
    at = first[inverse.ravel()[len(known):]]
    ids = np.where(at < len(known), known[np.minimum(at, len(known) - 1)], -1)
    starts = np.cumsum([0] + [len(line.points) for line in own])
    return [np.unique(part[part >= 0]) for part in (ids[a:b] for a, b in zip(starts[:-1], starts[1:]))]


def unfold_line_slivers(uv: np.ndarray, triangles: np.ndarray, segments: np.ndarray,
                        lines: list[np.ndarray]) -> np.ndarray:
    """Triangles with all three corners on one intersection line flipped away.

    Where a line bends a little at its nodes (it follows the input edges of
    the other surface), Triangle can leave slivers between the line's
    segments and a chord across its bends, with no vertex off the line: it
    may not split the segments, and a refinement point would encroach on
    them.  All three corners lie on both surfaces, so the sliver is a
    sub-metre flap along the other surface, which TetGen cannot mesh.  Each
    is flipped with the triangle across one of its edges that is not a
    constraint (``segments``: lines, loops, a triangulated source's input
    edges), where that triangle has a corner off the line and the two make
    a convex quadrilateral: both new triangles have that corner, so every
    flip removes one sliver and makes none.  ``lines``: the vertex ids of
    each line.  Returns the triangles, (t, 3), counter-clockwise.
    """
    if not lines or len(triangles) == 0:
        return triangles
    triangles = triangles.copy()
    n = max(len(uv), int(triangles.max()) + 1)
    count = np.zeros(n, dtype=np.int64)
    label = np.full(n, -1, dtype=np.int64)
    for q, ids in enumerate(lines):
        count[ids] += 1
        label[ids] = q
    constrained = {tuple(row) for row in np.sort(segments, axis=1).tolist()}
    on = {q: set(ids.tolist()) for q, ids in enumerate(lines)}

    def common(tri) -> int:
        """A line holding all three corners, or -1."""
        for v in tri:
            if count[v] == 1:
                q = int(label[v])
                return q if all(int(w) in on[q] for w in tri) else -1
        shared = set.intersection(*({q for q in range(len(lines)) if int(v) in on[q]} for v in tri))
        return min(shared) if shared else -1

    limit, passes = None, 0
    while True:
        # Corners on lines, those on one line only all on the same one (triple points may be on several).
        single = np.where(count[triangles] == 1, label[triangles], -1)
        top = single.max(axis=1)
        candidates = np.flatnonzero((count[triangles] > 0).all(axis=1)
                                    & ((single == top[:, None]) | (single < 0)).all(axis=1))
        # A pass flips the slivers it can; one behind another sliver goes in a later pass: at most one pass per
        # sliver there was (each flip removes one), whatever a corner on two lines does.
        limit = len(candidates) if limit is None else limit
        passes += 1
        flipped = False
        for t in candidates:
            q = common(triangles[t])
            if q < 0:
                continue
            tri = triangles[t]
            for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                a, b = int(a), int(b)
                if tuple(sorted((a, b))) in constrained:
                    continue
                across = np.flatnonzero((triangles == a).any(axis=1) & (triangles == b).any(axis=1))
                across = across[across != t]
                if len(across) != 1:
                    continue
                u = int(across[0])
                c = int(np.setdiff1d(triangles[u], [a, b])[0])
                if c in on[q]:
                    continue
                mid = int(np.setdiff1d(tri, [a, b])[0])
                pair = np.array([[a, mid, c], [mid, b, c]])
                area = signed_areas(uv, pair)
                if area[0] * area[1] <= 0:
                    continue  # not a convex quadrilateral: the flip would fold
                triangles[[t, u]] = pair if area[0] > 0 else pair[:, [0, 2, 1]]
                flipped = True
                break
        if not flipped or passes > limit:
            return triangles


def surface_constraints(lines, surface: int, to_uv, outline_uv: np.ndarray, points=None):
    """The planar straight-line graph of one surface.

    Parameters
    ----------
    lines : list of Line
        All intersection lines; those of ``surface`` are used.
    surface : int
    to_uv : callable
        Maps (n, 3) points of the surface to its (n, 2) parameter plane.
    outline_uv : (k, 2) float
        The closed outer outline of the triangulated region.
    points : (q, 3) float, optional
        Isolated vertices the triangulation must contain (well crossings).

    Returns
    -------
    uv : (n, 2) float
        Vertices: the nodes of the lines, then the outline.
    xyz : (n, 3) float
        Model coordinates of the line nodes; NaN for outline vertices.
    segments : (s, 2) int
    """
    own = [line for line in lines if surface in line.pair]
    blocks, seg_blocks, offset = [], [], 0
    for line in own:
        n = len(line.points)
        idx = np.arange(n) + offset
        seg_blocks.append(np.column_stack([idx, np.roll(idx, -1)]) if line.closed else np.column_stack([idx[:-1], idx[1:]]))
        blocks.append(line.points)
        offset += n
    if points is not None and len(points):
        blocks.append(np.asarray(points, dtype=float))
    xyz = np.vstack(blocks) if blocks else np.zeros((0, 3))
    # Lines meet at triple points with identical coordinates: one vertex each.
    xyz, inverse = unique_rows(xyz)
    segments = inverse[np.vstack(seg_blocks)] if seg_blocks else np.zeros((0, 2), np.int64)
    segments = np.unique(np.sort(segments, axis=1), axis=0)
    segments = segments[segments[:, 0] != segments[:, 1]]
    m = len(outline_uv)
    ring = np.arange(m) + len(xyz)
    segments = np.vstack([segments, np.column_stack([ring, np.roll(ring, -1)])])
    uv = np.vstack([to_uv(xyz), outline_uv]) if len(xyz) else outline_uv
    xyz = np.vstack([xyz, np.full((m, 3), np.nan)])
    return uv, xyz, segments


def with_input_edges(sheet, uv: np.ndarray, xyz: np.ndarray, segments: np.ndarray, *, eps: float,
                     reach: float | None = None):
    """A triangulated sheet's constraints plus its input vertices and interior edges.

    Input vertices within ``reach`` (default ``eps``; in the parameter
    plane) of a constraint node are that node (the network welds nodes that
    close: :data:`foldmesh.plc.arrangement.WELD_REACH`); the others are added with
    their exact coordinates.
    Interior input edges are split at the constraint nodes that lie on them
    (the intersection lines cross the input edges at their nodes: the lines
    were cut from the input triangles and keep those nodes).

    Returns
    -------
    uv, xyz, segments
        As :func:`surface_constraints` returns them, extended.
    """
    vertices = np.asarray(sheet.vertices, dtype=float)
    used = np.unique(sheet.faces)
    vertex_uv = sheet.to_uv(vertices[used])
    node = np.full(len(vertices), -1, dtype=np.int64)
    if len(uv):
        dist, nearest = cKDTree(uv).query(vertex_uv)
        close = dist <= (eps if reach is None else reach)
        node[used[close]] = nearest[close]
    fresh = used[node[used] < 0]
    node[fresh] = len(uv) + np.arange(len(fresh))
    uv = np.vstack([uv, sheet.to_uv(vertices[fresh])]) if len(fresh) else uv
    xyz = np.vstack([xyz, vertices[fresh]]) if len(fresh) else xyz
    edges = node[interior_edges(sheet.faces)]
    edges = edges[edges[:, 0] != edges[:, 1]]
    edges = split_segments(edges, points_on_segments(uv[edges], uv, eps=eps if reach is None else reach))
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    edges = edges[edges[:, 0] != edges[:, 1]]
    edges = _through_near_nodes(uv, edges, segments, eps if reach is None else reach)
    edges = edges[~_conflicting(uv, edges, segments, eps)]
    segments = np.unique(np.sort(np.vstack([segments, edges]), axis=1), axis=0)
    return uv, xyz, segments[segments[:, 0] != segments[:, 1]]


def lines_near(point_uv, lines, index: int, sheet, names=None) -> str:
    """Which lines of sheet ``index`` pass nearest to a (2,) parameter point, as message text.

    ``"lines with 'B' (12.5 away), with 'C' (13.1 away) and its own boundary loop (20.3 away)"``: the
    other surface of each line (or the sheet's loop), distances in the parameter plane.
    """
    point = np.asarray(point_uv, dtype=float).reshape(2)
    found = []
    for line in lines:
        if index not in line.pair or len(line.points) < 2:
            continue
        segs = sheet.to_uv(np.stack([line.points[:-1], line.points[1:]], axis=1).reshape(-1, 3)).reshape(-1, 2, 2)
        a, d = segs[:, 0], segs[:, 1] - segs[:, 0]
        t = np.clip(np.einsum("ij,ij->i", point - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        other = line.pair[1] if line.pair[0] == index else line.pair[0]
        label = "its own boundary loop" if other == index else (
            f"with {names[other]!r}" if names is not None else f"with surface {other}")
        found.append((float(np.linalg.norm(a + t[:, None] * d - point, axis=1).min()), label))
    found = sorted(set(found))[:NAMED_LINES]
    if not found:
        return "no line passes there"
    parts = [f"{label} ({dist:.3g} away)" for dist, label in found]
    return "lines there: " + ", ".join(parts)


def _inside(uv: np.ndarray, segments: np.ndarray, loops_uv: list[np.ndarray]) -> np.ndarray:
    """Which segments lie inside a finite sheet's region (its outer loop minus its holes), shape (s,) bool.

    The network cuts lines at the loops (:mod:`foldmesh.plc.arrangement`); a last
    sliver of a line that ends a hair outside its loop would be eaten by
    Triangle with the outside and reported lost.  Segments of the loops
    themselves (midpoints on them) count as inside.
    """
    middle = 0.5 * (uv[segments[:, 0]] + uv[segments[:, 1]])
    inside = boundary.points_in_loop(middle, loops_uv[0])
    for hole in loops_uv[1:]:
        inside &= ~boundary.points_in_loop(middle, hole)
    if inside.all():
        return inside
    ring = np.vstack([np.stack([loop, np.roll(loop, -1, axis=0)], axis=1) for loop in loops_uv])
    outside = np.flatnonzero(~inside)
    on = points_on_segments(ring, middle[outside], eps=1e-9 * float(np.ptp(uv, axis=0).max()))
    inside[outside[np.unique(on[:, 1].astype(np.int64))]] = True
    return inside


def _through_near_nodes(uv: np.ndarray, edges: np.ndarray, segments: np.ndarray, reach: float) -> np.ndarray:
    """Input edges that cross a line segment within ``reach`` of one of its nodes, split at that node.

    The arrangement puts a node where a line crosses an input edge, except
    within the weld reach of a line node (a node there would be welded back);
    where that node does not lie on the edge itself (a line leaving the
    boundary loop next to an input corner, crossing an edge from it a few
    snap distances in), the edge goes through the node instead of being
    dropped: it moves by at most ``reach``, where dropped, the refined
    triangles would cut across the input's bend along it.
    """
    if len(segments) == 0 or len(edges) == 0:
        return edges
    hits = segment_crossings(uv[edges], uv[segments], eps=0.0)
    if len(hits) == 0:
        return edges
    i, j, s, t = hits[:, 0].astype(np.int64), hits[:, 1].astype(np.int64), hits[:, 2], hits[:, 3]
    shared = (edges[i][:, :, None] == segments[j][:, None, :]).any(axis=(1, 2))
    length = np.linalg.norm(uv[segments[j, 1]] - uv[segments[j, 0]], axis=1)
    node = np.where(t <= 0.5, segments[j, 0], segments[j, 1])
    near = ~shared & (s > 0.0) & (s < 1.0) & (np.minimum(t, 1.0 - t) * length <= reach)
    if not near.any():
        return edges
    rows = np.unique(np.column_stack([i[near], node[near]]), axis=0)
    # Along each edge in order: the parameter of the node's foot on it.
    a, d = uv[edges[rows[:, 0], 0]], uv[edges[rows[:, 0], 1]] - uv[edges[rows[:, 0], 0]]
    foot = np.einsum("ij,ij->i", uv[rows[:, 1]] - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    order = np.lexsort((foot, rows[:, 0]))
    split = split_segments(edges, np.column_stack([rows[order], foot[order]]).astype(float))
    split = np.unique(np.sort(split, axis=1), axis=0)
    return split[split[:, 0] != split[:, 1]]


def _conflicting(uv: np.ndarray, edges: np.ndarray, segments: np.ndarray, eps: float) -> np.ndarray:
    """Which input edges Triangle could not keep together with the lines ``segments``, shape (e,) bool.

    An input edge that crosses a line segment away from a shared vertex, or
    passes within ``eps`` of a line node it does not end at (where an input
    boundary lies along another surface within the snap distance, with
    sliver triangles), is left out: the lines are shared with other
    surfaces and must stay; without that edge the refined triangles there
    follow the input a little less closely.
    """
    bad = np.zeros(len(edges), dtype=bool)
    if len(segments) == 0 or len(edges) == 0:
        return bad
    hits = segment_crossings(uv[edges], uv[segments], eps=0.0)
    if len(hits):
        i, j = hits[:, 0].astype(np.int64), hits[:, 1].astype(np.int64)
        shared = (edges[i][:, :, None] == segments[j][:, None, :]).any(axis=(1, 2))
        bad[i[~shared]] = True
    nodes = np.unique(segments)
    near = points_on_segments(uv[edges], uv[nodes], eps=eps)
    if len(near):
        e, p = near[:, 0].astype(np.int64), nodes[near[:, 1].astype(np.int64)]
        bad[e[(edges[e, 0] != p) & (edges[e, 1] != p)]] = True
    return bad
