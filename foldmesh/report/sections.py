"""Page sections shared by the single-mesh report and the TetGen / TetWild comparison.

Each function takes one or more meshes' facts (:func:`foldmesh.report.facts.mesh_facts`)
keyed by a label and returns HTML.  Every table names the unit of each number
in its header and says what it shows in its caption; every picture has a
caption and, where colours carry meaning, a legend.
"""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.report import html
from foldmesh.report.facts import METRICS
from foldmesh.report.plots import material_colors, misfit_histograms, quality_histograms, surface_colors
from foldmesh.report.render import VIEWS, render_all_views

__all__ = ["quality_section", "histogram_section", "views_section", "render_all", "colors_of", "legend_items",
           "misfit_section", "fit_section", "bounds_section", "interactive_section", "UNIT_NOTE"]

UNIT_NOTE = "Lengths are in model units, metres (m); areas in m², volumes in m³, angles in degrees (°); "
UNIT_NOTE += "(–) marks a dimensionless ratio."


def colors_of(meshes: dict[str, TetMesh]) -> tuple[dict[int, str], dict[int, str]]:
    """Material and surface colours shared by every mesh of a page."""
    ids = np.concatenate([m.material_ids for m in meshes.values()])
    markers = np.concatenate([m.facet_markers for m in meshes.values()])
    return material_colors(ids.tolist()), surface_colors(markers.tolist())


def legend_items(colors: dict[int, str], names: dict[int, str], kind: str) -> list[tuple[str, str]]:
    """(colour, label) pairs for :func:`foldmesh.report.html.legend`."""
    return [(c, f"{kind} {k}: {names.get(k, f'{kind}_{k}')}") for k, c in sorted(colors.items())]


def quality_section(facts: dict[str, dict]) -> str:
    """Quality statistics of every mesh: one row per mesh and metric."""
    rows = []
    for metric, (label, _, _) in METRICS.items():
        unit = label.rsplit("(", 1)[1].rstrip(")")
        for name, f in facts.items():
            s = f["quality"][metric]
            rows.append([label.rsplit(" (", 1)[0], name, unit, s["min"], s["mean"], s["p99"], s["max"]])
    note = ("Radius-edge ratio: circumradius over shortest edge (regular tetrahedron 0.612); minimum dihedral "
            "angle (regular 70.5°); aspect ratio: longest edge over 2 sqrt(6) times the inradius (regular 1). "
            "Computed on every tetrahedron of the full mesh.")
    header = ["metric", "mesh", "unit", "min (unit)", "mean (unit)", "p99 (unit)", "max (unit)"]
    return html.section("Element quality", html.table(header, rows, caption="Element quality per mesh; each row's "
                                                                          "values are in the row's unit"), note=note)


def histogram_section(facts: dict[str, dict]) -> str:
    """The quality histograms as images."""
    images = quality_histograms(facts)
    figures = [html.image(png, f"{METRICS[m][0]}: share of tetrahedra (%) per bin; legend: one curve per mesh",
                          alt=f"histogram of {m}") for m, png in images.items()]
    return html.section("Quality distributions", '<div class="grid">' + "".join(figures) + "</div>")


def render_all(meshes: dict[str, TetMesh], quality: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, bytes]]:
    """The rendered views of every mesh with shared colours: label -> view -> PNG.

    Parameters
    ----------
    meshes : dict
        Label -> mesh.
    quality : dict
        Label -> :func:`~foldmesh.report.facts.quality_arrays` of that mesh.
    """
    mats, surfs = colors_of(meshes)
    return render_all_views(meshes, quality, material_colors=mats, surface_colors=surfs)


def views_section(views: dict[str, dict[str, bytes]], meshes: dict[str, TetMesh], material_names: dict[int, str],
                  surface_names: dict[int, str]) -> str:
    """For each view, every mesh's picture side by side, with the colour legend of materials and surfaces."""
    mats, surfs = colors_of(meshes)
    inner = {int(k) for m in meshes.values() for k in m.facet_markers[np.all(m.face_tets >= 0, axis=1)].tolist()}
    keys = html.legend(legend_items(mats, material_names, "material"), title="Materials (left, exterior, worst)")
    keys += html.legend(legend_items({k: c for k, c in surfs.items() if k in inner}, surface_names, "surface"),
                        title="Internal surfaces (right panel of the clipped view)")
    parts = []
    for key, caption in VIEWS.items():
        figures = [html.image(v[key], f"{name}: {caption}", alt=f"{name} {key} view") for name, v in views.items()]
        # The clipped view holds two panels: one picture per row.
        parts.append(f'<div class="grid{" wide" if key == "clipped" else ""}">' + "".join(figures) + "</div>")
    lo = np.min([m.points.min(axis=0) for m in meshes.values()], axis=0)
    hi = np.max([m.points.max(axis=0) for m in meshes.values()], axis=0)
    extent = ", ".join(f"{a} {lo[k]:.7g} … {hi[k]:.7g} m" for k, a in enumerate("xyz"))
    note = (f"Static pictures from one camera (+x to the right, +z up; the axes marker shows the directions); "
            f"the mesh spans {extent}. The interactive view above has scaled axes.")
    return html.section("Rendered views", keys, *parts, note=note)


