"""The interactive 3D view of a mesh in report.html: plotly, its JavaScript inlined, so the page works offline.

One figure per mesh:

* one ``Mesh3d`` trace per material (the boundary of its tetrahedra), coloured
  as in the legend of the page, toggled from the plot's legend;
* one trace per model surface (its marked faces), hidden until switched on;
* the input points of each surface (``Scatter3d``), hidden until switched on;
* the worst elements (smallest minimum dihedral angle) in red;
* a slider through the volume: the materials keep only the tetrahedra whose
  centroid lies below a plane of constant y (a "crinkle" clip: whole
  tetrahedra, no cut faces), from the full mesh down to a tenth of it.

What is drawn is decimated to a triangle budget (the page says so); the
numbers on the page are computed on the full mesh, never on these traces.
Coordinates are drawn relative to the model's centre (WebGL works in single
precision: UTM coordinates would jitter by decimetres) and labelled with the
model's own values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foldmesh.datatypes import TetMesh

__all__ = ["scene_figure", "scene_html", "material_boundaries", "Display", "CLIP_LEVELS", "WORST_FRACTION"]

#: Fractions of the y extent kept by the clip slider's positions (1: the whole mesh).
CLIP_LEVELS = (1.0, 0.8, 0.6, 0.5, 0.4, 0.2)
#: Share of tetrahedra (at least 10) shown as the worst elements.
WORST_FRACTION = 0.005
#: Triangles drawn per clip position for all materials together, and per surface.
MATERIAL_BUDGET = 40_000
SURFACE_BUDGET = 8_000
#: Input points drawn per surface.
POINT_BUDGET = 3_000
_TET_FACES = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])


@dataclass(frozen=True)
class Display:
    """How much of the mesh the view draws: counts before and after decimation, for the page's note."""

    triangles_full: int
    triangles_drawn: int
    points_full: int
    points_drawn: int


def material_boundaries(tets: np.ndarray, material_ids: np.ndarray, keep: np.ndarray | None = None) -> dict:
    """The boundary triangles of each material's tetrahedra: material id -> (k, 3) node ids.

    A face belongs to a material's boundary when exactly one of that
    material's (kept) tetrahedra has it.
    """
    keep = np.ones(len(tets), dtype=bool) if keep is None else keep
    sel, ids = tets[keep], np.asarray(material_ids)[keep]
    faces = sel[:, _TET_FACES].reshape(-1, 3)
    owner = np.repeat(ids, 4)
    key = np.column_stack([np.sort(faces, axis=1), owner])
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    single = first[counts == 1]
    return {int(m): faces[single[owner[single] == m]] for m in np.unique(ids)}


