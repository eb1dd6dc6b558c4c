"""Stanford PLY surfaces and point clouds (``.ply``, ASCII or binary).

Read with trimesh (``process=False``: vertices exactly as stored, in file
order, nothing merged or dropped; polygons split into triangles).  When
trimesh is not installed, open3d reads the file instead.  Coordinates keep the
precision of the file: ``double`` properties give exact float64, ``float``
ones float32 values (about 6 cm of resolution at UTM northings of 7.8e6 m).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud, TriSurface
from foldmesh.errors import InputError
from foldmesh.io.registry import as_surface, check_file, default_name, register_format

__all__ = ["read"]

logger = logging.getLogger(__name__)

EXTENSIONS = (".ply",)


def _read_trimesh(file: Path, trimesh) -> tuple[np.ndarray, np.ndarray | None]:
    try:
        loaded = trimesh.load(str(file), file_type="ply", process=False)
    except Exception as exc:  # trimesh's PLY parser raises many types on corrupt files
        raise InputError(f"{file}: not a readable PLY file ({type(exc).__name__}: {exc}); export it again") from exc
    if isinstance(loaded, trimesh.Trimesh):
        return np.array(loaded.vertices, dtype=np.float64), np.array(loaded.faces, dtype=np.int64)
    if isinstance(loaded, trimesh.PointCloud):
        return np.array(loaded.vertices, dtype=np.float64), None
    if isinstance(loaded, trimesh.Scene) and not loaded.geometry:
        return np.zeros((0, 3)), None
    raise InputError(
        f"{file}: PLY content read as {type(loaded).__name__}, not one mesh or point cloud; export a single surface"
    )


def _read_open3d(file: Path) -> tuple[np.ndarray, np.ndarray | None]:
    import open3d

    with open3d.utility.VerbosityContextManager(open3d.utility.VerbosityLevel.Error):
        mesh = open3d.io.read_triangle_mesh(str(file))
        vertices = np.array(mesh.vertices, dtype=np.float64)
        faces = np.array(mesh.triangles, dtype=np.int64)
        if len(vertices) == 0:
            vertices = np.array(open3d.io.read_point_cloud(str(file), format="ply").points, dtype=np.float64)
    return vertices, faces if len(faces) else None


def read(path, *, name: str | None = None) -> PointCloud | TriSurface:
    """Read a PLY file: a TriSurface if it has faces, else a PointCloud.

    Parameters
    ----------
    path : path-like
    name : str, optional
        Name of the result; the file stem by default.

    Raises
    ------
    ~foldmesh.errors.MissingFileError
        The file does not exist.
    InputError
        The file is not PLY, has no vertices or fewer than three, non-finite
        coordinates, or faces indexing missing vertices.
    """
    file = check_file(path)
    try:
        import trimesh
    except ImportError:
        logger.debug("trimesh is not installed; reading %s with open3d", file)
        vertices, faces = _read_open3d(file)
    else:
        vertices, faces = _read_trimesh(file, trimesh)
    logger.debug("%s: %d vertices, %d triangles", file, len(vertices), 0 if faces is None else len(faces))
    return as_surface(vertices, faces, path=file, name=default_name(file, name))


register_format("ply", EXTENSIONS, read)
