"""Wells as 1D constraints: where they cross surfaces, and their nodes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from foldmesh.errors import ModelError
from foldmesh.geometry.resample import resample_polyline
from foldmesh.geometry.segments import clip_polyline

__all__ = ["segment_triangle_crossings", "insert_nodes", "well_nodes", "attach_segments", "WellChains", "well_chains",
           "snap_crossings"]


def segment_triangle_crossings(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, *, tol: float) -> np.ndarray:
    """Where a polyline pierces a triangle mesh.

    Parameters
    ----------
    points : (p, 3) float
        The polyline (a well trajectory).
    vertices : (n, 3) float
    faces : (m, 3) int
    tol : float
        Absolute tolerance; crossings closer than this along the polyline are
        one crossing.

    Returns
    -------
    (c, 5) float
        Rows ``(segment, t, x, y, z)``: segment ``i`` from ``points[i]`` to
        ``points[i + 1]`` at parameter ``t`` in [0, 1], ordered along the line.
    """
    a, b = points[:-1], points[1:]
    tri = vertices[faces]
    lo, hi = tri.min(axis=1) - tol, tri.max(axis=1) + tol
    rows = []
    # One pass per well segment (a well has tens to hundreds), vectorised over triangles.
    for i, (p, q) in enumerate(zip(a, b)):
        cand = np.flatnonzero(np.all((np.maximum(p, q) >= lo) & (np.minimum(p, q) <= hi), axis=1))
        if len(cand) == 0:
            continue
        t, hit = _moller_trumbore(p, q - p, tri[cand], tol)
        ts = np.sort(t[hit])
        # A crossing through a shared edge or vertex is found in every triangle there.
        ts = ts[np.concatenate([[True], np.diff(ts) * np.linalg.norm(q - p) > tol])] if len(ts) else ts
        rows.extend((i, float(s), *(p + s * (q - p))) for s in ts)
    rows.sort(key=lambda r: (r[0], r[1]))
    rows = np.array(rows, dtype=float).reshape(-1, 5)
    # A crossing at a trajectory vertex is found at the end of one segment and the start of the next.
    apart = np.linalg.norm(np.diff(rows[:, 2:], axis=0), axis=1) > tol
    return rows[np.concatenate([[True], apart])] if len(rows) else rows


def _moller_trumbore(origin, direction, tri, tol):
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    pvec = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = origin - tri[:, 0]
    u = np.einsum("ij,ij->i", tvec, pvec) * inv
    qvec = np.cross(tvec, e1)
    v = (qvec @ direction) * inv
    t = np.einsum("ij,ij->i", e2, qvec) * inv
    # Barycentric slack relative to the triangle size keeps hits on shared edges.
    eps = tol / np.maximum(np.linalg.norm(e1, axis=1), 1e-300)
    hit = ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t >= -eps) & (t <= 1 + eps)
    return np.clip(t, 0.0, 1.0), hit


def insert_nodes(points: np.ndarray, crossings: np.ndarray, *, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Insert crossing points into a polyline.

    Parameters
    ----------
    points : (p, 3) float
    crossings : (c, 5) float
        From :func:`segment_triangle_crossings` (any number of meshes, stacked).
    tol : float
        A crossing within ``tol`` of an existing node replaces it.

    Returns
    -------
    points : (q, 3) float
    fixed : (f,) int
        Indices of the crossings and of the original vertices.
    """
    position = np.arange(len(points), dtype=float)
    pts = points.copy()
    # Every vertex of the trajectory stays a node: it is the survey the user gave.
    is_fixed = np.ones(len(points), dtype=bool)
    new_pos, new_pts = [], []
    seg_len = np.linalg.norm(np.diff(points, axis=0), axis=1)
    for seg, t, *xyz in crossings:
        seg = int(seg)
        if t * seg_len[seg] <= tol:
            pts[seg], is_fixed[seg] = xyz, True
        elif (1 - t) * seg_len[seg] <= tol:
            pts[seg + 1], is_fixed[seg + 1] = xyz, True
        else:
            new_pos.append(seg + t)
            new_pts.append(xyz)
    position = np.concatenate([position, new_pos])
    pts = np.vstack([pts, np.array(new_pts).reshape(-1, 3)])
    is_fixed = np.concatenate([is_fixed, np.ones(len(new_pos), dtype=bool)])
    order = np.argsort(position, kind="stable")
    return pts[order], np.flatnonzero(is_fixed[order])


