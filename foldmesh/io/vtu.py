"""VTU files of a tetrahedral mesh: ``mesh.vtu``, ``surfaces.vtu``, ``wells.vtu``, and the grid they are made of.

The files are written by :func:`write_unstructured`: VTK XML UnstructuredGrid,
raw appended data, zlib-compressed in 1 MiB blocks on every core (VTK's own
writer base64-encodes and compresses on one thread, holding the GIL: 0.7 s
for a 1 M-tet mesh.vtu, against ~0.25 s here). Every VTK-based reader
(VTK, ParaView, pyvista, OpenGeoSys) and meshio reads them.  pyvista is
imported only for :func:`unstructured_grid` (pictures).
"""

from __future__ import annotations

import os
import zlib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["unstructured_grid", "write_unstructured", "write_mesh_vtu", "write_surfaces_vtu", "write_wells_vtu",
           "VTK_TETRA", "VTK_TRIANGLE", "VTK_LINE"]

VTK_TETRA = 10
VTK_TRIANGLE = 5
VTK_LINE = 3
#: zlib level of the VTU files: 1 writes a 1 M-tet mesh.vtu about 1.5x faster than VTK's default level 5 for 4 %
#: more bytes; every zlib reader (VTK, ParaView, meshio, OpenGeoSys) reads any level.
ZLIB_LEVEL = 1
#: Uncompressed bytes per compressed block (VTK's readers take any size; each block is compressed on its own).
BLOCK_BYTES = 1 << 20
_VTK_TYPES = {"float64": "Float64", "float32": "Float32", "int8": "Int8", "uint8": "UInt8", "int16": "Int16",
              "uint16": "UInt16", "int32": "Int32", "uint32": "UInt32", "int64": "Int64", "uint64": "UInt64"}