def misfit_section(misfits: dict[str, dict[int, dict]], names: dict[int, str], colors: dict[int, str],
                   missing: dict[str, str]) -> str:
    """Distance of each surface's input points to the meshed surface: table and histogram."""
    rows = []
    for label, misfit in misfits.items():
        for marker, f in misfit.items():
            rows.append([names.get(marker, str(marker)), html.swatch(colors.get(marker, "#888")), label, f["points"],
                         f["inside"], f["rms"], f["p99"], f["max"]])
    header = ["surface", "colour", "mesh", "input points (count)", "inside the domain (count)", "rms (m)",
              "p99 (m)", "max (m)"]
    parts = [html.table(header, rows, caption="Data misfit: distance from each input point inside the domain to "
                                              "its surface's triangles in the full mesh")]
    if rows:
        legend = "; legend: one curve per surface, coloured as in the table"
        parts.append(html.image(misfit_histograms(misfits, names, colors),
                                "Histogram of the data misfit (m), share of input points (%) per bin" + legend,
                                alt="misfit histogram"))
    note = "Noisy clouds are fitted, not interpolated: the misfit of noisy data is about the noise level."
    if missing:
        note += " Not shown: " + "; ".join(f"{n} ({why})" for n, why in missing.items()) + "."
    return html.section("Data misfit", *parts, note=note)


def fit_section(summary: dict) -> str:
    """How each surface was fitted (smoothing, misfit to the fit and to the mesh) and what the column changed."""
    rows = []
    for s in summary.get("surfaces", []):
        if "smoothing" not in s and "misfit" not in s:
            continue
        smoothing, fit, mesh = s.get("smoothing", {}), s.get("fit_misfit", {}), s.get("misfit", {})
        rows.append([s["name"], str(smoothing.get("requested", "")), smoothing.get("used", ""), fit.get("rms", ""),
                     fit.get("max", ""), mesh.get("rms", ""), mesh.get("p99", ""), mesh.get("max", ""),
                     str(mesh.get("where", ""))])
    header = ["surface", "smoothing asked (number or auto)", "smoothing used (unit-scaled data)", "fit rms (m)",
              "fit max (m)", "mesh rms (m)",
              "mesh p99 (m)", "mesh max (m)", "worst point (x, y, z, m)"]
    parts = [html.table(header, rows, caption="Fit of each surface: smoothing (\"auto\": chosen by generalized "
                                              "cross-validation), the data's misfit to the fitted spline, and their "
                                              "distance to the meshed surface (summary.json)")]
    column = summary.get("stratigraphy") or {}
    changes = [[c["horizon"], c["against"], c["relation"], c["area"], c["percent"], str(c.get("where"))]
               for c in column.get("changes", [])]
    if changes:
        parts.append(html.table(["horizon", "ends against", "relation", "area cut away (m²)", "of the horizon (%)",
                                 "centre (x, y, z, m)"], changes,
                                caption="Stratigraphic column: where a horizon now ends against another"))
    order = " > ".join(column.get("order", []))
    note = (f"Stratigraphic order, youngest first ({'inferred from the data' if column.get('order_inferred') else 'given'}"
            f"): {order}." if order else "No horizon in a stratigraphic column.")
    return html.section("Fits and stratigraphic column", *parts, note=note)


def bounds_section(bounds: dict[str, list[dict]]) -> str:
    """The quality bounds asked for against what each mesh measures; a missed bound is flagged."""
    rows, classes = [], []
    for label, entries in bounds.items():
        for b in entries:
            rows.append([b["bound"], label, b["unit"], b["asked"], b["measured"], b["worse"],
                         "met" if b["met"] else "MISSED"])
            classes.append(["text", "text", "text", "", "", "", "pass" if b["met"] else "fail"])
    missed = any(not b["met"] for entries in bounds.values() for b in entries)
    note = ("TetGen keeps every surface triangle (no Steiner points on surfaces): the tetrahedra next to them "
            "cannot always reach the radius-edge bound, and leave slivers." if missed else None)
    header = ["bound", "mesh", "unit", "asked (unit)", "measured (unit)", "elements past it (count)", "verdict"]
    table = html.table(header, rows, classes=classes, caption="Quality bounds of [mesh] asked vs met on the full "
                                                              "mesh; values in the row's unit")
    return html.section("Quality bounds: asked vs met", table, note=note)


def interactive_section(parts: list[str], notes: list[str]) -> str:
    """The interactive 3D views (plotly ``<div>`` s) with what they draw."""
    note = ("Drag to rotate, scroll to zoom, click a legend entry to hide or show a material, surface, input "
            "cloud or the worst elements; the slider clips the materials at a plane of constant y. It works "
            "offline, from this file alone. " + " ".join(notes))
    return html.section("Interactive 3D view", *parts, note=note)
