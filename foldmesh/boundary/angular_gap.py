"""The boundary of a raw 3D cloud by the angular-gap criterion, chained into one closed loop.

No projection is made: each point's tangent plane comes from PCA of its own
neighbours (:mod:`foldmesh.geometry.neighbors`), so the method works on folds whose
limbs overlap in every plane.

1. Per point, its ``k`` nearest neighbours near the tangent plane are
   projected onto it; the largest empty angular sector between them is the
   point's *gap*.  Inside a surface the neighbours surround the point (gap
   well below 90 degrees); on a straight boundary the gap is about 180, at
   a convex corner more.  Points with a gap above ``max_gap`` are boundary
   points.
2. Boundary points form a band one or two points wide, with stray interior
   points, doubled points and short spurs.  Nearest-neighbour chaining
   breaks on those and jumps between limbs at a tight hinge.  Instead, with
   the normals oriented consistently over the surface, each boundary point
   gets a boundary direction (normal x outward), and the loop is the
   *shortest directed cycle* through a seed in the graph of boundary points
   a few spacings apart whose edges step forward along that direction and
   do not cross between limbs.  Edges cost a convex power of their length
   (many short steps: the cycle follows the band and keeps its corners),
   plus a little for stepping onto a point just inside the edge.  Forward
   steps cannot double back, so spurs and second rows are never entered and
   no point is visited twice; gaps up to the graph radius are bridged, and
   the radius grows if no cycle closes.
3. Convex corners the cycle cut are put back, doubled points dropped, and
   local zigzags removed.  The loop is accepted only if it passes near
   nearly all of the points that are surely on the boundary (gap of 150
   degrees or more): a loop that shortcut across a hinge would not.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

from foldmesh.geometry.validate import as_points
from foldmesh.errors import SurfaceError
from foldmesh.geometry.neighbors import Neighbourhood, chord_tilt, neighbourhood, orient_normals, surface_graph
from foldmesh.tol import COINCIDENT_SPACING, DOUBLED_SPACING

__all__ = ["angular_gaps", "angular_gap_loop", "GAP_NEIGHBOURS", "MAX_GAP"]

logger = logging.getLogger(__name__)

#: Neighbours whose directions make the angular gap.  Uniformly random
#: samples leave an empty 90 degree sector around an interior point with a
#: probability of about ``k (3/4)**(k-1)``: 20 % for k = 16, 0.07 % for 32.
GAP_NEIGHBOURS = 32
#: Default gap (degrees) above which a point is on the boundary.
MAX_GAP = 90.0
#: Neighbours whose chord is steeper than this (degrees, :func:`~foldmesh.geometry.neighbors.chord_tilt`) lie on another limb.
_TILT = 40.0
#: Graph radius for chaining, in sampling lengths (``sqrt(area per point)``), and its growth when the loop
#: does not close.
_RADIUS = 2.5
_GROWTH = 1.5
_ATTEMPTS = 4
#: Chaining steps cost ``(length / radius) ** STEP_POWER``: above 2, two short steps round a right-angled
#: corner cost less than the diagonal across it, so the loop keeps the corner point.
STEP_POWER = 3.0
#: Extra cost of stepping onto a point whose gap is only 90 degrees (zero from 180 degrees up).
INWARD_COST = 0.3
#: A chaining step must make at least this cosine with the boundary direction (mean of its two ends).
_FORWARD = 0.25
#: Points with a gap above this (degrees) are convex corners, kept on the loop.
CORNER_GAP = 225.0
#: Points with a gap of at least this (degrees) surely lie on the boundary ...
SURE_GAP = 150.0
#: ... and at least this share of them must lie near the loop.
MIN_COVERAGE = 0.9
#: Seeds tried before the chaining radius grows.
_SEEDS = 3


def angular_gaps(points, *, k: int = GAP_NEIGHBOURS,
                 hood: Neighbourhood | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The largest empty angular sector around every point, in its tangent plane.

    Parameters
    ----------
    points : (n, 3) float
    k : int
        Neighbours examined per point.
    hood : Neighbourhood, optional
        Of ``points`` with at least ``k`` neighbours, if computed already.

    Returns
    -------
    gaps : (n,) float
        Degrees, in [0, 360].
    outward : (n, 3) float
        Unit direction bisecting the largest gap: away from the surface at
        a boundary point.
    """
    points = as_points(points, "points", dims=(3,))
    hood = hood if hood is not None else neighbourhood(points, k=k)
    k = min(k, hood.indices.shape[1])
    idx = hood.indices[:, :k]
    offsets = points[idx] - points[:, None, :]
    length = np.linalg.norm(offsets, axis=2)
    tiny = COINCIDENT_SPACING * max(hood.spacing, 1e-300)
    units = (offsets / np.maximum(length, tiny)[..., None]).reshape(-1, 3)
    own = np.repeat(hood.normals, k, axis=0)
    tilt = chord_tilt(units, own, hood.normals[idx].reshape(-1, 3)).reshape(idx.shape)
    valid = (length > tiny) & (tilt <= np.sin(np.radians(_TILT)))
    planar = offsets @ np.swapaxes(hood.tangents, 1, 2)
    angle = np.arctan2(planar[..., 1], planar[..., 0])
    # Invalid neighbours (duplicates, other limbs) repeat a valid angle: a zero gap.
    first_valid = np.argmax(valid, axis=1)
    fill = angle[np.arange(len(points)), first_valid]
    angle = np.where(valid, angle, fill[:, None])
    angle = np.sort(angle, axis=1)
    steps = np.diff(angle, axis=1)
    wrap = 2 * np.pi - (angle[:, -1] - angle[:, 0])
    all_steps = np.column_stack([steps, wrap])
    widest = np.argmax(all_steps, axis=1)
    gap = all_steps[np.arange(len(points)), widest]
    start = angle[np.arange(len(points)), widest]
    middle = start + 0.5 * gap
    none = ~valid.any(axis=1)
    gap[none] = 2 * np.pi
    outward = np.cos(middle)[:, None] * hood.tangents[:, 0] + np.sin(middle)[:, None] * hood.tangents[:, 1]
    return np.degrees(gap), outward


