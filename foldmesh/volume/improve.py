"""Local repair of the tetrahedra that miss a quality bound: smoothing and collapse of free vertices.

MMG removes the slivers TetGen leaves next to preserved facets, but measures
quality its own way: it leaves caps (a free vertex close to a face, radius-edge
ratio up to ~7) that a radius-edge bound forbids.  This pass works on the
tetrahedra whose score ``min(min dihedral / bound, radius-edge bound / ratio)``
is below 1, and only moves or removes free vertices (not on a marked surface,
not a PLC vertex, not a well node), so no surface triangle, interface or well
edge changes:

* smoothing: a free vertex moves towards the centroid of its neighbours, or
  towards the apex that would make its worst tetrahedron regular;
* collapse: the vertex is merged into one of its neighbours (the tetrahedra
  holding both vanish, the others take the neighbour in its place);
* flips: two tetrahedra on a face become three around a new edge (2-3), or
  three around an edge become two (3-2), when the removed face is not a
  marked triangle and the removed edge not a well segment; this reaches the
  tetrahedra whose four corners are all fixed.

A move is kept only when every tetrahedron around the vertex stays positive
and the worst score around it rises, so the pass never makes the mesh worse
and the volume of every compartment is unchanged (its tetrahedra still tile
the same star).  The loop runs over the few bad tetrahedra only (hundreds in
~10^5), each step on the ~20 tetrahedra around one vertex.
"""

from __future__ import annotations

import numba
import numpy as np

from foldmesh.geometry.quality import tet_volumes

__all__ = ["tet_scores", "improve_tets", "REPAIR_RADIUS_EDGE"]

#: Radius-edge ratio the repair settles for when ``max_radius_edge`` asks for less: TetGen's own bound (1.2 by
#: default) holds only away from the preserved facets (TetGen's own meshes reach 1.8-2.1 next to them), and
#: aiming below 2 next to them trades dihedral angles for ratio.  The bound asked for is still reported.
REPAIR_RADIUS_EDGE = 2.0

#: Relative gain of the worst score around a vertex below which a move is not worth it (round-off of the scores).
_GAIN = 1e-9
#: Relative difference (to the old tetrahedra's volume) above which a flip's new tetrahedra do not tile the same
#: region (they overlap or leave a gap); a valid flip differs by round-off (~1e-15).
_TILE = 1e-9
#: Fractions of the way towards a smoothing target that are tried, longest first.
_STEPS = (1.0, 0.5, 0.25)
#: Compass search steps, as fractions of the mean distance to the neighbours, coarse to fine.
_COMPASS = (0.1, 0.03)
_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3)])
#: Most successful compass moves per step size (each raises the worst score around the vertex).
_COMPASS_ROUNDS = 20


def tet_scores(points: np.ndarray, tets: np.ndarray, *, min_dihedral: float, max_radius_edge: float) -> np.ndarray:
    """``min(min dihedral / min_dihedral, max_radius_edge / radius-edge)`` per tetrahedron; >= 1 meets both bounds.

    Non-positive tetrahedra score ``-inf``.
    """
    tets = np.ascontiguousarray(tets, dtype=np.int64)
    return _scores(np.ascontiguousarray(points, dtype=np.float64), tets, np.arange(len(tets)),
                   float(min_dihedral), float(max_radius_edge))


