"""Kernels of the local mesh repair: tetrahedron scores against quality bounds, signed volumes, and the score
of replacing some tetrahedra by others (:mod:`foldmesh.volume.improve` makes the moves)."""

from __future__ import annotations

import numba
import numpy as np

from foldmesh.geometry.jit import njit

__all__ = ["tet_scores", "score_tets", "signed_volumes", "replacement_score", "best_replacement", "star_cavity",
           "star_search", "compass_search", "TILE"]

#: Relative difference (to the old tetrahedra's volume) above which a flip's new tetrahedra do not tile the same
#: region (they overlap or leave a gap); a valid flip differs by round-off (~1e-15).
TILE = 1e-9


def tet_scores(points: np.ndarray, tets: np.ndarray, *, min_dihedral: float, max_radius_edge: float) -> np.ndarray:
    """``min(min dihedral / min_dihedral, max_radius_edge / radius-edge)`` per tetrahedron; >= 1 meets both bounds.

    Non-positive tetrahedra score ``-inf``.
    """
    tets = np.ascontiguousarray(tets, dtype=np.int64)
    return score_tets(np.ascontiguousarray(points, dtype=np.float64), tets, np.arange(len(tets)),
                      float(min_dihedral), float(max_radius_edge))


@numba.njit(cache=True, error_model="numpy")
def _cross(ax, ay, az, bx, by, bz):  # pragma: no cover - compiled
    # Not registered for the cache check: it is only ever compiled into the kernels below.
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@numba.njit(cache=True, error_model="numpy")
def _tet_score(points, t0, t1, t2, t3, min_dihedral, max_radius_edge, normals):  # pragma: no cover - compiled
    # The score of the tetrahedron (t0, t1, t2, t3) (see :func:`tet_scores`), ``normals`` a (4, 3) scratch array;
    # only compiled into the kernels below.
    t = (t0, t1, t2, t3)
    faces = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))
    other = ((2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1))
    x0, y0, z0 = points[t0, 0], points[t0, 1], points[t0, 2]
    ax, ay, az = points[t1, 0] - x0, points[t1, 1] - y0, points[t1, 2] - z0
    bx, by, bz = points[t2, 0] - x0, points[t2, 1] - y0, points[t2, 2] - z0
    cx, cy, cz = points[t3, 0] - x0, points[t3, 1] - y0, points[t3, 2] - z0
    bcx, bcy, bcz = _cross(bx, by, bz, cx, cy, cz)
    det = ax * bcx + ay * bcy + az * bcz
    if not det > 0:
        return -np.inf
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
    return min(smallest / min_dihedral, max_radius_edge / ratio)


@njit(error_model="numpy")
def score_tets(points, tets, ids, min_dihedral, max_radius_edge):  # pragma: no cover - compiled
    """Scores of ``tets[ids]`` (see :func:`tet_scores`)."""
    out = np.empty(len(ids))
    normals = np.empty((4, 3))
    for k in range(len(ids)):
        t = tets[ids[k]]
        out[k] = _tet_score(points, t[0], t[1], t[2], t[3], min_dihedral, max_radius_edge, normals)
    return out


@njit
def signed_volumes(points, tets):  # pragma: no cover - compiled
    """Signed volumes of ``tets``."""
    out = np.empty(len(tets))
    for k in range(len(tets)):
        a, b, c, d = tets[k]
        ax, ay, az = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
        bx, by, bz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
        cx, cy, cz = points[d, 0] - points[a, 0], points[d, 1] - points[a, 1], points[d, 2] - points[a, 2]
        out[k] = (ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)) / 6.0
    return out


@njit
def replacement_score(points, old, new, groups, min_dihedral, max_radius_edge):  # pragma: no cover - compiled
    """Worst score of ``new`` (reoriented in place to positive) if it tiles the region of ``old`` with the signs
    ``groups`` asks for (see :func:`foldmesh.volume.improve.improve_tets`); ``-inf`` otherwise."""
    volumes = signed_volumes(points, new)
    reference = 0.0
    total_new = 0.0
    for k in range(len(new)):
        if volumes[k] == 0.0:
            return -np.inf
        sign = np.sign(volumes[k]) * (-1.0 if groups[k] == 1 else 1.0)
        if k == 0:
            reference = sign
        elif sign != reference:
            return -np.inf
        total_new += abs(volumes[k])
        if volumes[k] < 0:
            new[k, 0], new[k, 1] = new[k, 1], new[k, 0]
    total = signed_volumes(points, old).sum()
    if abs(total_new - total) > TILE * total:
        return -np.inf
    return score_tets(points, new, np.arange(len(new)), min_dihedral, max_radius_edge).min()


@njit
def best_replacement(points, old, candidates, groups, min_dihedral, max_radius_edge):  # pragma: no cover - compiled
    """Index and worst score of the best of ``candidates`` (each reoriented in place) that tiles ``old``; -1 if
    none does."""
    best, best_score = -1, -np.inf
    for k in range(len(candidates)):
        score = replacement_score(points, old, candidates[k], groups, min_dihedral, max_radius_edge)
        if score > best_score:
            best, best_score = k, score
    return best, best_score




