"""Element quality: radius-edge ratio, dihedral angles, volumes.

The numpy functions measure one quantity each; :func:`tet_measures` computes
the volume, radius-edge ratio and extreme dihedral angles of every
tetrahedron in one compiled pass over both cores (what summary.json needs,
at millions of tetrahedra).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from foldmesh.geometry.jit import njit

__all__ = ["triangle_areas", "signed_areas", "tet_volumes", "radius_edge_ratio", "dihedral_angles", "aspect_ratio", "statistics", "quality_summary",
           "tet_measures", "measure_quality",
           "bounds_met"]

_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])


def triangle_areas(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Areas of (m, 3) triangles on (n, 3) vertices, shape (m,)."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def signed_areas(uv: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed areas of (m, 3) triangles on (n, 2) points, shape (m,); positive counter-clockwise."""
    a, b, c = uv[triangles[:, 0]], uv[triangles[:, 1]], uv[triangles[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def tet_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes of (m, 4) tetrahedra, shape (m,); positive for TetGen's orientation."""
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def radius_edge_ratio(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Circumradius over shortest edge of each (m, 4) tetrahedron, shape (m,).

    ``sqrt(6) / 4 ~ 0.612`` for the regular tetrahedron; larger is worse.
    """
    p = points[tets]
    a = p[:, 1:] - p[:, :1]  # (m, 3, 3) edge vectors from vertex 0
    rhs = 0.5 * np.einsum("mij,mij->mi", a, a)
    det = np.linalg.det(a)
    ok = np.abs(det) > 0
    center = np.full((len(tets), 3), np.nan)
    center[ok] = np.linalg.solve(a[ok], rhs[ok][..., None])[..., 0]
    radius = np.linalg.norm(center, axis=1)
    lengths = np.linalg.norm(p[:, _EDGES[:, 1]] - p[:, _EDGES[:, 0]], axis=2)
    out = radius / lengths.min(axis=1)
    out[~ok] = np.inf
    return out


def dihedral_angles(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """The six interior dihedral angles of each tetrahedron, in degrees, shape (m, 6)."""
    p = points[tets]
    faces = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])  # face k is opposite vertex k
    normals = np.cross(p[:, faces[:, 1]] - p[:, faces[:, 0]], p[:, faces[:, 2]] - p[:, faces[:, 0]])
    normals /= np.maximum(np.linalg.norm(normals, axis=2, keepdims=True), 1e-300)
    # The edge (i, j) lies between the two faces opposite the other two vertices.
    other = np.array([[2, 3], [1, 3], [1, 2], [0, 3], [0, 2], [0, 1]])
    cos = -np.einsum("mkj,mkj->mk", normals[:, other[:, 0]], normals[:, other[:, 1]])
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def aspect_ratio(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Longest edge over ``2 sqrt(6)`` times the inradius (verdict's tet aspect ratio), shape (m,).

    1 for the regular tetrahedron, larger is worse; ``inf`` for a flat one.
    """
    p = points[tets]
    volume = np.abs(tet_volumes(points, tets))
    faces = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])
    area = 0.5 * np.linalg.norm(np.cross(p[:, faces[:, 1]] - p[:, faces[:, 0]], p[:, faces[:, 2]] - p[:, faces[:, 0]]),
                                axis=2).sum(axis=1)
    longest = np.linalg.norm(p[:, _EDGES[:, 1]] - p[:, _EDGES[:, 0]], axis=2).max(axis=1)
    with np.errstate(divide="ignore"):
        inradius = 3.0 * volume / area
        return np.where(volume > 0, longest / (2.0 * np.sqrt(6.0) * inradius), np.inf)


def statistics(values: np.ndarray) -> dict[str, float]:
    """min, mean, p99 and max of an array."""
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        return {"min": float("nan"), "mean": float("nan"), "p99": float("nan"), "max": float("nan")}
    return {"min": float(values.min()), "mean": float(values.mean()),
            "p99": float(np.percentile(values, 99)), "max": float(values.max())}


def quality_summary(points: np.ndarray, tets: np.ndarray, *, min_dihedral: float | None = None,
                    max_radius_edge: float | None = None) -> dict:
    """Quality statistics of a tetrahedral mesh, as stored in summary.json; with bounds, also ``bounds_met``."""
    return measure_quality(points, tets, min_dihedral=min_dihedral, max_radius_edge=max_radius_edge)[0]


def measure_quality(points: np.ndarray, tets: np.ndarray, *, min_dihedral: float | None = None,
                    max_radius_edge: float | None = None) -> tuple[dict, np.ndarray]:
    """The quality statistics of summary.json and the (m,) signed volumes, from one :func:`tet_measures` pass.

    With ``min_dihedral`` and/or ``max_radius_edge``, the statistics also hold ``bounds_met`` (:func:`bounds_met`).
    """
    measures = tet_measures(points, tets)
    summary = {key: statistics(measures[:, k]) for k, key in
               enumerate(("volume", "radius_edge_ratio", "min_dihedral_deg", "max_dihedral_deg"))}
    out = {key: summary[key] for key in ("radius_edge_ratio", "min_dihedral_deg", "max_dihedral_deg", "volume")}
    if min_dihedral is not None or max_radius_edge is not None:
        out["bounds_met"] = bounds_met(measures[:, 2], measures[:, 1], min_dihedral=min_dihedral,
                                       max_radius_edge=max_radius_edge)
    return out, measures[:, 0].copy()


def bounds_met(min_dihedrals: np.ndarray, ratios: np.ndarray, *, min_dihedral: float | None,
               max_radius_edge: float | None) -> dict:
    """Per bound asked: the bound, the worst value, how many tetrahedra are beyond it, and whether it is met.

    Parameters
    ----------
    min_dihedrals : (m,) float
        Smallest dihedral angle of each tetrahedron, degrees.
    ratios : (m,) float
        Radius-edge ratio of each tetrahedron.
    min_dihedral, max_radius_edge : float, optional
        The bounds; ``None`` is not asked.

    Returns
    -------
    dict
        ``{"min_dihedral_deg": {"bound", "worst", "beyond", "met"}, "max_radius_edge": {...}, "all_met": bool}``.
    """
    out = {}
    if min_dihedral is not None:
        worst = float(min_dihedrals.min()) if len(min_dihedrals) else float("nan")
        beyond = int(np.sum(min_dihedrals < min_dihedral))
        out["min_dihedral_deg"] = {"bound": float(min_dihedral), "worst": worst, "beyond": beyond, "met": beyond == 0}
    if max_radius_edge is not None:
        worst = float(ratios.max()) if len(ratios) else float("nan")
        beyond = int(np.sum(~(ratios <= max_radius_edge)))
        out["max_radius_edge"] = {"bound": float(max_radius_edge), "worst": worst, "beyond": beyond,
                                  "met": beyond == 0}
    out["all_met"] = all(v["met"] for v in out.values())
    return out


def tet_measures(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Per tetrahedron: signed volume, radius-edge ratio, min and max dihedral angle (degrees); shape (m, 4).

    The same quantities as :func:`tet_volumes`, :func:`radius_edge_ratio` and
    :func:`dihedral_angles` (to round-off), compiled and in parallel; a flat
    tetrahedron has radius-edge ratio ``inf``.
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    tets = np.ascontiguousarray(tets, dtype=np.int64)
    out = np.empty((len(tets), 4))
    _measures(points, tets, out)
    return out


@njit(parallel=True)
def _measures(points, tets, out):
    for t in numba.prange(tets.shape[0]):
        p = np.empty((4, 3))
        for k in range(4):
            for j in range(3):
                p[k, j] = points[tets[t, k], j]
        u0, u1, u2 = p[1, 0] - p[0, 0], p[1, 1] - p[0, 1], p[1, 2] - p[0, 2]
        v0, v1, v2 = p[2, 0] - p[0, 0], p[2, 1] - p[0, 1], p[2, 2] - p[0, 2]
        w0, w1, w2 = p[3, 0] - p[0, 0], p[3, 1] - p[0, 1], p[3, 2] - p[0, 2]
        vw0, vw1, vw2 = v1 * w2 - v2 * w1, v2 * w0 - v0 * w2, v0 * w1 - v1 * w0
        wu0, wu1, wu2 = w1 * u2 - w2 * u1, w2 * u0 - w0 * u2, w0 * u1 - w1 * u0
        uv0, uv1, uv2 = u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0
        det = u0 * vw0 + u1 * vw1 + u2 * vw2
        out[t, 0] = det / 6.0
        shortest = np.inf
        for a in range(3):
            for b in range(a + 1, 4):
                d = math.sqrt((p[b, 0] - p[a, 0]) ** 2 + (p[b, 1] - p[a, 1]) ** 2 + (p[b, 2] - p[a, 2]) ** 2)
                shortest = min(shortest, d)
        if det == 0.0:
            out[t, 1] = np.inf
        else:
            # Circumcentre relative to vertex 0 (Cramer's rule on the three perpendicular bisector planes).
            uu, vv, ww = u0 * u0 + u1 * u1 + u2 * u2, v0 * v0 + v1 * v1 + v2 * v2, w0 * w0 + w1 * w1 + w2 * w2
            c0 = (uu * vw0 + vv * wu0 + ww * uv0) / (2.0 * det)
            c1 = (uu * vw1 + vv * wu1 + ww * uv1) / (2.0 * det)
            c2 = (uu * vw2 + vv * wu2 + ww * uv2) / (2.0 * det)
            out[t, 1] = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) / shortest
        normals = np.empty((4, 3))
        for k in range(4):  # face k is opposite vertex k, as in dihedral_angles
            i, j, m = _FACES[k, 0], _FACES[k, 1], _FACES[k, 2]
            a0, a1, a2 = p[j, 0] - p[i, 0], p[j, 1] - p[i, 1], p[j, 2] - p[i, 2]
            b0, b1, b2 = p[m, 0] - p[i, 0], p[m, 1] - p[i, 1], p[m, 2] - p[i, 2]
            n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            norm = max(math.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-300)
            normals[k, 0], normals[k, 1], normals[k, 2] = n0 / norm, n1 / norm, n2 / norm
        low, high = np.inf, -np.inf
        for e in range(6):
            f, g = _OTHER[e, 0], _OTHER[e, 1]
            cos = -(normals[f, 0] * normals[g, 0] + normals[f, 1] * normals[g, 1] + normals[f, 2] * normals[g, 2])
            angle = math.degrees(math.acos(min(max(cos, -1.0), 1.0)))
            low, high = min(low, angle), max(high, angle)
        out[t, 2], out[t, 3] = low, high


_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)
_OTHER = np.array([[2, 3], [1, 3], [1, 2], [0, 3], [0, 2], [0, 1]], dtype=np.int64)
