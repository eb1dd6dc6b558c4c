"""Rendered views of a tetrahedral mesh (pyvista off-screen) as PNG images.

Three views, all from the same camera so that two meshes of one model compare
picture by picture: the exterior coloured by material, a clipped view showing
the internal surfaces, and the worst elements highlighted.  Without an X
server VTK renders through EGL (or OSMesa); nothing opens a window.
"""

from __future__ import annotations

import io
import os
from contextlib import contextmanager

import numpy as np

from foldmesh.datatypes import TetMesh
from foldmesh.io.vtu import VTK_TETRA, VTK_TRIANGLE, unstructured_grid

__all__ = ["render_views", "render_all_views", "VIEWS"]

# view key -> caption
VIEWS = {
    "exterior": "exterior, coloured by material",
    "clipped": "left: elements behind the middle of y, by material; right: the internal surfaces, by facet "
               "marker",
    "worst": "worst elements: the 0.5 % of tetrahedra (at least 10) with the smallest minimum dihedral angle, "
             "in red inside the outline",
}

def _pyvista():
    if not os.environ.get("DISPLAY"):
        # Straight to EGL instead of first failing (and warning) on a missing X server.
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    return pv


def _png(image: np.ndarray) -> bytes:
    from matplotlib.image import imsave

    buf = io.BytesIO()
    imsave(buf, image, format="png")
    return buf.getvalue()


def _camera(plotter, bounds, elevation: float):
    lo, hi = np.asarray(bounds[::2]), np.asarray(bounds[1::2])
    center, size = 0.5 * (lo + hi), float(np.linalg.norm(hi - lo))
    direction = np.array([1.0, -1.6, elevation])
    direction /= np.linalg.norm(direction)
    plotter.camera_position = [tuple(center + 1.9 * size * direction), tuple(center), (0.0, 0.0, 1.0)]


def render_views(
    mesh: TetMesh,
    *,
    min_dihedral: np.ndarray,
    id_range: tuple[int, int] | None = None,
    marker_range: tuple[int, int] | None = None,
    window_size: tuple[int, int] = (720, 520),
    worst_fraction: float = 0.005,
    material_colors: dict[int, str] | None = None,
    surface_colors: dict[int, str] | None = None,
) -> dict[str, bytes]:
    """Render the three :data:`VIEWS` of one mesh.

    Parameters
    ----------
    mesh : TetMesh
        Its faces with a tetrahedron on both sides are the internal surfaces.
    min_dihedral : (m,) float
        Minimum dihedral angle of each tetrahedron, degrees; picks the worst elements.
    id_range, marker_range : (int, int), optional
        Colour ranges of material ids and internal facet markers, so that
        several meshes use the same colours.
    window_size : (int, int)
    worst_fraction : float
        Share of the tetrahedra shown as worst (at least 10).
    material_colors, surface_colors : dict, optional
        Material id / facet marker -> colour (the page's legend); default: tab10 / Set2.

    Returns
    -------
    dict
        View key -> PNG bytes.
    """
    pv = _pyvista()
    points, tets, material_ids, faces, facet_markers = (mesh.points, mesh.tets, mesh.material_ids, mesh.faces,
                                                        mesh.facet_markers)
    internal = np.all(mesh.face_tets >= 0, axis=1)
    # Render around the model's centre: VTK's float32 pipeline would waste digits on UTM offsets.
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    local = points - center
    grid = unstructured_grid(local, tets, VTK_TETRA)
    grid.cell_data["MaterialIDs"] = np.asarray(material_ids, dtype=np.int32)
    ids = id_range or (int(material_ids.min()), int(material_ids.max()))
    if marker_range is None:
        inner = facet_markers[internal]
        marker_range = (int(inner.min()), int(inner.max())) if len(inner) else (0, 1)
    mat_style = {"scalars": "MaterialIDs", "cmap": _categorical(material_colors, ids, "tab10"),
                 "clim": (ids[0] - 0.5, ids[1] + 0.5), "n_colors": max(ids[1] - ids[0] + 1, 2),
                 "show_scalar_bar": False}
    surf_cmap = _categorical(surface_colors, marker_range, "Set2")
    surf = unstructured_grid(local, faces[internal], VTK_TRIANGLE)
    surf.cell_data["FacetMarkers"] = np.asarray(facet_markers[internal], dtype=np.int32)
    count = min(len(tets), max(10, int(np.ceil(worst_fraction * len(tets)))))
    worst = np.argsort(min_dihedral, kind="stable")[:count]
    return {"exterior": _exterior(pv, grid, window_size, mat_style),
            "clipped": _clipped(pv, grid, surf, window_size, mat_style, marker_range, surf_cmap),
            "worst": _worst(pv, grid, window_size, worst)}


