"""Local repair of the tetrahedra that miss a quality bound: smoothing and collapse of free vertices.

MMG removes the slivers TetGen leaves next to preserved facets, but measures
quality its own way: it leaves caps (a free vertex close to a face, radius-edge
ratio up to ~7) that a radius-edge bound forbids.  This pass works on the
tetrahedra whose score ``min(min dihedral / bound, radius-edge bound / ratio)``
is below 1, and only moves or removes free vertices (not on a marked surface,
not a PLC vertex, not a well node), so no surface triangle, interface or well
edge changes:

* smoothing: the vertex moves towards the centroid of its neighbours, or
  towards the apex that would make its worst tetrahedron regular;
* collapse: the vertex is merged into one of its neighbours (the tetrahedra
  holding both vanish, the others take the neighbour in its place).

A move is kept only when every tetrahedron around the vertex stays positive
and the worst score around it rises, so the pass never makes the mesh worse
and the volume of every compartment is unchanged (its tetrahedra still tile
the same star).  The loop runs over the few bad tetrahedra only (hundreds in
~10^5), each step on the ~20 tetrahedra around one vertex.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["tet_scores", "improve_tets", "REPAIR_RADIUS_EDGE"]

#: Radius-edge ratio the repair settles for when ``max_radius_edge`` asks for less: TetGen's own bound (1.2 by
#: default) holds only away from the preserved facets (TetGen's own meshes reach 1.8-2.1 next to them), and
#: aiming below 2 next to them trades dihedral angles for ratio.  The bound asked for is still reported.
REPAIR_RADIUS_EDGE = 2.0

#: Relative gain of the worst score around a vertex below which a move is not worth it (round-off of the scores).
_GAIN = 1e-9
#: Fractions of the way towards a smoothing target that are tried, longest first.
_STEPS = (1.0, 0.5, 0.25)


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


class _Star:
    """Vertex -> alive tetrahedra around it, from a CSR table plus the stars that moves rewrote."""

    def __init__(self, tets: np.ndarray, n: int):
        flat = tets.ravel()
        order = np.argsort(flat, kind="stable")
        self.owner = order // 4
        self.start = np.searchsorted(flat[order], np.arange(n + 1))
        self.rewritten: dict[int, np.ndarray] = {}

    def __call__(self, v: int, alive: np.ndarray) -> np.ndarray:
        ids = self.rewritten.get(v)
        if ids is None:
            ids = self.owner[self.start[v]:self.start[v + 1]]
        return ids[alive[ids]]


def improve_tets(points: np.ndarray, tets: np.ndarray, free: np.ndarray, *, min_dihedral: float,
                 max_radius_edge: float, passes: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smooth and collapse free vertices of the tetrahedra that miss a bound.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
        Positively oriented.
    free : (n,) bool
        Vertices that may move or vanish.
    min_dihedral, max_radius_edge : float
        The bounds, degrees and ratio (the ratio aimed at is at least :data:`REPAIR_RADIUS_EDGE`).
    passes : int
        Sweeps over the bad tetrahedra.

    Returns
    -------
    points : (n, 3) float
        Moved free vertices; collapsed ones stay, unused.
    tets : (m', 4) int
        Without the tetrahedra that collapses removed, in their original order.
    kept : (m',) int
        Index of each output tetrahedron in the input (for its attributes).
    """
    points = np.ascontiguousarray(points, dtype=np.float64).copy()
    tets = np.ascontiguousarray(tets, dtype=np.int64).copy()
    alive = np.ones(len(tets), dtype=bool)
    star = _Star(tets, len(points))

    max_radius_edge = max(max_radius_edge, REPAIR_RADIUS_EDGE)

    def scores(ids):
        return _scores(points, tets, ids, min_dihedral, max_radius_edge)

    for _ in range(passes):
        score = scores(np.arange(len(tets)))
        bad = np.flatnonzero(alive & (score < 1.0))
        changed = False
        for t in bad[np.argsort(score[bad], kind="stable")].tolist():
            if not alive[t]:
                continue
            for v in tets[t][free[tets[t]]].tolist():
                if _smooth(points, tets, star(v, alive), v, scores) or _collapse(tets, alive, star, v, scores):
                    changed = True
                    break
        if not changed:
            break
    kept = np.flatnonzero(alive)
    return points, tets[kept], kept


def _smooth(points, tets, ids, v, scores) -> bool:
    """Move ``v`` towards the centroid of its neighbours or the ideal apex of its worst tet, if that helps."""
    if len(ids) == 0:
        return False
    old = scores(ids)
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
            new = scores(ids).min()
            if new > best_score:
                best, best_score = points[v].copy(), new
    points[v] = here if best is None else best
    return best is not None


def _collapse(tets, alive, star, v, scores) -> bool:
    """Merge ``v`` into the neighbour that leaves the best tetrahedra around it, if that beats the old ones."""
    ids = star(v, alive)
    if len(ids) == 0:
        return False
    worst = scores(ids).min()
    ring = np.unique(tets[ids])
    best_u, best_score = -1, worst * (1 + _GAIN) + _GAIN
    saved = tets[ids].copy()
    for u in ring[ring != v].tolist():
        keep = ~np.any(saved == u, axis=1)
        if not keep.any():
            continue
        tets[ids] = np.where(saved == v, u, saved)
        new = scores(ids[keep]).min()
        tets[ids] = saved
        if new > best_score:
            best_u, best_score = u, new
    if best_u < 0:
        return False
    gone = np.any(saved == best_u, axis=1)
    tets[ids] = np.where(saved == v, best_u, saved)
    alive[ids[gone]] = False
    star.rewritten[best_u] = np.unique(np.concatenate([star(best_u, alive), ids[~gone]]))
    star.rewritten[v] = ids[:0]
    return True