def well_nodes(points: np.ndarray, meshes, accept, *, lower, upper, length: float, tol: float):
    """Nodes of one well inside the domain, with its surface crossings as fixed nodes.

    Parameters
    ----------
    points : (p, 3) float
        The trajectory.
    meshes : list of (vertices, faces)
        Working meshes of the surfaces.
    accept : callable
        ``accept(k, points (c, 3)) -> (c,) bool``: whether crossings with
        surface ``k`` lie on the part of it that is kept (inside the domain,
        on its side of a bounding fault).
    lower, upper : (3,) float
        The domain box; the well is clipped to it.
    length : float
        Target segment length.
    tol : float

    Returns
    -------
    pieces : list of (q, 3) float
        Resampled node chains (one per stretch of the well inside the box).
    crossings : dict
        Surface index -> (c, 3) crossing points.
    """
    pieces, crossings = [], {}
    for piece, _ in clip_polyline(np.asarray(points, float), False, lower, upper):
        found = []
        for k, (vertices, faces) in enumerate(meshes):
            hits = segment_triangle_crossings(piece, vertices, faces, tol=tol)
            if len(hits):
                hits = hits[accept(k, hits[:, 2:])]
                if len(hits):
                    crossings.setdefault(k, []).append(hits[:, 2:])
                    found.append(hits)
        hits = np.vstack(found) if found else np.zeros((0, 5))
        hits = hits[np.lexsort((hits[:, 1], hits[:, 0]))]
        nodes, fixed = insert_nodes(piece, hits, tol=tol)
        resampled, _ = resample_polyline(nodes, length, fixed=fixed)
        pieces.append(resampled)
    return pieces, {k: np.vstack(v) for k, v in crossings.items()}