def angular_gap_loop(
    points,
    *,
    max_gap: float = MAX_GAP,
    k: int = GAP_NEIGHBOURS,
    hood: Neighbourhood | None = None,
    name: str = "surface",
) -> np.ndarray:
    """The outer boundary of a surface cloud as one ordered closed loop, in 3D.

    Parameters
    ----------
    points : (n, 3) float
        The cloud; no projection is assumed.
    max_gap : float
        Degrees; points whose largest empty angular sector exceeds it are
        boundary points.
    k : int
        Neighbours examined per point.
    hood : Neighbourhood, optional
        Of ``points`` with at least ``k`` neighbours, if computed already.
    name : str
        Surface name for messages.

    Returns
    -------
    (m,) int64
        Indices into ``points`` of the loop vertices in order, the first not
        repeated at the end.  Each index occurs once.

    Raises
    ------
    SurfaceError
        Too few points, no boundary points, or boundary points that do not
        close into a loop (a gap in the boundary wider than the largest
        chaining radius).
    """
    points = as_points(points, "points", dims=(3,))
    if len(points) < 8:
        raise SurfaceError(f"surface {name!r}: the angular-gap boundary needs at least 8 points, got {len(points)}")
    if not 0 < max_gap < 360:
        raise SurfaceError(f"surface {name!r}: max_gap = {max_gap!r} must lie between 0 and 360 degrees")
    hood = hood if hood is not None else neighbourhood(points, k=k)
    gaps, outward = angular_gaps(points, k=k, hood=hood)
    flagged = np.flatnonzero(gaps > max_gap)
    if len(flagged) < 3:
        raise SurfaceError(f"surface {name!r}: only {len(flagged)} of {len(points)} points have an empty sector "
                           f"wider than {max_gap:g} degrees; the cloud has no boundary to chain (a closed surface?) "
                           'or max_gap is too large: lower it, or use boundary = "alpha"')
    # The boundary direction n x outward is consistent along the loop once
    # the normals are oriented consistently over the surface.
    normals = orient_normals(hood.normals, surface_graph(points, hood), hood)
    tangents = np.cross(normals, outward)
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1), 1e-300)[:, None]
    radius = _RADIUS * hood.sampling
    # Points that are surely on the boundary (a gap of at least 150 degrees)
    # must all lie near the loop: a loop that shortcuts across a hinge or
    # between limbs leaves a stretch of them behind.
    sure = flagged[gaps[flagged] >= SURE_GAP]
    best = 0.0
    for attempt in range(_ATTEMPTS):
        for loop in _shortest_cycles(points, normals, tangents, gaps, flagged, radius, _RADIUS * hood.sampling):
            loop = _keep_corners(points, loop, flagged[gaps[flagged] > CORNER_GAP], normals, outward, radius)
            loop = _drop_doubled(points, loop, DOUBLED_SPACING * hood.spacing)
            loop = _untangle(points, loop, normals, tangents)
            if len(loop) < 8:
                continue  # a few stray points circling: no boundary (a closed surface)
            cover = _coverage(points, loop, sure, 1.5 * hood.sampling)
            best = max(best, cover)
            if cover >= MIN_COVERAGE:
                logger.debug("angular_gap_loop %r: %d of %d points on the boundary, loop of %d (radius %.3g, "
                             "coverage %.3f)", name, len(flagged), len(points), len(loop), radius, cover)
                return loop
        radius *= _GROWTH
    if best == 0 and len(sure) < 8:
        raise SurfaceError(f"surface {name!r}: the {len(flagged)} of {len(points)} points with an empty sector wider "
                           f"than {max_gap:g} degrees are scattered and form no loop: the cloud has no boundary (a "
                           'closed surface?), or max_gap is too large: lower it, or use boundary = "alpha"')
    if best > 0:
        raise SurfaceError(
            f"surface {name!r}: the boundary points (empty sector over {max_gap:g} degrees) chain into loops that "
            f"pass near at most {100 * best:.0f} % of the clear boundary points: the loop would cut across the "
            "surface (limbs or a hinge closer than the boundary's sampling gaps); sample the surface more densely "
            'or evenly, or use boundary = "alpha"'
        )
    raise SurfaceError(
        f"surface {name!r}: the {len(flagged)} boundary points (empty sector over {max_gap:g} degrees) do not "
        f"close into one loop even when chained across gaps of {radius / _GROWTH:.4g} "
        f"({radius / _GROWTH / hood.sampling:.0f} point spacings); the boundary is broken or the cloud has a wide "
        'hole at its edge: use boundary = "alpha", or fill the gap in the data'
    )


