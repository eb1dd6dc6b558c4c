"""VTK surfaces, point sets and polylines (``.vtp``, legacy ``.vtk``), and STL.

The file is read by the VTK reader of its format and wrapped by pyvista.
Polygons and triangle strips are split into triangles (``vtkTriangleFilter``),
other cells are dropped; a file without polygons (only vertices, lines, or no
cells) gives a PointCloud of all its points.  Points are kept as stored, in
file order, unused ones included; ``.vtp`` and ``.vtk`` keep float64
coordinates exactly (binary; ASCII legacy files hold what was printed), STL
stores float32 and its reader merges the repeated corners of the triangles.

VTK errors are caught and raised as :class:`~foldmesh.errors.InputError`;
nothing is printed.  pyvista and VTK are imported on first use.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError
from foldmesh.geometry.isolate import run_isolated
from foldmesh.io.registry import (
    MIN_POLYLINE_POINTS,
    as_surface,
    check_count,
    check_file,
    default_name,
    register_format,
)

__all__ = ["read", "read_polyline"]

logger = logging.getLogger(__name__)

EXTENSIONS = (".vtp", ".vtk", ".stl")


def _vtk_reader(extension: str):
    if extension == ".vtp":
        from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

        return vtkXMLPolyDataReader()
    if extension == ".vtk":
        from vtkmodules.vtkIOLegacy import vtkDataSetReader

        return vtkDataSetReader()
    from vtkmodules.vtkIOGeometry import vtkSTLReader

    return vtkSTLReader()


def _read_dataset(file: Path):
    """The pyvista dataset in ``file``, with VTK's errors raised, not printed."""
    import pyvista

    reader = _vtk_reader(file.suffix.lower())
    reader.SetFileName(str(file))
    # pyvista.read would report VTK errors through the root logger (printed
    # when logging is not configured); catching them here keeps the library quiet.
    with pyvista.vtk_verbosity("off"), pyvista.VtkErrorCatcher(raise_errors=False, send_to_logging=False) as catcher:
        reader.Update()
        output = reader.GetOutput()
    for event in catcher.warning_events:
        logger.warning("%s: VTK: %s", file, str(event).strip())
    if catcher.error_events:
        first = str(catcher.error_events[0]).strip().splitlines()[-1].strip()
        raise InputError(f"{file}: not a readable {file.suffix.lower()} file (VTK: {first}); export it again")
    if output is None:
        raise InputError(f"{file}: VTK read no data from the file; export it again")
    dataset = pyvista.wrap(output)
    if dataset.n_points == 0:
        raise InputError(f"{file}: the file holds no points; export the surface again")
    return dataset


def _polydata(dataset, file: Path):
    """``(polydata, point_ids)``: the cells of ``dataset`` as PolyData; ``point_ids`` maps its points back.

    ``point_ids`` is None when ``dataset`` already is PolyData (same points).
    """
    import pyvista

    if isinstance(dataset, pyvista.PolyData):
        return dataset, None
    if dataset.n_cells == 0:
        return pyvista.PolyData(dataset.points), None
    dimension = max((cell_type.dimension for cell_type in dataset.distinct_cell_types), default=0)
    if dimension == 3:
        raise InputError(
            f"{file}: holds volume cells ({dataset.__class__.__name__}); a surface source must hold "
            "triangles or polygons, e.g. extract the surface in ParaView and save it as .vtp"
        )
    surface = dataset.extract_surface(pass_pointid=True, pass_cellid=False, algorithm="dataset_surface")
    return surface, np.asarray(surface.point_data["vtkOriginalPointIds"], dtype=np.int64)


def _triangles(poly) -> np.ndarray:
    """``(m, 3)`` point indices of the polygons and strips of ``poly``, split into triangles."""
    if poly.GetNumberOfPolys() + poly.GetNumberOfStrips() == 0:
        return np.zeros((0, 3), dtype=np.int64)
    triangulated = poly.triangulate()
    flat = np.asarray(triangulated.faces, dtype=np.int64)
    if flat.size and flat.size % 4 == 0 and (flat[::4] == 3).all():
        return flat.reshape(-1, 4)[:, 1:]
    # Degenerate polygons may survive the filter; keep only the triangles.
    return np.array([face for face in triangulated.irregular_faces if len(face) == 3], dtype=np.int64).reshape(-1, 3)


