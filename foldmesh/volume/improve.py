"""Local repair of the tetrahedra that miss a quality bound: flips, smoothing, collapse and vertex insertion.

MMG removes the slivers TetGen leaves next to preserved facets, but measures
quality its own way: it leaves caps (a free vertex close to a face, radius-edge
ratio up to ~7) that a radius-edge bound forbids.  This pass works on the
tetrahedra whose score ``min(min dihedral / bound, radius-edge bound / ratio)``
is below 1, and only moves, removes or adds free vertices (not on a marked
surface, not a PLC vertex, not a well node), so no surface triangle, interface
or well edge changes:

* smoothing: a free vertex moves towards the centroid of its neighbours, or
  towards the apex that would make its worst tetrahedron regular;
* collapse: the vertex is merged into one of its neighbours (the tetrahedra
  holding both vanish, the others take the neighbour in its place);
* flips: two tetrahedra on a face become three around a new edge (2-3), or
  the 3 to :data:`_MAX_RING` tetrahedra around an edge are replaced by the
  best triangulation of the ring of vertices around it (edge removal: 3-2,
  4-4, 5-6, ...), when no removed face is a marked triangle and the removed
  edge is not a well segment;
* insertion: a new free vertex in a cavity (the tetrahedron, it and a face
  neighbour, or the tetrahedra around one of its edges: an edge split), joined
  to the cavity's boundary faces and placed where the worst new tetrahedron is
  best (compass search);
* star insertion: a new free vertex joined to the boundary of a cavity grown
  for it (from the tetrahedron, across the boundary face whose new
  tetrahedron is worst, never across a marked triangle), placed the same way:
  the tetrahedra between two marked surfaces meeting at a small angle need a
  vertex far into the wedge, whose cavity no fixed one holds.
Flips and insertion reach the tetrahedra whose four corners are all fixed.

A move is kept only when every tetrahedron it makes is positive, they tile
the region of the ones they replace, and the worst score there rises, so the
pass never makes the mesh worse and the volume of every compartment is
unchanged.  The loop runs over the few bad tetrahedra only (hundreds in
~10^5), each step on the ~20 tetrahedra around one vertex.
"""

from __future__ import annotations

import functools

import numpy as np

from foldmesh.geometry.repair import (TILE, best_replacement, compass_search, replacement_score, score_tets,
                                      signed_volumes, star_cavity, star_search, tet_scores)

__all__ = ["tet_scores", "improve_tets"]

#: Relative gain of the worst score around a vertex below which a move is not worth it (round-off of the scores).
_GAIN = 1e-9
#: Most tetrahedra around an edge that an edge removal replaces (7: 42 triangulations of the ring to try).
_MAX_RING = 7
#: Fractions of the way towards a smoothing target that are tried, longest first.
_STEPS = (1.0, 0.5, 0.25)
#: Compass search steps, as fractions of the mean distance to the neighbours, coarse to fine.
_COMPASS = (0.1, 0.03)
_COMPASS_STEPS = np.array(_COMPASS)
_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3)])
#: Faces of a tetrahedron, face k opposite corner k, outward for a positive one (a new vertex inside joins them
#: as ``(v, a, b, c)``, positive); and its six edges.
_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
#: Most successful compass moves per step size (each raises the worst score around the vertex).
_COMPASS_ROUNDS = 20
#: Attempts per poor tetrahedron (those at the start) that one call may make in all its sweeps, and the fewest it
#: may always make: the moves split poor tets into several less poor ones, and without a bound the work grows with
#: them (Compton x Newport at 8 km: 2,840 poor tets, 13,000 attempts, 85 s; 5,680 attempts, 28 s); a small mesh
#: (a few hundred poor tets) gets every sweep it asks for.
_WORK = 2
_MIN_WORK = 1000
#: Star insertion: the most tetrahedra its cavity takes.
_STAR_CAVITY = 64
#: Star insertion's compass steps, fractions of the poor tetrahedron's mean edge, coarse to fine.
_STAR_STEPS = (0.25, 0.12, 0.06, 0.03, 0.015, 0.0075, 0.004)
_STAR_STEP_ARRAY = np.array(_STAR_STEPS)
#: Where the star insertion's search starts: depths below a face of the poor tetrahedron, and distances from an
#: edge it shares two marked faces along their bisector, as fractions of its mean edge and of that edge.
_STAR_DEPTHS = (0.5, 1.0, 1.5)
_STAR_REACH = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0)