def _coverage(points, loop, sure, distance) -> float:
    """Share of the ``sure`` boundary points within ``distance`` of the loop's vertices or edges."""
    if len(sure) == 0:
        return 1.0
    a = points[loop]
    step = max(distance / 4, 1e-300)
    b = np.roll(a, -1, axis=0)
    counts = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(int), 1)
    owner = np.repeat(np.arange(len(a)), counts)
    t = (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)) / np.repeat(counts, counts)
    dense = a[owner] + t[:, None] * (b[owner] - a[owner])
    near, _ = cKDTree(dense).query(points[sure], distance_upper_bound=distance)
    return float(np.mean(np.isfinite(near)))


def _band_graph(points, normals, tangents, flagged, radius, base):
    """Directed edges (i, j) between boundary points within ``radius`` that step forward along the boundary.

    Local indices into ``flagged``.  Cross-limb edges (chords steep to the
    bisector plane of their end normals) are left out.
    """
    sub = points[flagged]
    pairs = cKDTree(sub).query_pairs(radius, output_type="ndarray")
    if len(pairs) == 0:
        return pairs.reshape(0, 2), np.zeros(0)
    a, b = pairs[:, 0], pairs[:, 1]
    vec = sub[b] - sub[a]
    length = np.linalg.norm(vec, axis=1)
    unit = vec / np.maximum(length, 1e-300)[:, None]
    n = normals[flagged]
    t = tangents[flagged]
    # Chords steep to the bisector plane of their end normals cross between
    # limbs; chords longer than the first radius (bridging a gap) must lie
    # flatter still.  No normal agreement test: at a tight hinge it would cut
    # the band.
    allowed = np.sin(np.radians(_TILT)) * np.minimum(1.0, base / np.maximum(length, 1e-300))
    ok = chord_tilt(unit, n[a], n[b]) <= allowed
    ahead_a, ahead_b = np.einsum("md,md->m", unit, t[a]), np.einsum("md,md->m", unit, t[b])
    # The mean of both ends: one end may sit where the frame is poor (a
    # boundary corner of a tight hinge) without breaking the chain.
    ahead = 0.5 * (ahead_a + ahead_b)
    forward = ok & (ahead >= _FORWARD)
    backward = ok & (ahead <= -_FORWARD)
    edges = np.vstack([pairs[forward], pairs[backward][:, ::-1]])
    return edges, np.concatenate([length[forward], length[backward]])