@njit(error_model="numpy")
def star_cavity(points, tets, adj, free, v, target, most, min_dihedral, max_radius_edge,
                inside):  # pragma: no cover - compiled
    """Grow the cavity that vertex ``v`` (at ``points[v]``) replaces when it is joined to the cavity's boundary faces.

    ``tets`` (L, 4) are the tetrahedra the cavity may take (row 0 is where it starts), ``adj`` (L, 4) the row of the
    one across face k (face k opposite corner k, outward) or -1 where the cavity may not grow (a marked triangle,
    another compartment, the hull, the end of ``tets``).  While the worst new tetrahedron (``v`` joined to a
    boundary face) scores below ``target`` and its face can be crossed, the tetrahedron behind that face joins, at
    most ``most`` in all.  ``inside`` (L,) receives the cavity.  Returns the worst score of the new tetrahedra:
    ``-inf`` if one of them is not positive (``v`` does not see the whole boundary) or a corner that is not ``free``
    would vanish (no boundary face holds it).
    """
    faces = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))
    count = len(tets)
    inside[:] = False
    inside[0] = True
    members = np.empty(count, np.int64)
    members[0] = 0
    size = 1
    cache = np.full((count, 4), np.nan)
    normals = np.empty((4, 3))
    while True:
        worst, grow, grow_score = np.inf, -1, np.inf
        for m in range(size):
            u = members[m]
            for k in range(4):
                o = adj[u, k]
                if o >= 0 and inside[o]:
                    continue
                score = cache[u, k]
                if np.isnan(score):
                    f = faces[k]
                    score = _tet_score(points, v, tets[u, f[0]], tets[u, f[1]], tets[u, f[2]], min_dihedral,
                                       max_radius_edge, normals)
                    cache[u, k] = score
                worst = min(worst, score)
                if o >= 0 and score < target and score < grow_score:
                    grow, grow_score = 4 * u + k, score
        if grow < 0 or size >= most:
            break
        o = adj[grow // 4, grow % 4]
        inside[o] = True
        members[size] = o
        size += 1
    if not worst > -np.inf:
        return worst
    for m in range(size):  # every corner of the cavity is on a boundary face, or free (it vanishes)
        for i in range(4):
            x = tets[members[m], i]
            if free[x]:
                continue
            held = False
            for n in range(size):
                u = members[n]
                for k in range(4):
                    o = adj[u, k]
                    if (o < 0 or not inside[o]) and tets[u, k] != x and (tets[u, 0] == x or tets[u, 1] == x
                                                                        or tets[u, 2] == x or tets[u, 3] == x):
                        held = True
                        break
                if held:
                    break
            if not held:
                return -np.inf
    return worst


@njit(error_model="numpy")
def compass_search(points, tets, ids, v, centre, best_score, spacing, fractions, rounds, min_dihedral,
                   max_radius_edge):  # pragma: no cover - compiled
    """Compass search for vertex ``v`` from ``centre``: steps of ``fractions`` times ``spacing`` along +-x, y, z (at
    most ``rounds`` successful ones per size), each kept when the worst score of ``tets[ids]`` beats the best so
    far.  Returns (found, position, score): whether a position beat ``best_score``; leaves ``points[v]`` anywhere."""
    directions = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0),
                  (0.0, 0.0, -1.0))
    normals = np.empty((4, 3))
    here = centre.copy()
    found = False
    for fraction in fractions:
        step = fraction * spacing
        moved, done = True, 0
        while moved and done < rounds:
            moved, done = False, done + 1
            for d in directions:
                for i in range(3):
                    points[v, i] = here[i] + step * d[i]
                worst = np.inf
                for k in range(len(ids)):
                    t = tets[ids[k]]
                    worst = min(worst, _tet_score(points, t[0], t[1], t[2], t[3], min_dihedral, max_radius_edge,
                                                  normals))
                if worst > best_score:
                    best_score, moved, found = worst, True, True
                    for i in range(3):
                        here[i] = points[v, i]
    return found, here, best_score


@njit(error_model="numpy")
def star_search(points, tets, adj, free, v, target, most, min_dihedral, max_radius_edge, inside, centre,
                best_score, spacing, fractions, rounds):  # pragma: no cover - compiled
    """:func:`compass_search` for a star insertion: the score at each position is :func:`star_cavity`'s.  Returns
    (position, score) of the best position (``centre`` if none beat ``best_score``)."""
    directions = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0),
                  (0.0, 0.0, -1.0))
    here = centre.copy()
    trial = np.empty(3)
    for fraction in fractions:
        moved, done = True, 0
        while moved and done < rounds:
            moved, done = False, done + 1
            for d in directions:
                for i in range(3):
                    trial[i] = here[i] + fraction * spacing * d[i]
                    points[v, i] = trial[i]
                value = star_cavity(points, tets, adj, free, v, target, most, min_dihedral, max_radius_edge, inside)
                if value > best_score:
                    best_score, moved = value, True
                    here[:] = trial
    return here, best_score