class _Mesh:
    """The mesh being repaired: tetrahedra with room to grow, alive flags, compartments and vertex stars."""

    def __init__(self, points, tets, refs, free, keep_faces, keep_edges, min_dihedral, max_radius_edge):
        self.points = np.ascontiguousarray(points, dtype=np.float64).copy()
        self.free = np.asarray(free, dtype=bool).copy()
        self.used = len(self.points)  # rows of points in use (new vertices are appended)
        self.count = len(tets)
        self.tets = np.zeros((self.count + 1024, 4), dtype=np.int64)
        self.tets[:self.count] = tets
        self.refs = np.zeros(len(self.tets), dtype=np.int64)
        self.refs[:self.count] = refs
        self.alive = np.zeros(len(self.tets), dtype=bool)
        self.alive[:self.count] = True
        flat = np.asarray(tets, dtype=np.int64).ravel()
        order = np.argsort(flat, kind="stable")
        self.owner = order // 4
        self.start = np.searchsorted(flat[order], np.arange(len(points) + 1))
        self.rewritten: dict[int, np.ndarray] = {}
        self.keep_faces = {tuple(f) for f in np.sort(keep_faces, axis=1).tolist()}
        self.keep_edges = {tuple(e) for e in np.sort(keep_edges, axis=1).tolist()}
        self.bounds = (float(min_dihedral), float(max_radius_edge))
        # A clock ticked by every change, and the tick at which each vertex last moved or had its tets replaced.
        self.clock = 0
        self.stamp = np.zeros(len(self.points), dtype=np.int64)

    def spare(self) -> int:
        """The id the next new vertex gets (a row of ``points`` not used by any tet yet)."""
        if self.used == len(self.points):
            grow = max(len(self.points) // 8, 64)
            self.points = np.vstack([self.points, np.zeros((grow, 3))])
            self.free = np.concatenate([self.free, np.ones(grow, dtype=bool)])
            self.stamp = np.concatenate([self.stamp, np.zeros(grow, dtype=np.int64)])
        return self.used

    def add_point(self, point: np.ndarray) -> int:
        """A new free vertex at ``point``; returns its id."""
        v = self.spare()
        self.points[v] = point
        self.used += 1
        return v

    def scores(self, ids: np.ndarray) -> np.ndarray:
        return score_tets(self.points, self.tets, ids, *self.bounds)

    def star(self, v: int) -> np.ndarray:
        """Alive tetrahedra around vertex ``v``."""
        ids = self.rewritten.get(v)
        if ids is None:
            if v + 1 >= len(self.start):  # a new vertex not in any tet yet
                return np.zeros(0, dtype=np.int64)
            ids = self.owner[self.start[v]:self.start[v + 1]]
        return ids[self.alive[ids]]

    def reserve(self, k: int) -> None:
        """Room for ``k`` more tetrahedra."""
        if self.count + k > len(self.tets):
            grow = len(self.tets)
            self.tets = np.vstack([self.tets, np.zeros((grow, 4), np.int64)])
            self.refs = np.concatenate([self.refs, np.zeros(grow, np.int64)])
            self.alive = np.concatenate([self.alive, np.zeros(grow, bool)])

    def replace(self, old: np.ndarray, new: np.ndarray, ref: int) -> None:
        """Kill tetrahedra ``old`` and add the rows of ``new`` (compartment ``ref``), updating the stars."""
        self.reserve(len(new))
        ids = np.arange(self.count, self.count + len(new))
        self.tets[ids], self.refs[ids], self.alive[ids] = new, ref, True
        self.count += len(new)
        self.alive[old] = False
        for v in np.unique(new).tolist():
            self.rewritten[v] = np.unique(np.concatenate([self.star(v), ids[np.any(new == v, axis=1)]]))
        self.touch(np.concatenate([self.tets[old].ravel(), np.asarray(new, dtype=np.int64).ravel()]))

    def touch(self, vertices) -> None:
        """Record that ``vertices`` moved or had their tetrahedra replaced."""
        self.clock += 1
        self.stamp[vertices] = self.clock

    def quiet_since(self, t: int, tick: int) -> bool:
        """Whether no vertex of the tetrahedra around the corners of ``t`` changed after ``tick``."""
        around = np.concatenate([self.star(v) for v in self.tets[t].tolist()])
        return int(self.stamp[self.tets[around]].max(initial=0)) <= tick

    def sealed(self, t: int) -> bool:
        """Whether every face of ``t`` is a marked triangle: no move can change it (its corners are all fixed and
        no flip or cavity may remove a marked face)."""
        corners = self.tets[t].tolist()
        return all(tuple(sorted(corners[:k] + corners[k + 1:])) in self.keep_faces for k in range(4))


def improve_tets(points: np.ndarray, tets: np.ndarray, refs: np.ndarray, free: np.ndarray, *, min_dihedral: float,
                 max_radius_edge: float, keep_faces=np.zeros((0, 3), np.int64), keep_edges=np.zeros((0, 2), np.int64),
                 passes: int = 4, stats: dict | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smooth, collapse and flip around the tetrahedra that miss a bound.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
        Positively oriented.
    refs : (m,) int
        Compartment of each tetrahedron: no move mixes two.
    free : (n,) bool
        Vertices that may move or vanish.
    min_dihedral, max_radius_edge : float
        The bounds aimed at, degrees and ratio (``[mesh] min_dihedral`` and ``radius_edge_bound``).
    keep_faces : (k, 3) int
        Triangles no flip may remove (the marked faces).
    keep_edges : (e, 2) int
        Edges no flip may remove (well segments).
    passes : int
        Sweeps over the bad tetrahedra.  A tetrahedron whose moves all failed is tried again in a later sweep only if
        a vertex of the tetrahedra around its corners moved or had its tetrahedra replaced since (every move but the
        star insertion only looks there, so a retry would fail the same way), and one whose four faces are marked
        triangles is never tried; in all, at most :data:`_WORK` attempts per tetrahedron that was poor at the start
        or :data:`_MIN_WORK`, whichever is more (the worst first in each sweep).
    stats : dict, optional
        Receives ``attempts`` (tetrahedra whose moves were tried), ``skipped``, ``budget`` (the most attempts) and
        ``tets`` (poor ones in the last sweep).

    Returns
    -------
    points : (n', 3) float
        The input's (free ones moved; collapsed ones stay, unused), then the inserted vertices.
    tets : (m', 4) int
    refs : (m',) int
    """
    mesh = _Mesh(points, tets, refs, free, keep_faces, keep_edges, min_dihedral, max_radius_edge)
    failed: dict[int, int] = {}  # tet -> the clock at its last failed attempt
    attempts = skipped = 0
    budget = None
    for _ in range(passes):
        score = mesh.scores(np.arange(mesh.count))
        bad = np.flatnonzero(mesh.alive[:mesh.count] & (score < 1.0))
        budget = max(_WORK * len(bad), _MIN_WORK) if budget is None else budget
        changed = False
        for t in bad[np.argsort(score[bad], kind="stable")].tolist():
            if not mesh.alive[t]:
                continue
            if attempts >= budget:
                break
            if t in failed and mesh.quiet_since(t, failed[t]):
                skipped += 1
                continue
            if mesh.sealed(t):
                failed[t] = np.iinfo(np.int64).max
                skipped += 1
                continue
            attempts += 1
            if _flip(mesh, t) or _relax(mesh, t) or _insert(mesh, t) or _star(mesh, t):
                changed = True
            else:
                failed[t] = mesh.clock
        if not changed:
            break
    if stats is not None:
        stats.update(attempts=attempts, skipped=skipped, budget=budget, tets=len(bad))
    keep = np.flatnonzero(mesh.alive[:mesh.count])
    return mesh.points[:mesh.used], mesh.tets[keep], mesh.refs[keep]


def _relax(mesh: _Mesh, t: int) -> bool:
    """Smoothing, then collapse, of each free corner of ``t`` in turn, until one helps."""
    for v in mesh.tets[t][mesh.free[mesh.tets[t]]].tolist():
        if _smooth(mesh, v):
            mesh.touch([v])
            return True
        if _collapse(mesh, v):
            return True
    return False


def _smooth(mesh: _Mesh, v: int) -> bool:
    """Move ``v`` towards the centroid of its neighbours or the ideal apex of its worst tet, if that helps."""
    ids = mesh.star(v)
    if len(ids) == 0 or len(np.unique(mesh.refs[ids])) > 1:
        return False
    points, tets = mesh.points, mesh.tets
    old = mesh.scores(ids)
    worst = old.min()
    here = points[v].copy()
    ring = np.unique(tets[ids])
    ring = ring[ring != v]
    targets = [points[ring].mean(axis=0)]
    t = tets[ids[np.argmin(old)]]
    face = t[t != v]
    a, b, c = points[face]
    normal = np.cross(b - a, c - a)
    length = np.linalg.norm(normal)
    if length > 0:
        normal /= length
        side = np.sign(np.dot(here - a, normal)) or 1.0
        edge = np.mean([np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)])
        targets.append((a + b + c) / 3 + side * np.sqrt(2.0 / 3.0) * edge * normal)
    best, best_score = None, worst * (1 + _GAIN) + _GAIN
    for target in targets:
        for step in _STEPS:
            points[v] = here + step * (target - here)
            new = mesh.scores(ids).min()
            if new > best_score:
                best, best_score = points[v].copy(), new
    # Then a compass search around the best position so far (the targets miss caps whose apex must move sideways).
    spacing = np.linalg.norm(points[ring] - here, axis=1).mean()
    found, _ = _compass(mesh, v, ids, here if best is None else best, best_score, spacing)
    best = found if found is not None else best
    points[v] = here if best is None else best
    return best is not None


def _compass(mesh: _Mesh, v: int, ids: np.ndarray, centre: np.ndarray, best_score: float, spacing: float):
    """Compass search for vertex ``v`` from ``centre``: ``(position, score)`` of the best place found whose worst
    score over tets ``ids`` beats ``best_score`` (``(None, best_score)`` if none); leaves ``v`` anywhere."""
    found, position, score = compass_search(mesh.points, mesh.tets, np.asarray(ids, dtype=np.int64), v,
                                            np.asarray(centre, dtype=np.float64), float(best_score), float(spacing),
                                            _COMPASS_STEPS, _COMPASS_ROUNDS, *mesh.bounds)
    return (position, score) if found else (None, best_score)


def _collapse(mesh: _Mesh, v: int) -> bool:
    """Merge ``v`` into the neighbour that leaves the best tetrahedra around it, if that beats the old ones."""
    ids = mesh.star(v)
    if len(ids) == 0 or len(np.unique(mesh.refs[ids])) > 1:
        return False
    tets = mesh.tets
    worst = mesh.scores(ids).min()
    ring = np.unique(tets[ids])
    best_u, best_score = -1, worst * (1 + _GAIN) + _GAIN
    saved = tets[ids].copy()
    for u in ring[ring != v].tolist():
        keep = ~np.any(saved == u, axis=1)
        if not keep.any():
            continue
        tets[ids] = np.where(saved == v, u, saved)
        new = mesh.scores(ids[keep]).min()
        tets[ids] = saved
        if new > best_score:
            best_u, best_score = u, new
    if best_u < 0:
        return False
    keep = ~np.any(saved == best_u, axis=1)
    mesh.replace(ids, np.where(saved == v, best_u, saved)[keep], int(mesh.refs[ids[0]]))
    return True


def _flip(mesh: _Mesh, t: int) -> bool:
    """The best 2-3 flip (a face of ``t``) or edge removal (an edge of ``t`` with 3 to :data:`_MAX_RING` tets around
    it: 3-2, 4-4, 5-6, ...) that raises the worst score, if any."""
    mesh.reserve(2 * (_MAX_RING - 2))
    tets = mesh.tets
    corners = tets[t].tolist()
    best = None
    worst_t = mesh.scores(np.array([t]))[0]
    for k in range(4):  # 2-3: the face opposite corner k and the tet on its other side
        face = tuple(sorted(corners[:k] + corners[k + 1:]))
        if face in mesh.keep_faces:
            continue
        other = np.intersect1d(np.intersect1d(mesh.star(face[0]), mesh.star(face[1])), mesh.star(face[2]))
        other = other[other != t]
        if len(other) != 1 or mesh.refs[other[0]] != mesh.refs[t]:
            continue
        d, e = corners[k], int(np.setdiff1d(tets[other[0]], face)[0])
        a, b, c = face
        new = np.array([[a, b, d, e], [b, c, d, e], [c, a, d, e]])
        best = _better(mesh, np.array([t, other[0]]), new, best, groups=np.zeros(3, dtype=np.int64))
    for i in range(4):  # edge removal (3-2 for three tets): an inner edge of t and the ring of tets around it
        for j in range(i + 1, 4):
            d, e = corners[i], corners[j]
            if (min(d, e), max(d, e)) in mesh.keep_edges:
                continue
            ring = np.intersect1d(mesh.star(d), mesh.star(e))
            if not 3 <= len(ring) <= _MAX_RING or np.any(mesh.refs[ring] != mesh.refs[t]):
                continue
            polygon = _ring_polygon(tets[ring], d, e)
            if polygon is None or any(tuple(sorted((d, e, x))) in mesh.keep_faces for x in polygon):
                continue
            candidates = np.array(polygon + [d, e], dtype=np.int64)[_ring_candidates(len(polygon))]
            groups = np.tile(np.array([0, 1], dtype=np.int64), len(polygon) - 2)
            k, score = best_replacement(mesh.points, np.ascontiguousarray(tets[ring]), candidates, groups,
                                         *mesh.bounds)
            if k >= 0 and score > mesh.scores(ring).min() * (1 + _GAIN) + _GAIN and (best is None or score > best[0]):
                best = (score, ring, candidates[k])
    if best is None or best[0] <= worst_t * (1 + _GAIN) + _GAIN:
        return False
    _, old, new = best
    mesh.replace(old, new, int(mesh.refs[t]))
    return True


def _better(mesh: _Mesh, old: np.ndarray, new: np.ndarray, best, *, groups: np.ndarray):
    """``(score, old, new)`` if replacing tets ``old`` by ``new`` tiles the same region and scores above both the old
    tets and ``best``; else ``best``.  ``groups``: the new tets of one group must all have the same sign, those of
    group 1 the opposite of group 0 (an edge removal's tets on either end of the edge)."""
    new = np.ascontiguousarray(new, dtype=np.int64)
    score = replacement_score(mesh.points, np.ascontiguousarray(mesh.tets[old]), new, groups, *mesh.bounds)
    if score > -np.inf and score > mesh.scores(old).min() * (1 + _GAIN) + _GAIN and (best is None or score > best[0]):
        return score, old, new
    return best


def _insert(mesh: _Mesh, t: int) -> bool:
    """A new free vertex in a cavity around ``t``, where the worst new tet is best, if that beats the cavity's worst.

    The cavities tried: ``t`` alone, ``t`` with its neighbour across each face that is not a marked triangle, and
    the tets around each edge of ``t`` that is not a well segment (an edge split).  The cavity's boundary faces stay
    (marked triangles among them); its inner faces must not be marked triangles, its inner edges not well segments,
    and every vertex of it stays (on its boundary), so no fixed entity changes.  This reaches the tets whose four
    corners are all on surfaces, which no smoothing, collapse or flip can change.
    """
    corners = mesh.tets[t].tolist()
    cavities = [(np.array([t]), None)]
    for k in range(4):
        face = tuple(sorted(corners[:k] + corners[k + 1:]))
        if face not in mesh.keep_faces:
            other = np.intersect1d(np.intersect1d(mesh.star(face[0]), mesh.star(face[1])), mesh.star(face[2]))
            if len(other) == 2:
                cavities.append((other, None))
    for i in range(4):
        for j in range(i + 1, 4):
            d, e = corners[i], corners[j]
            if (min(d, e), max(d, e)) not in mesh.keep_edges:
                cavities.append((np.intersect1d(mesh.star(d), mesh.star(e)), (d, e)))
    best = None
    for cavity, edge in cavities:
        boundary = _cavity_boundary(mesh, cavity)
        if boundary is None:
            continue
        old_score = mesh.scores(cavity).min()
        starts = [mesh.points[np.unique(mesh.tets[cavity])].mean(axis=0), mesh.points[corners].mean(axis=0)]
        if edge is not None:
            starts.append(0.5 * (mesh.points[edge[0]] + mesh.points[edge[1]]))
        found = _place(mesh, cavity, boundary, starts)
        if found is not None and found[0] > old_score * (1 + _GAIN) + _GAIN and (best is None or found[0] > best[0]):
            best = (found[0], found[1], cavity, boundary)
    if best is None:
        return False
    _, point, cavity, boundary = best
    v = mesh.add_point(point)
    mesh.replace(cavity, np.column_stack([np.full(len(boundary), v), boundary]), int(mesh.refs[t]))
    return True


def _cavity_boundary(mesh: _Mesh, cavity: np.ndarray):
    """The outward boundary faces (b, 3) of the tets ``cavity``, or None if they mix compartments, an inner face is
    a marked triangle, an inner edge a well segment, or a vertex would vanish."""
    if len(cavity) == 0 or np.any(mesh.refs[cavity] != mesh.refs[cavity[0]]):
        return None
    faces = mesh.tets[cavity][:, _FACES].reshape(-1, 3)
    keys = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    once = counts[inverse.ravel()] == 1
    if np.any(counts > 2) or any(tuple(k) in mesh.keep_faces for k in keys[~once].tolist()):
        return None
    boundary = faces[once]
    if len(np.unique(boundary)) != len(np.unique(mesh.tets[cavity])):
        return None
    edges = {tuple(e) for e in np.sort(boundary[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1).tolist()}
    inner = np.sort(mesh.tets[cavity][:, _EDGES].reshape(-1, 2), axis=1)
    if any(tuple(e) in mesh.keep_edges and tuple(e) not in edges for e in inner.tolist()):
        return None
    return boundary


def _place(mesh: _Mesh, cavity: np.ndarray, boundary: np.ndarray, starts: list):
    """``(worst score, position)`` of the best new vertex joined to the ``boundary`` faces of ``cavity``, searched
    from ``starts``; None if no position gives positive tets that tile the cavity."""
    mesh.reserve(len(boundary) + 1)
    v = mesh.spare()  # not a vertex of any alive tet
    probe = np.arange(mesh.count, mesh.count + len(boundary))
    mesh.tets[probe] = np.column_stack([np.full(len(boundary), v), boundary])
    best, best_score = starts[0], -np.inf
    for start in starts:
        mesh.points[v] = start
        score = mesh.scores(probe).min()
        if score > best_score:
            best, best_score = start.copy(), score
    spacing = np.linalg.norm(mesh.points[boundary.ravel()] - best, axis=1).mean()
    found, found_score = _compass(mesh, v, probe, best, best_score, spacing)
    if found is not None:
        best, best_score = found, found_score
    if not np.isfinite(best_score):
        return None
    mesh.points[v] = best
    total = signed_volumes(mesh.points, mesh.tets[cavity]).sum()
    if abs(signed_volumes(mesh.points, mesh.tets[probe]).sum() - total) > TILE * total:
        return None
    return best_score, best


def _ring_polygon(ring_tets: np.ndarray, d: int, e: int):
    """The vertices around edge ``(d, e)`` in cyclic order, from the tets around it; None if the ring is open."""
    pairs = [[x for x in row if x != d and x != e] for row in ring_tets.tolist()]
    if any(len(p) != 2 for p in pairs):
        return None
    neighbours: dict[int, list[int]] = {}
    for a, b in pairs:
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    if len(neighbours) != len(pairs) or any(len(v) != 2 for v in neighbours.values()):
        return None
    start = min(neighbours)
    polygon, previous = [start], None
    while len(polygon) < len(pairs):
        a, b = neighbours[polygon[-1]]
        nxt = b if a == previous else a
        previous = polygon[-1]
        polygon.append(nxt)
    return polygon if polygon[0] in neighbours[polygon[-1]] else None


@functools.lru_cache(maxsize=None)
def _ring_candidates(m: int) -> np.ndarray:
    """The edge removals of a ring of ``m`` vertices: (T, 2 (m - 2), 4) indices into ``polygon + [d, e]``, one row
    of tets per triangulation of the polygon (each triangle joined to ``d`` then to ``e``)."""

    def within(i: int, j: int) -> list[list[tuple[int, int, int]]]:
        if j - i < 2:
            return [[]]
        return [[(i, k, j)] + left + right for k in range(i + 1, j) for left in within(i, k) for right in within(k, j)]

    return np.array([[[*tri, end] for tri in triangles for end in (m, m + 1)] for triangles in within(0, m - 1)],
                    dtype=np.int64)



def _star(mesh: _Mesh, t: int) -> bool:
    """A new free vertex joined to the boundary of a cavity grown around ``t`` for it (star insertion), placed where
    the worst new tet is best, if that beats ``t``.

    The cavity (:func:`foldmesh.geometry.repair.star_cavity`) takes, from ``t``, the tet behind the boundary face
    whose new tet is worst, while that one misses the bounds: it never crosses a marked triangle, another
    compartment or a tet with a well segment, and only free vertices inside it vanish.  This reaches the tets whose
    two faces are marked triangles of surfaces meeting at a small angle (a fault and a horizon at 60 degrees): the
    new vertex far enough into the wedge to make a good tet on both faces sees a cavity of 10-30 tets, which no
    fixed cavity of :func:`_insert` holds.
    """
    local = _local(mesh, t)
    if local is None:
        return False
    ids, adj = local
    v = mesh.spare()
    points, tets = mesh.points, np.ascontiguousarray(mesh.tets[ids])
    inside = np.zeros(len(ids), dtype=bool)

    def score(position) -> float:
        points[v] = position
        return star_cavity(points, tets, adj, mesh.free, v, 1.0, _STAR_CAVITY, *mesh.bounds, inside)

    corners = points[mesh.tets[t]]
    edge = np.mean([np.linalg.norm(corners[i] - corners[j]) for i, j in _EDGES])
    normals, marked = [], []
    for k in range(4):
        a, b, c = corners[_FACES[k]]
        normal = np.cross(b - a, c - a)
        normals.append(normal / max(np.linalg.norm(normal), 1e-300))
        marked.append(tuple(sorted(mesh.tets[t][_FACES[k]].tolist())) in mesh.keep_faces)
    starts = [corners.mean(axis=0)]
    for k in range(4):
        centre = corners[_FACES[k]].mean(axis=0)
        starts += [centre - depth * edge * normals[k] for depth in _STAR_DEPTHS]
    for i, j in _EDGES:  # the faces opposite the other two corners share edge (i, j)
        k, m = [x for x in range(4) if x != i and x != j]
        if marked[k] and marked[m]:
            bisector = -(normals[k] + normals[m])
            length = np.linalg.norm(bisector)
            if length > 0:
                middle, span = 0.5 * (corners[i] + corners[j]), np.linalg.norm(corners[i] - corners[j])
                starts += [middle + reach * span * bisector / length for reach in _STAR_REACH]
    values = [score(start) for start in starts]
    best = int(np.argmax(values))
    here, best_score = starts[best].copy(), values[best]
    here, best_score = star_search(points, tets, adj, mesh.free, v, 1.0, _STAR_CAVITY, *mesh.bounds, inside, here,
                                   float(best_score), float(edge), _STAR_STEP_ARRAY, _COMPASS_ROUNDS)
    old = mesh.scores(np.array([t]))[0]
    if not best_score > old * (1 + _GAIN) + _GAIN:
        return False
    score(here)
    cavity = ids[inside]
    rows = np.flatnonzero(inside)
    open_faces = (adj[rows] < 0) | ~inside[np.maximum(adj[rows], 0)]
    boundary = tets[rows][:, _FACES][open_faces]
    if mesh.scores(cavity).min() >= best_score:
        return False
    points[v] = here
    new = np.column_stack([np.full(len(boundary), v), boundary])
    total = signed_volumes(points, mesh.tets[cavity]).sum()
    if abs(signed_volumes(points, new).sum() - total) > TILE * total:
        return False
    mesh.add_point(here)
    mesh.replace(cavity, new, int(mesh.refs[t]))
    return True


def _local(mesh: _Mesh, t: int):
    """The tets a star cavity around ``t`` may take: those that share a vertex with a tet at a corner of ``t`` (two
    vertex rings), in its compartment and without a well segment, ``t`` first; and the row of each one's neighbour
    across each face, -1 where it is a marked triangle or the neighbour is not among them.  None if ``t`` has a well
    segment."""
    if _has_kept_edge(mesh, t):
        return None
    near = np.unique(np.concatenate([mesh.star(v) for v in mesh.tets[t].tolist()]))
    ids = np.unique(np.concatenate([mesh.star(v) for v in np.unique(mesh.tets[near]).tolist()]))
    ids = ids[(mesh.refs[ids] == mesh.refs[t]) & (ids != t)]
    if mesh.keep_edges:
        ids = ids[[not _has_kept_edge(mesh, u) for u in ids.tolist()]]
    ids = np.concatenate([[t], ids]).astype(np.int64)
    keys = np.sort(mesh.tets[ids][:, _FACES], axis=2).reshape(-1, 3)
    order = np.lexsort((keys[:, 2], keys[:, 1], keys[:, 0]))
    same = np.flatnonzero(np.all(keys[order[1:]] == keys[order[:-1]], axis=1))
    adj = np.full(len(keys), -1, dtype=np.int64)
    first, second = order[same], order[same + 1]
    crossed = np.array([tuple(k) not in mesh.keep_faces for k in keys[first].tolist()], dtype=bool)
    first, second = first[crossed], second[crossed]
    adj[first], adj[second] = second // 4, first // 4
    return ids, adj.reshape(-1, 4)


def _has_kept_edge(mesh: _Mesh, t: int) -> bool:
    """Whether an edge of tet ``t`` is a well segment."""
    if not mesh.keep_edges:
        return False
    corners = mesh.tets[t]
    return any((min(a, b), max(a, b)) in mesh.keep_edges for a, b in corners[_EDGES].tolist())
