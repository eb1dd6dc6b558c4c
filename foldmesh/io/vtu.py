"""VTU files of a tetrahedral mesh: ``mesh.vtu``, ``surfaces.vtu``, ``wells.vtu``, and the grid they are made of.

pyvista is imported on first use.
"""

from __future__ import annotations

import numpy as np

__all__ = ["unstructured_grid", "save_xml", "write_mesh_vtu", "write_surfaces_vtu", "write_wells_vtu",
           "VTK_TETRA", "VTK_TRIANGLE", "VTK_LINE"]

VTK_TETRA = 10
VTK_TRIANGLE = 5
VTK_LINE = 3
#: zlib level of the binary VTK XML files: 1 writes a 1 M-tet mesh.vtu in 1.1 s instead of 1.6 s (VTK's default
#: level 5) for 4 % more bytes; every zlib reader (VTK, ParaView, meshio, OpenGeoSys) reads any level.
ZLIB_LEVEL = 1


def save_xml(grid, path) -> None:
    """Write a pyvista UnstructuredGrid (``.vtu``) or PolyData (``.vtp``) as binary, zlib-compressed VTK XML."""
    import pyvista as pv

    kind = pv.XMLPolyDataWriter if isinstance(grid, pv.PolyData) else pv.XMLUnstructuredGridWriter
    writer = kind(str(path), grid)
    writer.data_format = "binary"
    writer.compression = "zlib"
    writer.writer.SetCompressionLevel(ZLIB_LEVEL)
    writer.write()


def unstructured_grid(points: np.ndarray, cells: np.ndarray, cell_type: int):
    """A pyvista UnstructuredGrid of (c, k) cells of one VTK ``cell_type`` on (n, 3) points."""
    import pyvista as pv

    n = cells.shape[1]
    connectivity = np.hstack([np.full((len(cells), 1), n), cells]).astype(np.int64).ravel()
    return pv.UnstructuredGrid(connectivity, np.full(len(cells), cell_type, dtype=np.uint8), points)


def _names_field(grid, key: str, mapping: dict[int, str]) -> None:
    # One int32 field array per name ("Material:Reservoir" = [2]): string arrays
    # would be neater, but meshio cannot read VTU files that contain them.
    for ident, name in sorted(mapping.items()):
        grid.field_data[f"{key}:{name}"] = np.array([ident], dtype=np.int32)


def write_mesh_vtu(path, points, tets, material_ids, material_names: dict[int, str]) -> None:
    """Tetrahedra with the int32 cell array ``MaterialIDs`` (as OpenGeoSys reads it)."""
    grid = unstructured_grid(points, tets, VTK_TETRA)
    grid.cell_data["MaterialIDs"] = np.asarray(material_ids, dtype=np.int32)
    _names_field(grid, "Material", material_names)
    save_xml(grid, path)


def write_surfaces_vtu(path, points, faces, facet_markers, face_tets, surface_names: dict[int, str]) -> None:
    """Marked triangles with ``FacetMarkers`` (int32) and ``bulk_element_ids`` (uint64, adjacent tet).

    ``opposite_element_ids`` (int64) holds the tetrahedron on the other side of
    an internal face, -1 on the domain boundary.
    """
    face_tets = np.asarray(face_tets, dtype=np.int64)
    first = np.where(face_tets[:, 0] >= 0, face_tets[:, 0], face_tets[:, 1])
    other = np.where(face_tets[:, 0] >= 0, face_tets[:, 1], -1)
    grid = unstructured_grid(points, faces, VTK_TRIANGLE)
    grid.cell_data["FacetMarkers"] = np.asarray(facet_markers, dtype=np.int32)
    grid.cell_data["bulk_element_ids"] = first.astype(np.uint64)
    grid.cell_data["opposite_element_ids"] = other
    _names_field(grid, "Surface", surface_names)
    save_xml(grid, path)


def write_wells_vtu(path, points, segments: dict[str, np.ndarray]) -> None:
    """Well segments as lines on the mesh nodes: cell array ``WellIDs`` (int32, 0.. in order).

    The points are all mesh nodes, so a line's point ids are mesh node ids;
    field data ``Well:<name>`` = ``[id]`` names them.
    """
    names = list(segments)
    cells = np.vstack([segments[n] for n in names])
    ids = np.concatenate([np.full(len(segments[n]), k, dtype=np.int32) for k, n in enumerate(names)])
    grid = unstructured_grid(points, cells, VTK_LINE)
    grid.cell_data["WellIDs"] = ids
    _names_field(grid, "Well", dict(enumerate(names)))
    save_xml(grid, path)