@numba.njit(cache=True, error_model="numpy")
def _cross(ax, ay, az, bx, by, bz):  # pragma: no cover - compiled
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@numba.njit(cache=True, error_model="numpy")
def _scores(points, tets, ids, min_dihedral, max_radius_edge):  # pragma: no cover - compiled
    """Scores of ``tets[ids]`` (see :func:`tet_scores`)."""
    faces = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))
    other = ((2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1))
    out = np.empty(len(ids))
    normals = np.empty((4, 3))
    for k in range(len(ids)):
        t = tets[ids[k]]
        x0, y0, z0 = points[t[0], 0], points[t[0], 1], points[t[0], 2]
        ax, ay, az = points[t[1], 0] - x0, points[t[1], 1] - y0, points[t[1], 2] - z0
        bx, by, bz = points[t[2], 0] - x0, points[t[2], 1] - y0, points[t[2], 2] - z0
        cx, cy, cz = points[t[3], 0] - x0, points[t[3], 1] - y0, points[t[3], 2] - z0
        bcx, bcy, bcz = _cross(bx, by, bz, cx, cy, cz)
        det = ax * bcx + ay * bcy + az * bcz
        if not det > 0:
            out[k] = -np.inf
            continue
        cax, cay, caz = _cross(cx, cy, cz, ax, ay, az)
        abx, aby, abz = _cross(ax, ay, az, bx, by, bz)
        la, lb, lc = ax * ax + ay * ay + az * az, bx * bx + by * by + bz * bz, cx * cx + cy * cy + cz * cz
        ox = (la * bcx + lb * cax + lc * abx) / (2.0 * det)
        oy = (la * bcy + lb * cay + lc * aby) / (2.0 * det)
        oz = (la * bcz + lb * caz + lc * abz) / (2.0 * det)
        shortest = np.inf
        for i in range(4):
            for j in range(i + 1, 4):
                dx = points[t[i], 0] - points[t[j], 0]
                dy = points[t[i], 1] - points[t[j], 1]
                dz = points[t[i], 2] - points[t[j], 2]
                shortest = min(shortest, dx * dx + dy * dy + dz * dz)
        ratio = np.sqrt((ox * ox + oy * oy + oz * oz) / shortest)
        for f in range(4):
            i0, i1, i2 = t[faces[f][0]], t[faces[f][1]], t[faces[f][2]]
            nx, ny, nz = _cross(points[i1, 0] - points[i0, 0], points[i1, 1] - points[i0, 1],
                                points[i1, 2] - points[i0, 2], points[i2, 0] - points[i0, 0],
                                points[i2, 1] - points[i0, 1], points[i2, 2] - points[i0, 2])
            norm = max(np.sqrt(nx * nx + ny * ny + nz * nz), 1e-300)
            normals[f, 0], normals[f, 1], normals[f, 2] = nx / norm, ny / norm, nz / norm
        largest_cos = -1.0
        for e in range(6):
            f, g = other[e]
            largest_cos = max(largest_cos, -(normals[f, 0] * normals[g, 0] + normals[f, 1] * normals[g, 1]
                                             + normals[f, 2] * normals[g, 2]))
        smallest = np.degrees(np.arccos(min(1.0, max(-1.0, largest_cos))))
        out[k] = min(smallest / min_dihedral, max_radius_edge / ratio)
    return out


class _Mesh:
    """The mesh being repaired: tetrahedra with room to grow, alive flags, compartments and vertex stars."""

    def __init__(self, points, tets, refs, keep_faces, keep_edges, min_dihedral, max_radius_edge):
        self.points = np.ascontiguousarray(points, dtype=np.float64).copy()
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

    def scores(self, ids: np.ndarray) -> np.ndarray:
        return _scores(self.points, self.tets, ids, *self.bounds)

    def star(self, v: int) -> np.ndarray:
        """Alive tetrahedra around vertex ``v``."""
        ids = self.rewritten.get(v)
        if ids is None:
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


