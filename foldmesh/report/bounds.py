"""The quality bounds the model asked for against what the mesh measures.

When ``summary.json`` already holds ``quality.bounds_met`` (written by the
meshing run), the report shows it as written; otherwise the bounds of
``[mesh]`` (``radius_edge_bound``: by default max(2, ``max_radius_edge``),
``min_angle`` of the surface triangles, ``max_volume``) are compared with the
full mesh here.  ``max_radius_edge`` itself is TetGen's refinement target, not
a bound on the final mesh.
"""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.geometry.sizing import max_tet_volume
from foldmesh.model import DEFAULT_RADIUS_EDGE_BOUND

__all__ = ["quality_bounds", "triangle_min_angles"]


def triangle_min_angles(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Smallest interior angle of each (k, 3) triangle, degrees."""
    p = points[faces]
    angles = []
    for k in range(3):
        u, v = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cos = np.einsum("ij,ij->i", u, v) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-300)
        angles.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    return np.min(angles, axis=0) if len(faces) else np.zeros(0)


def quality_bounds(options: dict, mesh: TetMesh, quality: dict[str, np.ndarray], volumes: np.ndarray,
                   written: dict | None = None) -> list[dict]:
    """One row per bound: ``bound``, ``unit``, ``asked``, ``measured``, ``met``, ``worse`` (elements past it).

    Parameters
    ----------
    options : dict
        ``summary["model"]["mesh"]``.
    mesh : TetMesh
    quality : dict
        :func:`~foldmesh.report.facts.quality_arrays` of the mesh.
    volumes : (m,) float
        Tetrahedron volumes.
    written : dict, optional
        ``summary["quality"]["bounds_met"]``: shown as written when present.
    """
    rows = []
    if written:
        # As the meshing run wrote them (foldmesh.geometry.quality.bounds_met), then the bounds it does not write.
        rows = [_written_row(_LABELS.get(name, (name, "–"))[0], value, _LABELS.get(name, (name, "–"))[1])
                for name, value in written.items() if name != "all_met"]
    ratio = options.get("radius_edge_bound")
    if ratio is None and options.get("max_radius_edge") is not None:  # a summary.json from before radius_edge_bound
        ratio = max(DEFAULT_RADIUS_EDGE_BOUND, options["max_radius_edge"])
    if ratio is not None and not (written and "max_radius_edge" in written):
        r = quality["radius_edge_ratio"]
        rows.append(_row(_LABELS["max_radius_edge"][0], "–", ratio, float(r.max()),
                         int(np.count_nonzero(r > ratio * (1 + 1e-9)))))
    angle = options.get("min_angle")
    if angle is not None and len(mesh.faces):
        a = triangle_min_angles(mesh.points, mesh.faces)
        rows.append(_row("smallest angle of the surface triangles, at least", "°", angle, float(a.min()),
                         int(np.count_nonzero(a < angle * (1 - 1e-9)))))
    volume = options.get("max_volume")
    if volume is None and options.get("refine_length"):
        volume = max_tet_volume(options["refine_length"])  # the bound the volume stage gave TetGen
    if volume is not None:
        rows.append(_row("tetrahedron volume, at most", "m³", float(volume), float(volumes.max()),
                         int(np.count_nonzero(volumes > volume * (1 + 1e-9)))))
    return rows


def _row(bound: str, unit: str, asked: float, measured: float, worse: int) -> dict:
    return {"bound": bound, "unit": unit, "asked": float(asked), "measured": float(measured), "met": worse == 0,
            "worse": worse}


#: ``quality.bounds_met`` key -> (row label, unit).
_LABELS = {"max_radius_edge": ("radius-edge ratio R / L_min of the tetrahedra, at most (radius_edge_bound)", "–"),
           "min_dihedral_deg": ("smallest dihedral angle of the tetrahedra, at least", "°")}


def _written_row(name: str, value, unit: str = "–") -> dict:
    if isinstance(value, dict):
        # The meshing run writes bound / worst / beyond / met (foldmesh.geometry.quality.bounds_met).
        return {"bound": name, "unit": str(value.get("unit", unit)), "asked": value.get("asked", value.get("bound")),
                "measured": value.get("measured", value.get("worst", value.get("value"))),
                "met": bool(value.get("met", False)),
                "worse": value.get("worse", value.get("beyond", value.get("count", "")))}
    return {"bound": name, "unit": "–", "asked": "", "measured": "", "met": bool(value), "worse": ""}