def _shortest_cycles(points, normals, tangents, gaps, flagged, radius, base):
    """Shortest directed cycles through up to :data:`_SEEDS` seeds of the main band (a generator)."""
    edges, length = _band_graph(points, normals, tangents, flagged, radius, base)
    m = len(flagged)
    if len(edges) < 3:
        return
    # The outer boundary is the largest band; stray boundary points and
    # holes form other components.
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(m, m))
    _, labels = connected_components(graph, directed=False)
    main = int(np.argmax(np.bincount(labels)))
    # Seeds: on a straight stretch of that band (gap near 180 degrees), with
    # band neighbours both ahead and behind (a stray point has few).
    candidates = np.flatnonzero(labels == main)
    ahead = np.bincount(edges[:, 0], minlength=m)[candidates]
    behind = np.bincount(edges[:, 1], minlength=m)[candidates]
    straight = np.abs(gaps[flagged[candidates]] - 180.0)
    score = np.where((ahead > 0) & (behind > 0), np.minimum(ahead, behind), 0) - straight / 30.0
    for seed in candidates[np.argsort(-score, kind="stable")[:_SEEDS]]:
        loop = _cycle_through(edges, length, gaps, flagged, radius, int(seed))
        if loop is not None:
            yield loop


def _cycle_through(edges, length, gaps, flagged, radius, seed: int) -> np.ndarray | None:
    """The shortest directed cycle through ``seed``, as indices into the points; None if there is none."""
    m = len(flagged)
    into = np.flatnonzero(edges[:, 1] == seed)
    if len(into) == 0:
        return None
    # Convex costs favour short steps along the band; stepping onto a point
    # with a narrow gap (a point just inside the edge) costs extra, so the
    # loop keeps to the outermost points; the floor keeps doubled points
    # (zero length) as edges.
    inward = np.clip((180.0 - gaps[flagged]) / 90.0, 0.0, 1.0)
    weight = (length / radius) ** STEP_POWER + INWARD_COST * inward[edges[:, 1]] + 1e-12
    # Edges into the seed close the cycle; without them Dijkstra finds the path round.
    keep = edges[:, 1] != seed
    matrix = coo_matrix((weight[keep], (edges[keep, 0], edges[keep, 1])), shape=(m, m)).tocsr()
    dist, pred = dijkstra(matrix, directed=True, indices=seed, return_predecessors=True)
    total = dist[edges[into, 0]] + weight[into]
    if not np.isfinite(total).any():
        return None
    node = int(edges[into[np.argmin(total)], 0])
    path = [node]
    while node != seed:  # a walk along the loop: O(loop length), not over all points
        node = int(pred[node])
        if node < 0:
            return None
        path.append(node)
    if len(path) < 3:
        return None
    return flagged[np.array(path[::-1], dtype=np.int64)]


def _keep_corners(points, loop, corners, normals, outward, radius) -> np.ndarray:
    """Insert convex-corner points that the cycle cut off into the loop, by cheapest insertion.

    The cheapest cycle may step across a sparsely sampled corner instead of
    through it.  A corner point within ``radius`` of the loop goes back in on
    one of the two segments at its nearest loop vertex -- the one that
    lengthens the loop least -- when it lies outside that segment (along the
    corner's outward direction) and flat to both its ends (not on another
    limb).
    """
    corners = corners[~np.isin(corners, loop)]
    if len(corners) == 0:
        return loop
    a = points[loop]
    b = np.roll(a, -1, axis=0)
    c = points[corners]
    dist, nearest = cKDTree(a).query(c)
    best = np.full(len(corners), np.inf)
    best_seg = np.zeros(len(corners), dtype=np.int64)
    for seg in (nearest - 1) % len(loop), nearest:  # the two segments at the nearest vertex
        d = b[seg] - a[seg]
        t = np.clip(np.einsum("md,md->m", c - a[seg], d) / np.maximum(np.einsum("md,md->m", d, d), 1e-300), 0, 1)
        outside = np.einsum("md,md->m", c - (a[seg] + t[:, None] * d), outward[corners]) > 0
        flat = np.ones(len(corners), dtype=bool)
        for end in (loop[seg], loop[(seg + 1) % len(loop)]):
            chord = c - points[end]
            chord /= np.maximum(np.linalg.norm(chord, axis=1), 1e-300)[:, None]
            flat &= chord_tilt(chord, normals[corners], normals[end]) <= np.sin(np.radians(_TILT))
        added = np.linalg.norm(c - a[seg], axis=1) + np.linalg.norm(c - b[seg], axis=1) - np.linalg.norm(d, axis=1)
        better = outside & flat & (added < best)
        best[better], best_seg[better] = added[better], seg[better]
    ok = np.isfinite(best) & (dist <= radius)
    if not ok.any():
        return loop
    # Several corners on one segment go in by their distance from its start.
    along = np.linalg.norm(c[ok] - a[best_seg[ok]], axis=1)
    position = np.concatenate([np.arange(len(loop), dtype=float),
                               best_seg[ok] + 0.5 + 0.49 * along / (along.max() + 1e-300)])
    return np.concatenate([loop, corners[ok]])[np.argsort(position, kind="stable")]


