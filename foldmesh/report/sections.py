"""Page sections shared by the single-mesh report and the TetGen / TetWild comparison.

Each function takes one or more meshes' facts (:func:`foldmesh.report.facts.mesh_facts`)
keyed by a label and returns HTML.
"""

from __future__ import annotations

import numpy as np

from foldmesh.report import html
from foldmesh.report.facts import METRICS, quality_arrays
from foldmesh.report.plots import quality_histograms
from foldmesh.report.render import VIEWS, render_views

__all__ = ["MeshData", "quality_section", "histogram_section", "views_section", "render_all"]


class MeshData:
    """One mesh's arrays and names, with its quality measures computed once.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
    material_ids : (m,) int
    faces : (k, 3) int
    facet_markers : (k,) int
    face_tets : (k, 2) int
        -1 where no tetrahedron.
    material_names, surface_names : dict
    """

    def __init__(self, points, tets, material_ids, faces, facet_markers, face_tets, material_names, surface_names):
        self.points = np.asarray(points, dtype=float)
        self.tets = np.asarray(tets, dtype=np.int64)
        self.material_ids = np.asarray(material_ids, dtype=np.int64)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.facet_markers = np.asarray(facet_markers, dtype=np.int64)
        self.face_tets = np.asarray(face_tets, dtype=np.int64)
        self.material_names = dict(material_names)
        self.surface_names = dict(surface_names)
        self.quality = quality_arrays(self.points, self.tets)

    @classmethod
    def from_result(cls, result) -> "MeshData":
        """From a :class:`foldmesh.pipeline.MeshResult`."""
        return cls(result.points, result.tets, result.material_ids, result.faces, result.facet_markers,
                   result.face_tets, {m["material_id"]: m["name"] for m in result.materials}, result.surface_names)

    @property
    def internal(self) -> np.ndarray:
        """(k,) bool: faces with a tetrahedron on both sides."""
        return np.all(self.face_tets >= 0, axis=1)


def quality_section(facts: dict[str, dict]) -> str:
    """Quality statistics of every mesh: one row per mesh and metric."""
    rows = []
    for metric, (label, _, _) in METRICS.items():
        for name, f in facts.items():
            s = f["quality"][metric]
            rows.append([label, name, s["min"], s["mean"], s["p99"], s["max"]])
    note = ("Radius-edge ratio: circumradius over shortest edge (regular tetrahedron 0.612); minimum dihedral "
            "angle (regular 70.5 deg); aspect ratio: longest edge over 2 sqrt(6) times the inradius (regular 1).")
    return html.section("Element quality", html.table(["metric", "mesh", "min", "mean", "p99", "max"], rows),
                        note=note)


def histogram_section(facts: dict[str, dict]) -> str:
    """The quality histograms as images."""
    images = quality_histograms(facts)
    figures = [html.image(png, f"{METRICS[m][0]}: share of tetrahedra per bin", alt=f"histogram of {m}")
               for m, png in images.items()]
    return html.section("Quality distributions", '<div class="grid">' + "".join(figures) + "</div>")


def render_all(meshes: dict[str, MeshData]) -> dict[str, dict[str, bytes]]:
    """The rendered views of every mesh with shared colour ranges: label -> view -> PNG."""
    ids = np.concatenate([m.material_ids for m in meshes.values()])
    inner = np.concatenate([m.facet_markers[m.internal] for m in meshes.values()])
    id_range = (int(ids.min()), int(ids.max()))
    marker_range = (int(inner.min()), int(inner.max())) if len(inner) else None
    return {name: render_views(m.points, m.tets, m.material_ids, m.faces, m.facet_markers, m.internal,
                               min_dihedral=m.quality["min_dihedral_deg"], id_range=id_range,
                               marker_range=marker_range)
            for name, m in meshes.items()}


def views_section(views: dict[str, dict[str, bytes]]) -> str:
    """For each view, every mesh's picture side by side."""
    parts = []
    for key, caption in VIEWS.items():
        figures = [html.image(v[key], f"{name}: {caption}", alt=f"{name} {key} view") for name, v in views.items()]
        # The clipped view holds two panels: one picture per row.
        parts.append(f'<div class="grid{" wide" if key == "clipped" else ""}">' + "".join(figures) + "</div>")
    legend = "Colours: materials by MaterialIDs (the same id has the same colour in every picture)."
    return html.section("Rendered views", *parts, note=legend)
