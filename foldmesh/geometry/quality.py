"""Element quality: radius-edge ratio, dihedral angles, volumes."""

from __future__ import annotations

import numpy as np

__all__ = ["tet_volumes", "radius_edge_ratio", "dihedral_angles", "aspect_ratio", "statistics", "quality_summary",
           "bounds_met"]

_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])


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
    dihedral = dihedral_angles(points, tets).min(axis=1)
    ratio = radius_edge_ratio(points, tets)
    out = {
        "radius_edge_ratio": statistics(ratio),
        "min_dihedral_deg": statistics(dihedral),
        "max_dihedral_deg": statistics(dihedral_angles(points, tets).max(axis=1)),
        "volume": statistics(tet_volumes(points, tets)),
    }
    if min_dihedral is not None or max_radius_edge is not None:
        out["bounds_met"] = bounds_met(dihedral, ratio, min_dihedral=min_dihedral, max_radius_edge=max_radius_edge)
    return out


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
