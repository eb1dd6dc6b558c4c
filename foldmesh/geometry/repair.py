"""Kernels of the local mesh repair: tetrahedron scores against quality bounds, signed volumes, and the score
of replacing some tetrahedra by others (:mod:`foldmesh.volume.improve` makes the moves)."""

from __future__ import annotations

import numba
import numpy as np

from foldmesh.geometry.jit import njit

__all__ = ["tet_scores", "score_tets", "signed_volumes", "replacement_score", "best_replacement", "TILE"]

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


@njit(error_model="numpy")
def score_tets(points, tets, ids, min_dihedral, max_radius_edge):  # pragma: no cover - compiled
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

