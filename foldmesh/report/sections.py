"""Page sections shared by the single-mesh report and the TetGen / TetWild comparison.

Each function takes one or more meshes' facts (:func:`foldmesh.report.facts.mesh_facts`)
keyed by a label and returns HTML.
"""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.report import html
from foldmesh.report.facts import METRICS
from foldmesh.report.plots import quality_histograms
from foldmesh.report.render import VIEWS, render_views

__all__ = ["quality_section", "histogram_section", "views_section", "render_all"]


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


def render_all(meshes: dict[str, TetMesh], quality: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, bytes]]:
    """The rendered views of every mesh with shared colour ranges: label -> view -> PNG.

    Parameters
    ----------
    meshes : dict
        Label -> mesh.
    quality : dict
        Label -> :func:`~foldmesh.report.facts.quality_arrays` of that mesh.
    """
    ids = np.concatenate([m.material_ids for m in meshes.values()])
    inner = np.concatenate([m.facet_markers[np.all(m.face_tets >= 0, axis=1)] for m in meshes.values()])
    id_range = (int(ids.min()), int(ids.max()))
    marker_range = (int(inner.min()), int(inner.max())) if len(inner) else None
    return {name: render_views(m, min_dihedral=quality[name]["min_dihedral_deg"], id_range=id_range,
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
