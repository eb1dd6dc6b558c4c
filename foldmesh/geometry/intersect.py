"""Intersection segments of triangle meshes, and their chaining into polylines.

The kernel runs in three steps, all on plain arrays:

1. *Broad phase*: a sparse uniform grid (cells in a hash table) over the
   axis-aligned boxes of the second mesh, inflated by ``tol``, yields
   candidate face pairs.  Each pair is reported in exactly one grid cell, the
   one holding the lower corner of the boxes' overlap, so no deduplication
   pass is needed.  The first mesh is processed in chunks of ``_CHUNK`` faces
   and each chunk's candidates are tested at once, which bounds memory.
2. *Narrow phase*: each candidate pair is tested in the style of Möller (1997):
   each triangle is clipped by the plane of the other, giving two segments on
   the planes' common line, and the overlap of these segments along that line
   is the intersection segment.  Signed distances within ``tol`` of a plane are
   snapped to zero, and pairs whose distances are all within ``tol`` are
   coplanar and skipped.
3. *Chaining*: endpoints within ``tol`` are welded, zero-length and duplicate
   segments dropped, and the segment graph is split into polylines at nodes of
   degree other than two.

Coordinates are shifted to the centre of the inputs' common bounding box
before any arithmetic, so that models at UTM coordinates keep the precision of
a model at the origin; results are returned in the original coordinates.
"""

from __future__ import annotations

import logging

import numpy as np
from foldmesh.geometry.jit import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from foldmesh.errors import InputError

__all__ = ["intersect_meshes", "chain_segments", "self_intersections"]

logger = logging.getLogger(__name__)

#: Faces of the first mesh handled per broad-phase batch (bounds candidate memory).
_CHUNK = 1 << 16
#: Mean number of grid cells per face above which the grid cell size is doubled.
_CELLS_PER_FACE = 8
#: Faces sampled to estimate the typical face size.
_SIZE_SAMPLE = 4096
#: Maximum number of grid cells along one axis, so that cell keys fit an int64.
_MAX_DIM = 1 << 20

# Narrow-phase outcomes of one triangle pair.
_NONE, _SEGMENT, _COPLANAR = 0, 1, 2


# --------------------------------------------------------------------------- public API


