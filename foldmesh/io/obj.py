"""Wavefront OBJ surfaces (``.obj``).

Only the geometry is read: ``v`` lines (x y z, further values such as colours
ignored) and ``f`` lines (1-based or negative vertex indices, ``i/t/n`` forms
allowed, polygons split into a fan of triangles).  Texture coordinates,
normals, groups and materials are ignored.

The vertices come back exactly as stored, in file order, unused ones
included.  trimesh and open3d do not guarantee that for OBJ: both drop
unreferenced vertices, and trimesh splits a vertex used with two texture
coordinates.  Hence this small parser, vectorised like :mod:`foldmesh.io.xyz`.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud, TriSurface
from foldmesh.errors import InputError
from foldmesh.io.registry import as_surface, check_file, default_name, is_number, read_text, register_format

__all__ = ["read"]

logger = logging.getLogger(__name__)

EXTENSIONS = (".obj",)

_VERTEX = re.compile(r"^v[ \t]+([^\n#]*)", re.MULTILINE)
_FACE = re.compile(r"^f[ \t]+([^\n#]*)", re.MULTILINE)
_SLASH_SUFFIX = re.compile(r"/\S*")  # "12/5/3" -> "12"


def _line_of(text: str, pattern: re.Pattern, index: int) -> tuple[int, str]:
    """1-based line number and text of the ``index``-th line matching ``pattern``."""
    seen = 0
    for number, line in enumerate(text.split("\n"), start=1):
        if pattern.match(line):
            if seen == index:
                return number, line.strip()
            seen += 1
    raise IndexError(index)  # pragma: no cover - callers pass a valid index


def _vertices(text: str, file: Path) -> np.ndarray:
    rows = _VERTEX.findall(text)
    if not rows:
        return np.zeros((0, 3))
    try:
        return np.loadtxt(rows, dtype=np.float64, usecols=(0, 1, 2), ndmin=2, comments=None)
    except ValueError:
        for index, row in enumerate(rows):
            tokens = row.split()
            if len(tokens) < 3 or not all(is_number(token) for token in tokens[:3]):
                line, content = _line_of(text, _VERTEX, index)
                raise InputError(
                    f"{file}: line {line}: {content!r} is not a vertex 'v x y z' of three numbers; "
                    "fix or delete the line"
                ) from None
        raise


def _face_error(text: str, file: Path, index: int, problem: str) -> InputError:
    line, content = _line_of(text, _FACE, index)
    return InputError(f"{file}: line {line}: face {content!r} {problem}; fix or delete the line")


def _faces(text: str, n_vertices: int, file: Path) -> np.ndarray:
    """Triangles, 0-based; polygons fan-split around their first vertex."""
    rows = _FACE.findall(text)
    if not rows:
        return np.zeros((0, 3), dtype=np.int64)
    joined = _SLASH_SUFFIX.sub("", "\n".join(rows))
    counts = np.fromiter((len(row.split()) for row in joined.split("\n")), dtype=np.int64, count=len(rows))
    try:
        indices = np.array(joined.split(), dtype=np.int64)
    except ValueError:
        for index, row in enumerate(joined.split("\n")):
            if not all(token.lstrip("-").isdigit() for token in row.split()):
                raise _face_error(text, file, index, "has a vertex index that is not an integer") from None
        raise
    if (counts < 3).any():
        raise _face_error(text, file, int(np.argmax(counts < 3)), "has fewer than three vertices")
    if (indices == 0).any():
        face = int(np.searchsorted(np.cumsum(counts), np.argmax(indices == 0), side="right"))
        raise _face_error(text, file, face, "uses vertex index 0, but OBJ indices start at 1")
    if (indices < 0).any():
        # A negative index counts back from the last vertex defined above the face.
        vertex_starts = np.fromiter((m.start() for m in _VERTEX.finditer(text)), dtype=np.int64)
        face_starts = np.fromiter((m.start() for m in _FACE.finditer(text)), dtype=np.int64)
        defined = np.repeat(np.searchsorted(vertex_starts, face_starts), counts)
        indices = np.where(indices < 0, indices + defined, indices - 1)
    else:
        indices = indices - 1
    bad = (indices < 0) | (indices >= n_vertices)
    if bad.any():
        face = int(np.searchsorted(np.cumsum(counts), np.argmax(bad), side="right"))
        raise _face_error(text, file, face, f"uses a vertex that does not exist (the file has {n_vertices} vertices)")
    starts = np.cumsum(counts) - counts
    n_triangles = counts - 2
    owner = np.repeat(np.arange(len(counts)), n_triangles)
    local = np.arange(int(n_triangles.sum())) - np.repeat(np.cumsum(n_triangles) - n_triangles, n_triangles)
    first = starts[owner]
    return np.column_stack([indices[first], indices[first + 1 + local], indices[first + 2 + local]])


def read(path, *, name: str | None = None) -> PointCloud | TriSurface:
    """Read an OBJ file: a TriSurface if it has faces, else a PointCloud of its vertices.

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
        A malformed ``v`` or ``f`` line (named by line number), a face index
        out of range, no vertices, or fewer than three.
    """
    file = check_file(path)
    text = read_text(file)
    vertices = _vertices(text, file)
    if len(vertices) == 0:
        raise InputError(f"{file}: no 'v x y z' vertex lines found; the file holds no geometry")
    faces = _faces(text, len(vertices), file)
    logger.debug("%s: %d vertices, %d triangles", file, len(vertices), len(faces))
    return as_surface(vertices, faces, path=file, name=default_name(file, name))


register_format("obj", EXTENSIONS, read)