def attach_segments(vertices: np.ndarray, chains, *, tol: float) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Add well node chains to a vertex set as edge constraints.

    Nodes within ``tol`` of an existing vertex (the crossing points, which are
    vertices of the surfaces) use it; the others are appended.

    Returns
    -------
    vertices : (n', 3) float
    segments : (e, 2) int
    node_ids : list of (q,) int
        Vertex index of every node of every chain.
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(vertices)
    extra, ids, segments = [], [], []
    n = len(vertices)
    for chain in chains:
        d, nearest = tree.query(chain)
        index = np.where(d <= tol, nearest, -1)
        new = index < 0
        index[new] = n + len(extra) + np.arange(int(new.sum()))
        extra.extend(chain[new])
        ids.append(index)
        segments.append(np.column_stack([index[:-1], index[1:]]))
    vertices = np.vstack([vertices, np.array(extra).reshape(-1, 3)])
    segments = np.vstack(segments) if segments else np.zeros((0, 2), dtype=np.int64)
    return vertices, segments, ids


@dataclass(frozen=True, eq=False)
class WellChains:
    """The wells' node chains and where they cross the surfaces.

    Attributes
    ----------
    chains : list of (str, (q, 3) float)
        Well name and node chain, one per stretch of a well inside the domain.
    crossings : dict
        Surface index -> (c, 3) crossing points (isolated constraint vertices of that surface).
    counts : dict
        Well name -> {surface name: number of crossings}.
    """

    chains: list = field(default_factory=list)
    crossings: dict = field(default_factory=dict)
    counts: dict = field(default_factory=dict)


def well_chains(wells, lengths, meshes, box, *, accept, names, tol) -> WellChains:
    """Node chains of every well and its crossings with the surfaces.

    Parameters
    ----------
    wells : sequence of Polyline
        Trajectories (local coordinates).
    lengths : sequence of float
        Node spacing of each well.
    meshes : list of (vertices, faces)
        Working meshes of the surfaces.
    box : Box
        The domain; wells are clipped to it.
    accept : callable
        ``accept(k, points) -> bool array``: whether crossings with surface
        ``k`` lie on its kept part (its side of bounding faults).
    names : list of str
        Surface names, for the counts.
    tol : Tolerance

    Raises
    ------
    ModelError
        A well lies entirely outside the domain.
    """
    chains, crossings, counts = [], {}, {}

    def inside(k, points):
        return box.contains(points, tol=tol.snap_distance) & accept(k, points)

    for well, length in zip(wells, lengths):
        pieces, found = well_nodes(well.points, meshes, inside, lower=box.lower, upper=box.upper, length=length,
                                   tol=tol.snap_distance)
        if not pieces:
            raise ModelError(f"well {well.name!r} lies entirely outside the domain box; check its coordinates")
        chains.extend((well.name, piece) for piece in pieces)
        counts[well.name] = {names[k]: int(len(pts)) for k, pts in found.items()}
        for k, pts in found.items():
            crossings.setdefault(k, []).append(pts)
    return WellChains(chains, {k: np.vstack(v) for k, v in crossings.items()}, counts)


def _segment_pairs(p0, p1, q0, q1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points between every segment ``p0[i] p1[i]`` and every segment ``q0[j] q1[j]``.

    Returns the points on the p segments (n, m, 3), on the q segments (n, m, 3), and their distances (n, m).
    """
    d1, d2 = p1 - p0, q1 - q0
    r = p0[:, None] - q0[None]                                   # (n, m, 3)
    a = np.einsum("ik,ik->i", d1, d1)[:, None]
    e = np.einsum("jk,jk->j", d2, d2)[None]
    b = d1 @ d2.T
    c = np.einsum("ik,ijk->ij", d1, r)
    f = np.einsum("jk,ijk->ij", d2, r)
    tiny = 1e-300
    denom = a * e - b * b
    # Parallel segments (denom ~ 0): start from s = 0; the clamps below find the closest pair either way.
    s = np.clip(np.where(denom > 1e-12 * np.maximum(a * e, tiny), (b * f - c * e) / np.maximum(denom, tiny), 0.0),
                0.0, 1.0)
    t = np.clip((b * s + f) / np.maximum(e, tiny), 0.0, 1.0)
    s = np.clip((b * t - c) / np.maximum(a, tiny), 0.0, 1.0)
    d1, d2 = d1[:, None], d2[None]
    on_p = p0[:, None] + s[..., None] * d1
    on_q = q0[None] + t[..., None] * d2
    return on_p, on_q, np.linalg.norm(on_p - on_q, axis=2)


def _with_node(line, foot: np.ndarray, segment: int, tol: float):
    """``line`` with ``foot`` (a point of its ``segment``) as a fixed node: an end of the segment within ``tol``, else new."""
    from foldmesh.plc.network import Line

    points, fixed = line.points.copy(), np.asarray(line.fixed, dtype=np.int64)
    ends = (segment, (segment + 1) % len(points))
    gaps = [float(np.linalg.norm(points[e] - foot)) for e in ends]
    if min(gaps) <= tol:
        node = ends[int(np.argmin(gaps))]
        points[node] = foot
        return Line(line.pair, points, line.closed, np.union1d(fixed, [node]).astype(np.int64))
    points = np.insert(points, segment + 1, foot, axis=0)
    fixed = np.union1d(fixed + (fixed > segment), [segment + 1]).astype(np.int64)
    return Line(line.pair, points, line.closed, fixed)


def snap_crossings(wells: WellChains, lines: list, lengths, *, snap: float, tol: float) -> tuple[WellChains, list]:
    """Route wells that pass next to an intersection line through a node of that line.

    Where a well passes within ``snap * lengths[i]`` of line ``i`` and
    crosses one of the line's two surfaces within ``lengths[i]`` of that
    place, its crossings with both surfaces there are moved to one node of
    the line: the line's nearest fixed node (a triple point, an end, a
    crossing snapped before) if one is that close, else the line's point
    nearest the well, inserted as a fixed node (and the line resampled
    between its fixed nodes).  The well's nodes move with the crossings, so
    it passes through the line there, and both surfaces receive the node
    with the line: no sliver between a crossing and the line, no well
    segment grazing it.

    Parameters
    ----------
    wells : WellChains
    lines : list of Line
        Resampled intersection lines and loops.
    lengths : sequence of float
        Node spacing of each line.
    snap : float
        Reach, as a fraction of each line's spacing (:data:`foldmesh.tol.WELL_LINE_SNAP`).
    tol : float
        Nodes closer than this are one node.

    Returns
    -------
    wells : WellChains
        Crossings and chains with the snapped nodes.
    lines : list of Line
    """
    from foldmesh.geometry.resample import resample_loop
    from foldmesh.plc.network import Line

    lines = list(lines)
    crossings = {k: v.copy() for k, v in wells.crossings.items()}
    moved: dict[tuple, np.ndarray] = {}
    for i in range(len(lines)):
        line = lines[i]
        near_surfaces = [k for k in set(line.pair) if k in crossings]
        if not near_surfaces:
            continue
        reach = snap * lengths[i]
        q = line.points if not line.closed else np.vstack([line.points, line.points[:1]])
        for _, chain in wells.chains:
            on_well, on_line, dist = _segment_pairs(chain[:-1], chain[1:], q[:-1], q[1:])
            w, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
            if dist[w, j] > reach:
                continue
            passing, foot = on_well[w, j], on_line[w, j]
            hits = [(k, c) for k in near_surfaces for c in
                    np.flatnonzero(np.linalg.norm(crossings[k] - passing, axis=1) <= lengths[i])]
            if not hits:
                continue
            fixed = line.points[line.fixed]
            gap = np.linalg.norm(fixed - foot, axis=1) if len(fixed) else np.zeros(0)
            if len(gap) and gap.min() <= reach:
                foot = fixed[int(np.argmin(gap))].copy()
            else:
                line = _with_node(line, foot, int(j), tol)
                resample = resample_loop if line.closed else resample_polyline
                nodes, kept = resample(line.points, lengths[i], fixed=line.fixed)
                line = lines[i] = Line(line.pair, nodes, line.closed, kept)
            for k, c in hits:
                moved[tuple(crossings[k][c])] = foot
                crossings[k][c] = foot
    chains = [(name, _moved_nodes(chain, moved)) for name, chain in wells.chains]
    return WellChains(chains, crossings, wells.counts), lines


def _moved_nodes(chain: np.ndarray, moved: dict) -> np.ndarray:
    """A well's node chain with its snapped crossings moved; a node moved onto its neighbour is dropped."""
    if not moved:
        return chain
    chain = chain.copy()
    for j, node in enumerate(chain):
        target = moved.get(tuple(node))
        if target is not None:
            chain[j] = target
    keep = np.concatenate([[True], np.any(np.diff(chain, axis=0) != 0, axis=1)])
    return chain[keep]