def _decimate(points: np.ndarray, faces: np.ndarray, budget: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, triangles) of a surface with at most about ``budget`` triangles (VTK's quadric decimation)."""
    used, local = np.unique(faces, return_inverse=True)
    vertices, triangles = points[used], local.reshape(-1, 3)
    if len(triangles) <= budget:
        return vertices, triangles
    import pyvista as pv

    poly = pv.PolyData(vertices, np.column_stack([np.full(len(triangles), 3), triangles]).ravel())
    small = poly.decimate(1.0 - budget / len(triangles))
    return np.asarray(small.points, dtype=float), small.faces.reshape(-1, 4)[:, 1:]


def _mesh3d(vertices, triangles, **style):
    import plotly.graph_objects as go

    return go.Mesh3d(x=vertices[:, 0], y=vertices[:, 1], z=vertices[:, 2], i=triangles[:, 0], j=triangles[:, 1],
                     k=triangles[:, 2], flatshading=True, showlegend=True, **style)


def _ticks(lo: float, hi: float, center: float) -> dict:
    """Axis ticks at round model coordinates, placed in the centred frame."""
    from matplotlib.ticker import MaxNLocator

    values = [v for v in MaxNLocator(5).tick_values(lo, hi) if lo - 1e-9 * abs(hi - lo) <= v <= hi + 1e-9 * abs(hi - lo)]
    return {"tickvals": [v - center for v in values], "ticktext": [f"{v:.7g}" for v in values]}


def scene_figure(
    mesh: TetMesh,
    *,
    material_names: dict[int, str],
    surface_names: dict[int, str],
    material_colors: dict[int, str],
    surface_colors: dict[int, str],
    min_dihedral: np.ndarray,
    clouds: dict[int, np.ndarray] | None = None,
    title: str = "",
):
    """The interactive figure of one mesh and what it draws.

    Parameters
    ----------
    mesh : TetMesh
    material_names, surface_names : dict
        Material id / facet marker -> name.
    material_colors, surface_colors : dict
        Material id / facet marker -> CSS colour (the page's legend).
    min_dihedral : (m,) float
        Minimum dihedral angle per tetrahedron, degrees (picks the worst elements).
    clouds : dict, optional
        Facet marker -> (q, 3) input points of that surface.
    title : str

    Returns
    -------
    figure : plotly.graph_objects.Figure
    display : Display
    """
    import plotly.graph_objects as go

    points = np.asarray(mesh.points, dtype=float)
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    local = points - center
    fig = go.Figure()
    full, drawn = 0, 0
    levels = _clip_levels(mesh, local)
    first = levels[0]
    for mid in sorted(first):
        vertices, triangles = first[mid]
        fig.add_trace(_mesh3d(vertices, triangles, color=material_colors.get(mid, "#888888"),
                              name=f"material {mid}: {material_names.get(mid, f'material_{mid}')}",
                              legendgroup="materials", legendgrouptitle_text="materials (click to hide/show)",
                              hovertemplate=f"{material_names.get(mid, mid)}<extra></extra>"))
        drawn += len(triangles)
    full += sum(len(f) for f in material_boundaries(mesh.tets, mesh.material_ids).values())
    material_traces = list(range(len(fig.data)))
    for marker in sorted(np.unique(mesh.facet_markers).tolist()):
        faces = mesh.faces[mesh.facet_markers == marker]
        vertices, triangles = _decimate(local, faces, SURFACE_BUDGET)
        full, drawn = full + len(faces), drawn + len(triangles)
        fig.add_trace(_mesh3d(vertices, triangles, color=surface_colors.get(marker, "#888888"), visible="legendonly",
                              name=f"surface {marker}: {surface_names.get(marker, marker)}", legendgroup="surfaces",
                              legendgrouptitle_text="surfaces (marked faces)", opacity=0.9,
                              hovertemplate=f"{surface_names.get(marker, marker)}<extra></extra>"))
    shown, total = _add_clouds(fig, clouds or {}, center, surface_names, surface_colors)
    _add_worst(fig, local, mesh.tets, min_dihedral)
    lo, hi = points.min(axis=0), points.max(axis=0)
    axes = {f"{a}axis": {"title": {"text": f"{a} (m)"}, **_ticks(lo[k], hi[k], center[k]), "backgroundcolor": "white",
                         "showbackground": True} for k, a in enumerate("xyz")}
    fig.update_layout(
        title={"text": title}, height=640, margin={"l": 0, "r": 0, "t": 40, "b": 0},
        scene={**axes, "aspectmode": "data"},
        legend={"title": {"text": "legend"}, "groupclick": "toggleitem", "itemsizing": "constant"},
        sliders=[_slider(levels, material_traces, lo[1], hi[1])])
    return fig, Display(full, drawn, total, shown)


def _clip_levels(mesh: TetMesh, local: np.ndarray) -> list[dict]:
    """Per clip position, material id -> decimated (vertices, triangles) of the kept tetrahedra's boundary."""
    centroids_y = local[mesh.tets, 1].mean(axis=1)
    lo, hi = local[:, 1].min(), local[:, 1].max()
    out = []
    for level in CLIP_LEVELS:
        keep = centroids_y <= lo + level * (hi - lo) if level < 1 else None
        boundaries = material_boundaries(mesh.tets, mesh.material_ids, keep)
        total = max(sum(len(f) for f in boundaries.values()), 1)
        out.append({m: _decimate(local, f, max(200, int(MATERIAL_BUDGET * len(f) / total)))
                    for m, f in boundaries.items() if len(f)})
    return out


def _slider(levels: list[dict], traces: list[int], y_lo: float, y_hi: float) -> dict:
    """A slider restyling the material traces to each clip position (a material absent there draws nothing)."""
    ids = sorted(levels[0])
    empty = (np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    steps = []
    for level, shapes in zip(CLIP_LEVELS, levels):
        parts = [shapes.get(m, empty) for m in ids]
        args = {key: [v[:, col] for v, _ in parts] for col, key in enumerate("xyz")}
        args.update({key: [t[:, col] for _, t in parts] for col, key in enumerate("ijk")})
        label = "all" if level >= 1 else f"y ≤ {y_lo + level * (y_hi - y_lo):.6g} m"
        steps.append({"method": "restyle", "label": label, "args": [args, traces]})
    return {"active": 0, "steps": steps, "currentvalue": {"prefix": "clip (tetrahedra with centroid): "},
            "pad": {"t": 10}, "len": 0.9, "x": 0.05}


def _add_clouds(fig, clouds: dict, center, surface_names: dict, surface_colors: dict) -> tuple[int, int]:
    import plotly.graph_objects as go

    rng = np.random.default_rng(0)
    shown = total = 0
    for marker, cloud in sorted(clouds.items()):
        cloud = np.asarray(cloud, dtype=float)
        pick = cloud if len(cloud) <= POINT_BUDGET else cloud[np.sort(rng.choice(len(cloud), POINT_BUDGET, False))]
        shown, total = shown + len(pick), total + len(cloud)
        local = pick - center
        fig.add_trace(go.Scatter3d(x=local[:, 0], y=local[:, 1], z=local[:, 2], mode="markers", visible="legendonly",
                                   marker={"size": 2, "color": surface_colors.get(marker, "#444444")},
                                   name=f"input points: {surface_names.get(marker, marker)} ({len(cloud)})",
                                   legendgroup="inputs", legendgrouptitle_text="input data"))
    return shown, total


def _add_worst(fig, local: np.ndarray, tets: np.ndarray, min_dihedral: np.ndarray) -> None:
    count = min(len(tets), max(10, int(np.ceil(WORST_FRACTION * len(tets)))))
    worst = np.argsort(min_dihedral, kind="stable")[:count]
    faces = tets[worst][:, _TET_FACES].reshape(-1, 3)
    vertices, triangles = _decimate(local, faces, len(faces))
    bound = float(min_dihedral[worst].max()) if count else 0.0
    fig.add_trace(_mesh3d(vertices, triangles, color="#d62728", legendgroup="quality",
                          legendgrouptitle_text="quality",
                          name=f"worst {count} tetrahedra (min dihedral ≤ {bound:.3g}°)"))


def scene_html(fig, *, div_id: str, include_js: bool) -> str:
    """The figure as a ``<div>`` with its script; ``include_js`` inlines plotly.js (once per page)."""
    return fig.to_html(full_html=False, include_plotlyjs=bool(include_js), div_id=div_id, include_mathjax=False,
                       config={"displaylogo": False, "responsive": True,
                               "toImageButtonOptions": {"format": "png", "filename": div_id}})
