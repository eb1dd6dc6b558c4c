"""Stage 1: read surface sources and well trajectories.

One module per file format, each exposing ``read`` (and ``read_polyline``
where the format can hold a well); a registry maps extensions to them.  The
heavy libraries (trimesh, open3d, pyvista/VTK) are imported only when a file
of their format is read.

=============================  =========================================
extension                      reader
=============================  =========================================
``.xyz`` ``.csv`` ``.txt``     :mod:`foldmesh.io.xyz` (numpy)
``.ply``                       :mod:`foldmesh.io.ply` (trimesh, or open3d)
``.obj``                       :mod:`foldmesh.io.obj` (numpy)
``.vtp`` ``.vtk`` ``.stl``     :mod:`foldmesh.io.vtk` (VTK via pyvista)
``.ts`` (``.pl`` for wells)    :mod:`foldmesh.io.gocad` (numpy)
=============================  =========================================
"""

from __future__ import annotations

import logging

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.io import gocad, obj, ply, vtk, xyz  # noqa: F401  (each registers its extensions)
from foldmesh.io.registry import polyline_reader, surface_extensions, surface_reader

__all__ = ["read", "read_points", "read_polyline", "SUPPORTED_EXTENSIONS"]

logger = logging.getLogger(__name__)

#: Extensions (lower case, with the dot) of the surface sources :func:`read` accepts.
SUPPORTED_EXTENSIONS: tuple[str, ...] = surface_extensions()


def read(path, *, name: str | None = None) -> PointCloud | TriSurface:
    """Read a surface source file; the extension picks the reader.

    Parameters
    ----------
    path : path-like
        One of :data:`SUPPORTED_EXTENSIONS` (any case).
    name : str, optional
        Name of the result; the file stem by default.

    Returns
    -------
    TriSurface or PointCloud
        A TriSurface when the file has triangles (or polygons, split into
        triangles), a PointCloud when it has only points.  Vertices are as
        stored in the file, in file order.

    Raises
    ------
    ~foldmesh.errors.MissingFileError
        The file does not exist (also a ``FileNotFoundError``).
    InputError
        Unknown extension, or a file that cannot be used; the message names
        the file, the line where there is one, and the fix.
    """
    reader = surface_reader(path)
    surface = reader(path, name=name)
    logger.debug("read %s as %s", path, type(surface).__name__)
    return surface


def read_points(path, *, name: str | None = None) -> PointCloud:
    """Like :func:`read`, but always a PointCloud (a TriSurface gives its vertices)."""
    surface = read(path, name=name)
    if isinstance(surface, PointCloud):
        return surface
    return PointCloud(surface.vertices, name=surface.name)


def read_polyline(path, *, name: str | None = None) -> Polyline:
    """Read a well trajectory.

    Parameters
    ----------
    path : path-like
        Ordered x, y, z rows in a ``.csv``, ``.xyz`` or ``.txt`` file (the
        parser of :func:`read`), a ``.vtp`` / ``.vtk`` file with line cells,
        or a GOCAD PLine ``.pl`` file holding one line.
    name : str, optional
        Name of the polyline; the file stem by default.

    Returns
    -------
    Polyline
        The points in file order (text) or along the line cells (VTK).
    """
    return polyline_reader(path)(path, name=name)