@contextmanager
def _plotter(pv, **options):
    """An off-screen plotter, closed on leaving."""
    plotter = pv.Plotter(off_screen=True, **options)
    try:
        yield plotter
    finally:
        plotter.close()


def _exterior(pv, grid, window_size, mat_style: dict) -> bytes:
    with _plotter(pv, window_size=window_size) as plotter:
        plotter.add_mesh(grid.extract_surface(algorithm="dataset_surface"), show_edges=True, edge_color="#333333",
                         line_width=0.5, **mat_style)
        _finish(plotter, grid.bounds)
        return _png(plotter.screenshot(return_img=True))


def _categorical(colors: dict[int, str] | None, ids: tuple[int, int], default: str):
    """A colour per integer in ``ids`` (inclusive) for pyvista's ``cmap``, or the named default map."""
    if not colors:
        return default
    listed = [colors.get(i, "#cccccc") for i in range(ids[0], ids[1] + 1)]
    return listed * 2 if len(listed) == 1 else listed


def _clipped(pv, grid, surf, window_size, mat_style: dict, marks: tuple[int, int], cmap) -> bytes:
    bounds = grid.bounds
    cy = 0.5 * (bounds[2] + bounds[3])
    with _plotter(pv, window_size=(2 * window_size[0], window_size[1]), shape=(1, 2), border=False) as plotter:
        back = grid.clip(normal=(0.0, 1.0, 0.0), origin=(0.0, cy, 0.0), crinkle=True, invert=False)
        if back.n_cells:
            plotter.add_mesh(back, show_edges=True, edge_color="#333333", line_width=0.4, **mat_style)
        _finish(plotter, bounds)
        plotter.subplot(0, 1)
        if surf.n_cells:
            plotter.add_mesh(surf, scalars="FacetMarkers", cmap=cmap, clim=(marks[0] - 0.5, marks[1] + 0.5),
                             n_colors=max(marks[1] - marks[0] + 1, 2), show_edges=True, edge_color="#555555",
                             line_width=0.3, show_scalar_bar=False)
        plotter.add_mesh(grid.outline(), color="black")
        _finish(plotter, bounds, elevation=0.35)
        return _png(plotter.screenshot(return_img=True))


def _worst(pv, grid, window_size, worst: np.ndarray) -> bytes:
    with _plotter(pv, window_size=window_size) as plotter:
        plotter.add_mesh(grid.extract_surface(algorithm="dataset_surface"), color="#bbbbbb", opacity=0.12)
        plotter.add_mesh(grid.outline(), color="black")
        plotter.add_mesh(grid.extract_cells(worst), color="#d62728", show_edges=True, edge_color="black")
        _finish(plotter, grid.bounds)
        return _png(plotter.screenshot(return_img=True))


def _finish(plotter, bounds, elevation: float = 0.9) -> None:
    plotter.set_background("white")
    plotter.add_axes(color="black")
    _camera(plotter, bounds, elevation)


def render_all_views(meshes: dict[str, TetMesh], quality: dict[str, dict[str, np.ndarray]], *,
                     material_colors: dict[int, str], surface_colors: dict[int, str]) -> dict[str, dict[str, bytes]]:
    """:func:`render_views` of every mesh with shared colours and ranges: label -> view -> PNG."""
    ids = np.concatenate([m.material_ids for m in meshes.values()])
    inner = np.concatenate([m.facet_markers[np.all(m.face_tets >= 0, axis=1)] for m in meshes.values()])
    id_range = (int(ids.min()), int(ids.max()))
    marker_range = (int(inner.min()), int(inner.max())) if len(inner) else None
    return {name: render_views(m, min_dihedral=quality[name]["min_dihedral_deg"], id_range=id_range,
                               marker_range=marker_range, material_colors=material_colors,
                               surface_colors=surface_colors)
            for name, m in meshes.items()}