def _backward(points, chain, tangents) -> float:
    """How much a chain of point indices steps against the boundary direction (sum over its steps)."""
    step = points[chain[1:]] - points[chain[:-1]]
    step /= np.maximum(np.linalg.norm(step, axis=1), 1e-300)[:, None]
    ahead = 0.5 * (np.einsum("md,md->m", step, tangents[chain[:-1]]) + np.einsum("md,md->m", step, tangents[chain[1:]]))
    return float(np.sum(np.maximum(-ahead, 0.0)))


def _untangle(points, loop, normals, tangents, *, window: int = 4, passes: int = 8) -> np.ndarray:
    """Remove local zigzags: 2-opt on segment pairs up to ``window`` apart that cross in the local tangent plane.

    At a sparsely sampled corner the cycle may step back and forth between
    two near-corner points; reversing the piece between two crossing
    segments straightens it.  On a tight hinge the tangent plane is a poor
    chart, so a reversal is kept only if the piece then steps less against
    the boundary direction.
    """
    loop = loop.copy()
    m = len(loop)
    if m < 6:
        return loop
    for _ in range(passes):
        changed = False
        for k in range(2, min(window, m - 3) + 1):
            i = np.arange(m)
            a, b = points[loop[i]], points[loop[(i + 1) % m]]
            c, d = points[loop[(i + k) % m]], points[loop[(i + k + 1) % m]]
            # In the tangent plane at b: two in-plane axes from its normal.
            n = normals[loop[(i + 1) % m]]
            e1 = np.cross(n, np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]))
            e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
            e2 = np.cross(n, e1)

            def flat(x):
                return np.column_stack([np.einsum("md,md->m", x - b, e1), np.einsum("md,md->m", x - b, e2)])

            pa, pb, pc, pd = flat(a), flat(b), flat(c), flat(d)

            def side(p, q, r):
                return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

            cross = (side(pa, pb, pc) * side(pa, pb, pd) < 0) & (side(pc, pd, pa) * side(pc, pd, pb) < 0)
            hits = np.flatnonzero(cross)
            taken = np.zeros(m, dtype=bool)
            for h in hits:  # a handful per loop: the fixes are local and must not overlap
                span = (h + 1 + np.arange(k)) % m
                if taken[span].any():
                    continue
                chain = loop[(h + np.arange(k + 2)) % m]
                flipped = np.concatenate([chain[:1], chain[1:-1][::-1], chain[-1:]])
                if _backward(points, flipped, tangents) >= _backward(points, chain, tangents):
                    continue
                loop[span] = loop[span[::-1]]
                taken[span] = True
                changed = True
        if not changed:
            break
    return loop


def _drop_doubled(points: np.ndarray, loop: np.ndarray, min_step: float) -> np.ndarray:
    """Remove loop vertices closer than ``min_step`` to the previously kept vertex (doubled points)."""
    p = points[loop]
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    keep = np.ones(len(loop), dtype=bool)
    keep[1:] = step > min_step
    # A run of near-coincident points keeps only its first; a greedy pass
    # would be exact, but runs are one or two points long.
    loop = loop[keep]
    if len(loop) > 3 and np.linalg.norm(points[loop[-1]] - points[loop[0]]) <= min_step:
        loop = loop[:-1]
    return loop