def intersect_meshes(vertices_a, faces_a, vertices_b, faces_b, *, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Intersection segments of two triangle meshes.

    Parameters
    ----------
    vertices_a, vertices_b : (n, 3) float
        Vertex coordinates of each mesh.
    faces_a, faces_b : (m, 3) int
        Vertex indices of each triangle.
    tol : float
        Absolute length (derive it from the model size, for instance
        ``Tolerance.intersect_distance``).  Boxes are inflated by it, vertices
        closer than it to the other triangle's plane count as lying on it, and
        segments not longer than it are dropped.

    Returns
    -------
    segments : (k, 2, 3) float64
        One segment per intersecting face pair, in the input coordinates.
    pairs : (k, 2) int64
        ``(face index in a, face index in b)`` of each segment, sorted.

    Notes
    -----
    Coplanar pairs -- every vertex of one triangle within ``tol`` of the
    other's plane -- are skipped: their overlap is an area, not a segment.
    Degenerate triangles (a height not above ``tol``) never intersect.  Where
    the intersection runs along an edge shared by two faces, both faces report
    it; :func:`chain_segments` removes such duplicates.  Faces sharing an edge
    compute bit-identical crossing points on it, so the segments of
    neighbouring pairs share their endpoints.  For nearly parallel faces at an
    angle θ, an endpoint at a vertex snapped onto the other plane may lie up
    to about ``tol / sin θ`` off the other face.
    """
    tol = _check_tol(tol)
    vertices_a, faces_a = _check_mesh(vertices_a, faces_a, "a")
    vertices_b, faces_b = _check_mesh(vertices_b, faces_b, "b")
    origin = _common_centre(vertices_a, vertices_b)
    tris_a = _triangles(vertices_a, faces_a, origin)
    tris_b = _triangles(vertices_b, faces_b, origin)
    segments, pairs = [], []
    for chunk in _candidate_chunks(tris_a, tris_b, tol, upper=False):
        status, chunk_segments = _narrow_phase(tris_a, tris_b, chunk, tol)
        hit = status == _SEGMENT
        segments.append(chunk_segments[hit])
        pairs.append(chunk[hit])
    segments = np.concatenate(segments) + origin if segments else np.empty((0, 2, 3))
    pairs = np.concatenate(pairs) if pairs else np.empty((0, 2), dtype=np.int64)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    logger.debug("%d intersection segments between %d and %d faces", len(pairs), len(faces_a), len(faces_b))
    return segments[order], pairs[order]


def self_intersections(vertices, faces, *, tol: float) -> np.ndarray:
    """Faces of one mesh that intersect although they share no vertex index.

    Parameters
    ----------
    vertices : (n, 3) float
        Vertex coordinates.
    faces : (m, 3) int
        Vertex indices of each triangle.
    tol : float
        Absolute length, as in :func:`intersect_meshes`.

    Returns
    -------
    pairs : (k, 2) int64
        Face index pairs ``(i, j)`` with ``i < j``, sorted.

    Notes
    -----
    A pair counts when its intersection segment is longer than ``tol``, or,
    for coplanar faces, when they overlap by more than ``tol`` across every
    separating direction.  Faces that merely touch are not reported.  Faces
    meeting along a common edge whose vertices are duplicated rather than
    shared do intersect by this definition: weld the vertices first.
    """
    tol = _check_tol(tol)
    vertices, faces = _check_mesh(vertices, faces, "mesh")
    tris = _triangles(vertices, faces, _common_centre(vertices))
    found = []
    for chunk in _candidate_chunks(tris, tris, tol, upper=True):
        chunk = chunk[~_share_vertex(faces, chunk)]
        status, _ = _narrow_phase(tris, tris, chunk, tol)
        coplanar = np.flatnonzero(status == _COPLANAR)
        overlap = _coplanar_overlaps(tris, chunk[coplanar], tol)
        found.append(chunk[status == _SEGMENT])
        found.append(chunk[coplanar[overlap]])
    pairs = np.concatenate(found) if found else np.empty((0, 2), dtype=np.int64)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def chain_segments(segments, *, tol: float) -> list[tuple[np.ndarray, bool]]:
    """Chain segments into polylines.

    Parameters
    ----------
    segments : (k, 2, 3) float
        Segments, for instance from :func:`intersect_meshes`, in any order and
        orientation.
    tol : float
        Absolute length: endpoints closer than it are one node.

    Returns
    -------
    list of (points, closed)
        ``points`` is ``(p, 3)`` float64; a closed loop does not repeat its
        first point.  Polylines end at nodes of degree other than two, so at a
        branch point every branch is its own polyline and all of them hold the
        node's exact coordinates.  A loop that starts and ends at a branch
        point is open, with equal first and last points.

    Notes
    -----
    A welded node takes the lexicographically smallest of its endpoints, and
    zero-length and duplicate segments are removed.  The result depends only
    on the set of segments: open polylines run from their lexicographically
    smaller end, loops start at their smallest point, and the list is sorted
    by first, then second point.
    """
    tol = _check_tol(tol)
    segments = np.asarray(segments, dtype=np.float64)
    if segments.ndim != 3 or segments.shape[1:] != (2, 3) or not np.isfinite(segments).all():
        raise InputError(
            f"segments must be a finite float array of shape (k, 2, 3), got shape {segments.shape}; "
            "pass the segments returned by intersect_meshes"
        )
    nodes, edges = _weld(segments.reshape(-1, 3), tol)
    edges = _unique_edges(edges)
    if not len(edges):
        return []
    flat, offsets, closed = _walk(edges, len(nodes))
    starts, ends = offsets[:-1], offsets[1:]
    order = np.lexsort((flat[starts + 1], flat[starts]))
    return [(nodes[flat[starts[i] : ends[i]]], bool(closed[i])) for i in order]


# --------------------------------------------------------------------------- validation


def _check_tol(tol) -> float:
    try:
        value = float(tol)
    except (TypeError, ValueError) as error:
        raise InputError(f"tol must be a positive finite length, got {tol!r}") from error
    if not (np.isfinite(value) and value > 0):
        raise InputError(
            f"tol must be a positive finite length, got {tol!r}; derive it from the model size, "
            "e.g. Tolerance.from_points(points).intersect_distance"
        )
    return value


def _check_mesh(vertices, faces, name: str) -> tuple[np.ndarray, np.ndarray]:
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise InputError(f"vertices of mesh {name} must have shape (n, 3), got {vertices.shape}")
    if not np.isfinite(vertices).all():
        raise InputError(f"vertices of mesh {name} contain NaN or infinite coordinates; remove or repair them")
    if faces.ndim != 2 or faces.shape[1] != 3 or not (faces.size == 0 or np.issubdtype(faces.dtype, np.integer)):
        raise InputError(
            f"faces of mesh {name} must be an integer array of shape (m, 3), got {faces.dtype} {faces.shape}"
        )
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise InputError(
            f"faces of mesh {name} index vertices {faces.min()}..{faces.max()}, "
            f"but there are {len(vertices)} vertices; faces must index rows of vertices"
        )
    return vertices, faces.astype(np.int64, copy=False)


# --------------------------------------------------------------------------- geometry helpers


def _common_centre(*vertex_arrays: np.ndarray) -> np.ndarray:
    """Centre of the common bounding box of (n, 3) arrays, shape (3,); the origin of all arithmetic."""
    points = [v for v in vertex_arrays if len(v)]
    if not points:
        return np.zeros(3)
    lower = np.min([p.min(axis=0) for p in points], axis=0)
    upper = np.max([p.max(axis=0) for p in points], axis=0)
    return 0.5 * (lower + upper)


def _triangles(vertices: np.ndarray, faces: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Corner coordinates relative to ``origin``, shape (m, 3, 3)."""
    return np.ascontiguousarray((vertices - origin)[faces])


def _share_vertex(faces: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Whether the two faces of each pair (k, 2) share a vertex index, shape (k,)."""
    first, second = faces[pairs[:, 0]], faces[pairs[:, 1]]
    return (first[:, :, None] == second[:, None, :]).any(axis=(1, 2))


# --------------------------------------------------------------------------- broad phase


def _candidate_chunks(tris_a: np.ndarray, tris_b: np.ndarray, tol: float, *, upper: bool):
    """Yield candidate pairs (c, 2) int64 whose inflated boxes overlap, chunk by chunk.

    With ``upper``, ``tris_a`` and ``tris_b`` are one mesh and only pairs
    ``a < b`` are produced.
    """
    if not len(tris_a) or not len(tris_b):
        return
    lo_a, hi_a = _boxes(tris_a, tol)
    lo_b, hi_b = (lo_a, hi_a) if upper else _boxes(tris_b, tol)
    corner, size, dims, cell_lo_b, keys, starts, ids = _build_grid(lo_b, hi_b)
    # clipped before the cast, as faces far outside the grid would overflow int64
    cell_lo_a, cell_hi_a = (np.floor(np.clip((x - corner) / size, -1, dims)).astype(np.int64) for x in (lo_a, hi_a))
    boxes = (lo_a, hi_a, cell_lo_a, cell_hi_a, lo_b, hi_b, cell_lo_b)
    grid = (dims, keys, _hash_table(keys), starts, ids)
    for first in range(0, len(tris_a), _CHUNK):
        yield _scan_candidates(first, min(first + _CHUNK, len(tris_a)), *boxes, *grid, upper)


@njit
def _boxes(tris, tol):
    """Lower and upper corners (m, 3) of the triangles' boxes inflated by tol."""
    lo = np.empty((len(tris), 3))
    hi = np.empty((len(tris), 3))
    for f in range(len(tris)):
        for k in range(3):
            lo[f, k] = min(tris[f, 0, k], tris[f, 1, k], tris[f, 2, k]) - tol
            hi[f, k] = max(tris[f, 0, k], tris[f, 1, k], tris[f, 2, k]) + tol
    return lo, hi


def _build_grid(lo: np.ndarray, hi: np.ndarray):
    """Sparse uniform grid over boxes (m, 3): cell keys sorted, with their faces.

    The cell size starts at the median box size and doubles until the faces
    occupy on average at most ``_CELLS_PER_FACE`` cells, which keeps a few
    huge faces from flooding the grid.
    """
    corner = lo.min(axis=0)
    extent = float((hi.max(axis=0) - corner).max())
    sample = slice(None, None, max(1, len(lo) // _SIZE_SAMPLE))
    size = max(float(np.median((hi[sample] - lo[sample]).max(axis=1))), extent / (_MAX_DIM - 1))
    while True:
        cell_lo = np.floor((lo - corner) / size).astype(np.int64)
        cell_hi = np.floor((hi - corner) / size).astype(np.int64)
        counts = np.prod(cell_hi - cell_lo + 1, axis=1)
        if counts.sum() <= _CELLS_PER_FACE * len(lo):
            break
        size *= 2.0
    dims = cell_hi.max(axis=0) + 1
    keys, ids = _fill_cells(cell_lo, cell_hi, dims, counts.sum())
    order = np.argsort(keys)
    keys, ids = keys[order], ids[order]
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    return corner, size, dims, cell_lo, keys[starts], np.append(starts, len(keys)), ids


@njit
def _fill_cells(cell_lo, cell_hi, dims, total):
    """Cell key and face id of each of the ``total`` (cell, face) incidences."""
    keys = np.empty(total, dtype=np.int64)
    ids = np.empty(total, dtype=np.int64)
    pos = 0
    for f in range(len(cell_lo)):
        for iz in range(cell_lo[f, 2], cell_hi[f, 2] + 1):
            for iy in range(cell_lo[f, 1], cell_hi[f, 1] + 1):
                for ix in range(cell_lo[f, 0], cell_hi[f, 0] + 1):
                    keys[pos] = ix + dims[0] * (iy + dims[1] * iz)
                    ids[pos] = f
                    pos += 1
    return keys, ids


@njit
def _boxes_overlap(lo_a, hi_a, a, lo_b, hi_b, b):
    for k in range(3):
        if lo_a[a, k] > hi_b[b, k] or lo_b[b, k] > hi_a[a, k]:
            return False
    return True


@njit
def _hash(key):
    key = (key ^ (key >> 31)) * 0x7FB5D329728EA185  # wraps around, as intended
    return key ^ (key >> 27)


@njit
def _hash_table(keys):
    """Open-addressing table (power-of-two length) of the indices of the unique ``keys``."""
    size = 2
    while size < 2 * len(keys):
        size *= 2
    table = np.full(size, -1, dtype=np.int64)
    for j in range(len(keys)):
        slot = _hash(keys[j]) & (size - 1)
        while table[slot] != -1:
            slot = (slot + 1) & (size - 1)
        table[slot] = j
    return table


@njit
def _lookup(table, keys, key):
    """Index of ``key`` in ``keys``, or -1."""
    slot = _hash(key) & (len(table) - 1)
    while table[slot] != -1 and keys[table[slot]] != key:
        slot = (slot + 1) & (len(table) - 1)
    return table[slot]


@njit
def _scan_candidates(
    first, last, lo_a, hi_a, cell_lo_a, cell_hi_a, lo_b, hi_b, cell_lo_b, dims, keys, table, starts, ids, upper
):
    """Candidate pairs (c, 2) of faces ``first <= a < last``.

    A pair is reported only in the cell of its overlap's lower corner, which
    lies in both faces' cell ranges, so every pair is found exactly once.
    """
    out = np.empty((4 * (last - first) + 16, 2), dtype=np.int64)
    pos = 0
    for a in range(first, last):
        x0, y0, z0 = max(cell_lo_a[a, 0], 0), max(cell_lo_a[a, 1], 0), max(cell_lo_a[a, 2], 0)
        x1, y1 = min(cell_hi_a[a, 0], dims[0] - 1), min(cell_hi_a[a, 1], dims[1] - 1)
        z1 = min(cell_hi_a[a, 2], dims[2] - 1)
        for iz in range(z0, z1 + 1):
            for iy in range(y0, y1 + 1):
                for ix in range(x0, x1 + 1):
                    j = _lookup(table, keys, ix + dims[0] * (iy + dims[1] * iz))
                    if j < 0:
                        continue
                    for e in range(starts[j], starts[j + 1]):
                        b = ids[e]
                        if (upper and b <= a) or not _boxes_overlap(lo_a, hi_a, a, lo_b, hi_b, b):
                            continue
                        if (
                            max(x0, cell_lo_b[b, 0]) != ix
                            or max(y0, cell_lo_b[b, 1]) != iy
                            or max(z0, cell_lo_b[b, 2]) != iz
                        ):
                            continue
                        if pos == len(out):
                            out = np.concatenate((out, np.empty_like(out)))
                        out[pos, 0] = a
                        out[pos, 1] = b
                        pos += 1
    return out[:pos]


# --------------------------------------------------------------------------- narrow phase


@njit
def _narrow_phase(tris_a, tris_b, pairs, tol):
    """Outcome (k,) int8 and segment (k, 2, 3) of each candidate pair."""
    status = np.zeros(len(pairs), dtype=np.int8)
    segments = np.zeros((len(pairs), 2, 3))
    for i in range(len(pairs)):
        a, b = pairs[i, 0], pairs[i, 1]
        t1 = (_corner(tris_a, a, 0), _corner(tris_a, a, 1), _corner(tris_a, a, 2))
        t2 = (_corner(tris_b, b, 0), _corner(tris_b, b, 1), _corner(tris_b, b, 2))
        status[i], start, end = _triangle_pair(t1, t2, tol)
        for k in range(3):
            segments[i, 0, k] = start[k]
            segments[i, 1, k] = end[k]
    return status, segments


@njit
def _corner(tris, f, k):
    return (tris[f, k, 0], tris[f, k, 1], tris[f, k, 2])


@njit
def _sub(p, q):
    return (p[0] - q[0], p[1] - q[1], p[2] - q[2])


@njit
def _dot(p, q):
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]


@njit
def _cross(p, q):
    return (p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])


@njit
def _scale(p, s):
    return (p[0] * s, p[1] * s, p[2] * s)


@njit
def _unit_normal(t, tol):
    """Unit normal of triangle t, or zeros when its smallest height is not above tol."""
    normal = _cross(_sub(t[1], t[0]), _sub(t[2], t[0]))
    twice_area = np.sqrt(_dot(normal, normal))
    longest = 0.0
    for i in range(3):
        edge = _sub(t[(i + 1) % 3], t[i])
        longest = max(longest, np.sqrt(_dot(edge, edge)))
    if twice_area <= tol * longest:
        return (0.0, 0.0, 0.0)
    return _scale(normal, 1.0 / twice_area)


@njit
def _plane_distances(normal, origin, t, tol):
    """Signed distances of t's corners to the plane (normal, origin), snapped to zero within tol."""
    return (
        _snap(_dot(normal, _sub(t[0], origin)), tol),
        _snap(_dot(normal, _sub(t[1], origin)), tol),
        _snap(_dot(normal, _sub(t[2], origin)), tol),
    )


@njit
def _snap(distance, tol):
    return 0.0 if abs(distance) <= tol else distance


@njit
def _clip_by_plane(t, d):
    """The points where triangle t meets a plane, from its corners' snapped signed distances d.

    Returns two points and their count (at most two, as the triangle is not
    on the plane).  An edge crossing is symmetric in the edge's corners, so
    the two faces sharing an edge compute bit-identical crossing points.
    """
    p = q = t[0]
    count = 0
    for i in range(3):
        if d[i] == 0.0:
            p, q = (t[i], q) if count == 0 else (p, t[i])
            count += 1
    for i in range(3):
        j = (i + 1) % 3
        if d[i] * d[j] < 0.0:
            x = _scale(_sub(_scale(t[i], d[j]), _scale(t[j], d[i])), 1.0 / (d[j] - d[i]))
            p, q = (x, q) if count == 0 else (p, x)
            count += 1
    return p, q, count


@njit
def _straddles(d):
    """Whether corners with snapped distances d touch the plane; False when all lie on it."""
    if d[0] == 0.0 and d[1] == 0.0 and d[2] == 0.0:
        return False
    return min(d[0], d[1], d[2]) <= 0.0 <= max(d[0], d[1], d[2])


@njit
def _triangle_pair(t1, t2, tol):
    """Outcome code and intersection segment (start, end) of triangles t1 and t2."""
    origin = (0.0, 0.0, 0.0)
    n1, n2 = _unit_normal(t1, tol), _unit_normal(t2, tol)
    if n1 == origin or n2 == origin:
        return _NONE, origin, origin
    d1 = _plane_distances(n2, t2[0], t1, tol)
    d2 = _plane_distances(n1, t1[0], t2, tol)
    if d1 == origin or d2 == origin:
        return _COPLANAR, origin, origin
    if not _straddles(d1) or not _straddles(d2):
        return _NONE, origin, origin
    direction = _cross(n1, n2)
    norm = np.sqrt(_dot(direction, direction))
    if norm == 0.0:
        return _NONE, origin, origin
    direction = _scale(direction, 1.0 / norm)
    p1, q1, k1 = _clip_by_plane(t1, d1)
    p2, q2, k2 = _clip_by_plane(t2, d2)
    p1, q1, s1, e1 = _along(p1, q1, k1, direction)
    p2, q2, s2, e2 = _along(p2, q2, k2, direction)
    if min(e1, e2) - max(s1, s2) <= tol:
        return _NONE, origin, origin
    return _SEGMENT, (p1 if s1 >= s2 else p2), (q1 if e1 <= e2 else q2)


@njit
def _along(p, q, count, direction):
    """The ``count`` (1 or 2) points ordered along direction, with their coordinates on it."""
    if count == 1:
        q = p
    s, e = _dot(direction, p), _dot(direction, q)
    return (p, q, s, e) if s <= e else (q, p, e, s)


@njit
def _coplanar_overlap(t1, t2, tol):
    """Whether coplanar triangles overlap by more than tol along every separating axis."""
    normal = np.cross(t2[1] - t2[0], t2[2] - t2[0])
    drop = np.argmax(np.abs(normal))
    u, v = (1, 2) if drop == 0 else ((0, 2) if drop == 1 else (0, 1))
    p = np.empty((2, 3, 2))
    for k in range(3):
        p[0, k, 0], p[0, k, 1] = t1[k, u], t1[k, v]
        p[1, k, 0], p[1, k, 1] = t2[k, u], t2[k, v]
    for side in range(2):
        for i in range(3):
            edge = p[side, (i + 1) % 3] - p[side, i]
            length = np.sqrt(edge @ edge)
            if length == 0.0:
                continue
            axis = np.array([-edge[1], edge[0]]) / length
            proj1, proj2 = p[0] @ axis, p[1] @ axis
            if min(proj1.max(), proj2.max()) - max(proj1.min(), proj2.min()) <= tol:
                return False
    return True


@njit
def _coplanar_overlaps_kernel(tris, pairs, tol):
    overlap = np.zeros(len(pairs), dtype=np.bool_)
    for i in range(len(pairs)):
        overlap[i] = _coplanar_overlap(tris[pairs[i, 0]], tris[pairs[i, 1]], tol)
    return overlap


def _coplanar_overlaps(tris: np.ndarray, pairs: np.ndarray, tol: float) -> np.ndarray:
    """Whether the coplanar face pairs (k, 2) overlap in more than a touch, shape (k,)."""
    if not len(pairs):
        return np.zeros(0, dtype=bool)
    return _coplanar_overlaps_kernel(tris, pairs, tol)


# --------------------------------------------------------------------------- chaining


def _weld(points: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge points (2k, 3) closer than tol; return nodes (n, 3) sorted lexicographically and edges (k, 2)."""
    if not len(points):
        return np.empty((0, 3)), np.empty((0, 2), dtype=np.int64)
    close = cKDTree(points).query_pairs(r=tol, output_type="ndarray")
    graph = coo_matrix((np.ones(len(close)), (close[:, 0], close[:, 1])), shape=(len(points),) * 2)
    _, labels = connected_components(graph, directed=False)
    # the lexicographically smallest member represents its cluster, whatever the input order
    lexical = np.lexsort(points.T[::-1])
    _, first = np.unique(labels[lexical], return_index=True)
    nodes = points[lexical[first]]
    rank = np.empty(len(nodes), dtype=np.int64)
    node_order = np.lexsort(nodes.T[::-1])
    rank[node_order] = np.arange(len(nodes))
    return nodes[node_order], rank[labels].reshape(-1, 2)


def _unique_edges(edges: np.ndarray) -> np.ndarray:
    """Edges (k, 2) without zero-length or repeated ones, each row sorted, rows sorted."""
    edges = np.sort(edges[edges[:, 0] != edges[:, 1]], axis=1)
    return np.unique(edges, axis=0) if len(edges) else edges


@njit
def _walk(edges, n_nodes):
    """Split the graph of sorted unique edges (m, 2) into polylines.

    Returns the node ids of all polylines back to back, their offsets
    (p + 1,) and whether each is closed (p,).
    """
    degree = np.zeros(n_nodes, dtype=np.int64)
    for e in range(len(edges)):
        degree[edges[e, 0]] += 1
        degree[edges[e, 1]] += 1
    adj_start = np.zeros(n_nodes + 1, dtype=np.int64)
    adj_start[1:] = np.cumsum(degree)
    fill = adj_start[:-1].copy()
    adjacent = np.empty(2 * len(edges), dtype=np.int64)
    for e in range(len(edges)):
        for node in (edges[e, 0], edges[e, 1]):
            adjacent[fill[node]] = e
            fill[node] += 1
    visited = np.zeros(len(edges), dtype=np.bool_)
    flat = np.empty(2 * len(edges), dtype=np.int64)
    offsets = np.zeros(len(edges) + 1, dtype=np.int64)
    closed = np.zeros(len(edges), dtype=np.bool_)
    count = 0
    for node in range(n_nodes):  # open polylines, from their ends and branch points
        if degree[node] == 2:
            continue
        for k in range(adj_start[node], adj_start[node + 1]):
            if not visited[adjacent[k]]:
                end = _trace(node, adjacent[k], edges, degree, adj_start, adjacent, visited, flat, offsets[count])
                _orient(flat, offsets[count], end)
                offsets[count + 1] = end
                count += 1
    for e in range(len(edges)):  # what is left are loops through degree-2 nodes only
        if not visited[e]:
            end = _trace(edges[e, 0], e, edges, degree, adj_start, adjacent, visited, flat, offsets[count])
            offsets[count + 1] = end - 1  # do not repeat the first node
            closed[count] = True
            count += 1
    return flat[: offsets[count]], offsets[: count + 1], closed[:count]


@njit
def _trace(start, edge, edges, degree, adj_start, adjacent, visited, flat, pos):
    """Walk from node ``start`` along ``edge`` up to a node of degree != 2 or back to ``start``."""
    flat[pos] = start
    pos += 1
    current = start
    while True:
        visited[edge] = True
        current = edges[edge, 1] if edges[edge, 0] == current else edges[edge, 0]
        flat[pos] = current
        pos += 1
        if degree[current] != 2 or current == start:
            return pos
        k = adj_start[current]
        edge = adjacent[k] if adjacent[k] != edge else adjacent[k + 1]


@njit
def _orient(flat, start, end):
    """Reverse flat[start:end] in place unless it already runs from its smaller end."""
    first, last = start, end - 1
    while first < last and flat[first] == flat[last]:
        first += 1
        last -= 1
    if first < last and flat[first] > flat[last]:
        flat[start:end] = flat[start:end][::-1].copy()