def improve_tets(points: np.ndarray, tets: np.ndarray, refs: np.ndarray, free: np.ndarray, *, min_dihedral: float,
                 max_radius_edge: float, keep_faces=np.zeros((0, 3), np.int64), keep_edges=np.zeros((0, 2), np.int64),
                 passes: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        The bounds, degrees and ratio (the ratio aimed at is at least :data:`REPAIR_RADIUS_EDGE`).
    keep_faces : (k, 3) int
        Triangles no flip may remove (the marked faces).
    keep_edges : (e, 2) int
        Edges no flip may remove (well segments).
    passes : int
        Sweeps over the bad tetrahedra.

    Returns
    -------
    points : (n, 3) float
        Moved free vertices; collapsed ones stay, unused.
    tets : (m', 4) int
    refs : (m',) int
    """
    mesh = _Mesh(points, tets, refs, keep_faces, keep_edges, min_dihedral, max(max_radius_edge, REPAIR_RADIUS_EDGE))
    for _ in range(passes):
        score = mesh.scores(np.arange(mesh.count))
        bad = np.flatnonzero(mesh.alive[:mesh.count] & (score < 1.0))
        changed = False
        for t in bad[np.argsort(score[bad], kind="stable")].tolist():
            if not mesh.alive[t]:
                continue
            if _flip(mesh, t):
                changed = True
                continue
            for v in mesh.tets[t][free[mesh.tets[t]]].tolist():
                if _smooth(mesh, v) or _collapse(mesh, v):
                    changed = True
                    break
        if not changed:
            break
    keep = np.flatnonzero(mesh.alive[:mesh.count])
    return mesh.points, mesh.tets[keep], mesh.refs[keep]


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
    centre = here if best is None else best
    for fraction in _COMPASS:
        moved, rounds = True, 0
        while moved and rounds < _COMPASS_ROUNDS:
            moved, rounds = False, rounds + 1
            for direction in _DIRECTIONS:
                points[v] = centre + fraction * spacing * direction
                new = mesh.scores(ids).min()
                if new > best_score:
                    best, best_score, centre, moved = points[v].copy(), new, points[v].copy(), True
    points[v] = here if best is None else best
    return best is not None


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
    """The best 2-3 flip (a face of ``t``) or 3-2 flip (an edge of ``t``) that raises the worst score, if any."""
    mesh.reserve(3)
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
        best = _better(mesh, np.array([t, other[0]]), new, best)
    for i in range(4):  # 3-2: an edge of t with exactly three tets around it
        for j in range(i + 1, 4):
            d, e = corners[i], corners[j]
            if (min(d, e), max(d, e)) in mesh.keep_edges:
                continue
            ring = np.intersect1d(mesh.star(d), mesh.star(e))
            if len(ring) != 3 or np.any(mesh.refs[ring] != mesh.refs[t]):
                continue
            around = np.setdiff1d(tets[ring], [d, e])
            if len(around) != 3 or any(tuple(sorted((d, e, int(x)))) in mesh.keep_faces for x in around):
                continue
            a, b, c = around.tolist()
            best = _better(mesh, ring, np.array([[a, b, c, d], [a, b, c, e]]), best, opposite=True)
    if best is None or best[0] <= worst_t * (1 + _GAIN) + _GAIN:
        return False
    _, old, new = best
    mesh.replace(old, new, int(mesh.refs[t]))
    return True


def _better(mesh: _Mesh, old: np.ndarray, new: np.ndarray, best, *, opposite: bool = False):
    """``(score, old, new)`` if replacing tets ``old`` by ``new`` (oriented here) tiles the same region and scores
    above both the old tets and ``best``; else ``best``.  ``opposite``: the two new tets must have opposite signs
    (a 3-2 flip); otherwise all the same sign (a 2-3 flip)."""
    volumes = tet_volumes(mesh.points, new)
    if np.any(volumes == 0):
        return best
    signs = np.sign(volumes)
    if (opposite and signs[0] == signs[1]) or (not opposite and np.any(signs != signs[0])):
        return best
    new = np.where((volumes < 0)[:, None], new[:, [1, 0, 2, 3]], new)
    total = tet_volumes(mesh.points, mesh.tets[old]).sum()
    if abs(np.abs(volumes).sum() - total) > _TILE * total:
        return best
    probe = np.arange(mesh.count, mesh.count + len(new))  # spare rows, not alive
    mesh.tets[probe] = new
    score = mesh.scores(probe).min()
    old_score = mesh.scores(old).min()
    if score > old_score * (1 + _GAIN) + _GAIN and (best is None or score > best[0]):
        return score, old, new
    return best