def read(path, *, name: str | None = None) -> PointCloud | TriSurface:
    """Read a ``.vtp``, ``.vtk`` or ``.stl`` file.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the result; the file stem by default.

    Returns
    -------
    TriSurface or PointCloud
        A TriSurface if the file has polygons, else a PointCloud of its points.

    Raises
    ------
    ~foldmesh.errors.MissingFileError
        The file does not exist.
    InputError
        VTK cannot read the file, it holds no points (or fewer than three),
        volume cells, or non-finite coordinates.
    """
    file = check_file(path)
    return run_isolated(_read, file, default_name(file, name), fail=_crashed(file))


def _crashed(file: Path):
    """The error of a VTK reader that crashed (it runs in a forked child: garbled files can segfault it)."""
    return lambda what: InputError(f"{file}: the VTK reader {what} on this file; it is corrupt or not a "
                                   f"{file.suffix.lower()} file — export it again")


def _read(file: Path, name: str) -> PointCloud | TriSurface:
    """:func:`read` on a checked file, in the process that runs it."""
    dataset = _read_dataset(file)
    vertices = np.array(dataset.points, dtype=np.float64)
    poly, point_ids = _polydata(dataset, file)
    triangles = _triangles(poly)
    if point_ids is not None:
        triangles = point_ids[triangles]
    logger.debug("%s: %d points, %d triangles", file, len(vertices), len(triangles))
    return as_surface(vertices, triangles, path=file, name=default_name(file, name))


def _chain(offsets: np.ndarray, connectivity: np.ndarray, file: Path) -> np.ndarray:
    """Point ids along the line cells, which must follow each other end to start."""
    starts, ends = offsets[:-1], offsets[1:]
    if (ends - starts < 2).any():
        raise InputError(f"{file}: a line cell has fewer than two points; export the well again")
    first_points, last_points = connectivity[starts], connectivity[ends - 1]
    broken = np.flatnonzero(last_points[:-1] != first_points[1:])
    if broken.size:
        raise InputError(
            f"{file}: the {len(starts)} line cells do not form one chain in order (cell {broken[0] + 1} ends at "
            f"point {last_points[broken[0]]}, cell {broken[0] + 2} starts at point {first_points[broken[0] + 1]}); "
            "a well must be one polyline: store its points in order in one line cell, or as x, y, z rows in a .csv file"
        )
    keep = np.ones(len(connectivity), dtype=bool)
    keep[starts[1:]] = False  # each joint is stored twice
    return connectivity[keep]


def read_polyline(path, *, name: str | None = None) -> Polyline:
    """Read a well trajectory stored as VTK line cells in a ``.vtp`` or ``.vtk`` file.

    The points come in the order of the line cells (not their storage order).
    One polyline cell, or several that follow each other end to start, are
    accepted; a chain whose last point is its first gives a closed Polyline.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the polyline; the file stem by default.

    Raises
    ------
    InputError
        No line cells, cells that do not form one chain, fewer than two
        points, or non-finite coordinates.
    """
    file = check_file(path)
    return run_isolated(_read_polyline, file, default_name(file, name), fail=_crashed(file))


def _read_polyline(file: Path, name: str) -> Polyline:
    """:func:`read_polyline` on a checked file, in the process that runs it."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    dataset = _read_dataset(file)
    poly, point_ids = _polydata(dataset, file)
    if poly.GetNumberOfLines() == 0:
        raise InputError(
            f"{file}: holds no line cells; store the well as a VTK polyline, or as x, y, z rows in a .csv file"
        )
    lines = poly.GetLines()
    offsets = vtk_to_numpy(lines.GetOffsetsArray()).astype(np.int64)
    connectivity = vtk_to_numpy(lines.GetConnectivityArray()).astype(np.int64)
    ids = _chain(offsets, connectivity, file)
    if point_ids is not None:
        ids = point_ids[ids]
    closed = len(ids) > 2 and ids[0] == ids[-1]
    points = np.array(dataset.points, dtype=np.float64)[ids[:-1] if closed else ids]
    if not np.isfinite(points).all():
        raise InputError(f"{file}: the well has NaN or infinite coordinates; remove or fill those points")
    check_count(len(points), file, minimum=MIN_POLYLINE_POINTS, what="well")
    return Polyline(points, closed=bool(closed), name=default_name(file, name))


register_format("vtk", (".vtp", ".vtk"), read, polyline_reader=read_polyline)
register_format("stl", (".stl",), read)