def write_unstructured(path, points: np.ndarray, cells: np.ndarray, cell_type: int, *, point_data=None,
                       cell_data=None, field_data=None) -> None:
    """Write an unstructured grid of one cell type as a VTK XML ``.vtu`` file (raw appended, zlib blocks).

    Parameters
    ----------
    path : path-like
    points : (n, 3) float
    cells : (c, k) int
        Point ids of each cell.
    cell_type : int
        VTK cell type (:data:`VTK_TETRA`, :data:`VTK_TRIANGLE`, :data:`VTK_LINE`).
    point_data, cell_data, field_data : dict, optional
        Name -> array (n,), (c,) or any length; written in their dtype (int32, uint64, float64, ...).
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cells = np.asarray(cells)
    count, size = cells.shape if cells.ndim == 2 else (0, 0)
    arrays = []  # (section, name, values, components)
    for name, values in (field_data or {}).items():
        arrays.append(("field", name, np.asarray(values), 1))
    for name, values in (point_data or {}).items():
        arrays.append(("point", name, np.asarray(values), 1))
    for name, values in (cell_data or {}).items():
        arrays.append(("cell", name, np.asarray(values), 1))
    arrays.append(("points", "Points", points, 3))
    arrays.append(("cells", "connectivity", cells.astype(np.int64).ravel(), 1))
    arrays.append(("cells", "offsets", np.arange(1, count + 1, dtype=np.int64) * size, 1))
    arrays.append(("cells", "types", np.full(count, cell_type, dtype=np.uint8), 1))
    raw = [np.ascontiguousarray(values, dtype=values.dtype.newbyteorder("<")).reshape(-1).view(np.uint8)
           for _, _, values, _ in arrays]
    blocks = [(k, start) for k, data in enumerate(raw) for start in range(0, len(data), BLOCK_BYTES)]
    with ThreadPoolExecutor(max_workers=max(1, min(len(blocks), os.cpu_count() or 1))) as pool:
        packed = list(pool.map(lambda b: zlib.compress(raw[b[0]][b[1]:b[1] + BLOCK_BYTES], ZLIB_LEVEL), blocks))
    chunks, offsets, position, start = [], [], 0, 0
    for k, data in enumerate(raw):
        mine = packed[start:start + -(-len(data) // BLOCK_BYTES)]
        start += len(mine)
        header = np.array([len(mine), BLOCK_BYTES, len(data) % BLOCK_BYTES] + [len(c) for c in mine],
                          dtype="<u8").tobytes()
        offsets.append(position)
        chunks += [header, *mine]
        position += len(header) + sum(len(c) for c in mine)

    def element(k: int, indent: str) -> str:
        section, name, values, components = arrays[k]
        kind = _VTK_TYPES[values.dtype.name]
        extra = f' NumberOfComponents="{components}"' if components > 1 else ""
        extra += f' NumberOfTuples="{values.size}"' if section == "field" else ""
        return (f'{indent}<DataArray type="{kind}" Name={quoteattr(name)}{extra} format="appended" '
                f'offset="{offsets[k]}"/>\n')

    def section(kind: str, indent: str) -> str:
        return "".join(element(k, indent) for k, a in enumerate(arrays) if a[0] == kind)

    xml = ['<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
           'header_type="UInt64" compressor="vtkZLibDataCompressor">\n  <UnstructuredGrid>\n']
    if field_data:
        xml.append(f"    <FieldData>\n{section('field', '      ')}    </FieldData>\n")
    xml.append(f'    <Piece NumberOfPoints="{len(points)}" NumberOfCells="{count}">\n'
               f"      <PointData>\n{section('point', '        ')}      </PointData>\n"
               f"      <CellData>\n{section('cell', '        ')}      </CellData>\n"
               f"      <Points>\n{section('points', '        ')}      </Points>\n"
               f"      <Cells>\n{section('cells', '        ')}      </Cells>\n"
               "    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _")
    with open(Path(path), "wb") as f:
        f.write("".join(xml).encode("utf-8"))
        for chunk in chunks:
            f.write(chunk)
        f.write(b"\n  </AppendedData>\n</VTKFile>\n")


def unstructured_grid(points: np.ndarray, cells: np.ndarray, cell_type: int):
    """A pyvista UnstructuredGrid of (c, k) cells of one VTK ``cell_type`` on (n, 3) points."""
    import pyvista as pv

    n = cells.shape[1]
    connectivity = np.hstack([np.full((len(cells), 1), n), cells]).astype(np.int64).ravel()
    return pv.UnstructuredGrid(connectivity, np.full(len(cells), cell_type, dtype=np.uint8), points)


def _names(key: str, mapping: dict[int, str]) -> dict[str, np.ndarray]:
    # One int32 field array per name ("Material:Reservoir" = [2]): string arrays
    # would be neater, but meshio cannot read VTU files that contain them.
    return {f"{key}:{name}": np.array([ident], dtype=np.int32) for ident, name in sorted(mapping.items())}


def write_mesh_vtu(path, points, tets, material_ids, material_names: dict[int, str]) -> None:
    """Tetrahedra with the int32 cell array ``MaterialIDs`` (as OpenGeoSys reads it)."""
    write_unstructured(path, points, tets, VTK_TETRA,
                       cell_data={"MaterialIDs": np.asarray(material_ids, dtype=np.int32)},
                       field_data=_names("Material", material_names))


def write_surfaces_vtu(path, points, faces, facet_markers, face_tets, surface_names: dict[int, str]) -> None:
    """Marked triangles with ``FacetMarkers`` (int32) and ``bulk_element_ids`` (uint64, adjacent tet).

    ``opposite_element_ids`` (int64) holds the tetrahedron on the other side of
    an internal face, -1 on the domain boundary.
    """
    face_tets = np.asarray(face_tets, dtype=np.int64)
    first = np.where(face_tets[:, 0] >= 0, face_tets[:, 0], face_tets[:, 1])
    other = np.where(face_tets[:, 0] >= 0, face_tets[:, 1], -1)
    write_unstructured(path, points, faces, VTK_TRIANGLE,
                       cell_data={"FacetMarkers": np.asarray(facet_markers, dtype=np.int32),
                                  "bulk_element_ids": first.astype(np.uint64), "opposite_element_ids": other},
                       field_data=_names("Surface", surface_names))


def write_wells_vtu(path, points, segments: dict[str, np.ndarray]) -> None:
    """Well segments as lines on the mesh nodes: cell array ``WellIDs`` (int32, 0.. in order).

    The points are all mesh nodes, so a line's point ids are mesh node ids;
    field data ``Well:<name>`` = ``[id]`` names them.
    """
    names = list(segments)
    cells = np.vstack([segments[n] for n in names])
    ids = np.concatenate([np.full(len(segments[n]), k, dtype=np.int32) for k, n in enumerate(names)])
    write_unstructured(path, points, cells, VTK_LINE, cell_data={"WellIDs": ids},
                       field_data=_names("Well", dict(enumerate(names))))
