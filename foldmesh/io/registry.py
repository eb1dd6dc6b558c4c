"""Extension registry of the readers, and the checks and helpers they share.

Each format module (``xyz``, ``ply``, ``obj``, ``vtk``) calls
:func:`register_format` when it is imported, as meshio's format packages do;
``foldmesh.io.read`` then picks the reader from the file extension.  The
checks here (file present, not empty; coordinates finite; enough points; face
indices in range) are the public edge of stage 1: what they let through, the
later stages trust.  :func:`read_text` and :func:`is_number` serve the text
formats (``xyz``, ``obj``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError, MissingFileError

__all__ = [
    "register_format",
    "surface_reader",
    "polyline_reader",
    "surface_extensions",
    "polyline_extensions",
    "check_file",
    "default_name",
    "as_surface",
    "check_count",
    "read_text",
    "is_number",
]

SurfaceReader = Callable[..., "PointCloud | TriSurface"]
PolylineReader = Callable[..., Polyline]

#: Fewest points a surface source may hold (three points span a plane).
MIN_SURFACE_POINTS = 3
#: Fewest points a polyline (well trajectory) may hold.
MIN_POLYLINE_POINTS = 2

_SURFACE_READERS: dict[str, SurfaceReader] = {}
_POLYLINE_READERS: dict[str, PolylineReader] = {}


def register_format(
    name: str,
    extensions: tuple[str, ...],
    reader: SurfaceReader | None,
    *,
    polyline_reader: PolylineReader | None = None,
) -> None:
    """Map file extensions (lower case, with the dot) to the readers of one format.

    Parameters
    ----------
    name : str
        Format name, used in log messages only.
    extensions : tuple of str
        For example ``(".xyz", ".csv", ".txt")``.
    reader : callable or None
        ``reader(path, *, name=None) -> PointCloud | TriSurface``; ``None`` for
        a format that holds only lines (wells).
    polyline_reader : callable, optional
        ``polyline_reader(path, *, name=None) -> Polyline``, for formats that
        can hold a well trajectory.
    """
    for extension in extensions:
        if not extension.startswith(".") or extension != extension.lower():
            raise ValueError(f"format {name}: extension {extension!r} must be lower case and start with '.'")
        if reader is not None:
            _SURFACE_READERS[extension] = reader
        if polyline_reader is not None:
            _POLYLINE_READERS[extension] = polyline_reader


def surface_extensions() -> tuple[str, ...]:
    """Registered extensions of surface sources, sorted."""
    return tuple(sorted(_SURFACE_READERS))


def polyline_extensions() -> tuple[str, ...]:
    """Registered extensions of polyline (well) sources, sorted."""
    return tuple(sorted(_POLYLINE_READERS))


def _extension(path) -> str:
    return Path(path).suffix.lower()


def surface_reader(path) -> SurfaceReader:
    """The surface reader registered for the extension of ``path``.

    Raises
    ------
    InputError
        The extension is not registered; the message lists the ones that are.
    """
    extension = _extension(path)
    try:
        return _SURFACE_READERS[extension]
    except KeyError:
        raise InputError(
            f"{os.fspath(path)}: cannot read surface files with extension {extension or '(none)'!r}; "
            f"supported extensions are {', '.join(surface_extensions())}. Convert the file to one of them."
        ) from None


def polyline_reader(path) -> PolylineReader:
    """The polyline reader registered for the extension of ``path``."""
    extension = _extension(path)
    try:
        return _POLYLINE_READERS[extension]
    except KeyError:
        raise InputError(
            f"{os.fspath(path)}: cannot read a well trajectory from a {extension or '(no extension)'!r} file; "
            f"supported extensions are {', '.join(polyline_extensions())} "
            "(x, y, z rows in order, a VTK polyline or a GOCAD PLine)."
        ) from None


def check_file(path) -> Path:
    """``path`` as a :class:`~pathlib.Path`, after checking it is a non-empty file.

    Raises
    ------
    ~foldmesh.errors.MissingFileError
        Nothing exists at ``path``.
    InputError
        ``path`` is a folder, or the file is empty.
    """
    file = Path(path)
    if not file.exists():
        raise MissingFileError(
            f"{os.fspath(path)}: file not found (looked for {file.absolute()}). "
            "Paths in a model file are relative to the folder of the model file; "
            "check the file name and the 'source' entry."
        )
    if file.is_dir():
        raise InputError(f"{os.fspath(path)}: is a folder, not a file; name the data file inside it")
    if file.stat().st_size == 0:
        raise InputError(f"{os.fspath(path)}: the file is empty; export the surface or well again")
    return file


def default_name(path, name: str | None) -> str:
    """``name``, or the stem of ``path`` when no name is given."""
    return Path(path).stem if name is None else name


def check_count(count: int, path, *, minimum: int, what: str) -> None:
    """Raise InputError when fewer than ``minimum`` points were read."""
    if count < minimum:
        raise InputError(
            f"{os.fspath(path)}: {count} point{'s' if count != 1 else ''} found, "
            f"but a {what} needs at least {minimum}; check that the file holds the whole {what}"
        )


def as_surface(vertices, faces, *, path, name: str) -> PointCloud | TriSurface:
    """A TriSurface when there are faces, else a PointCloud, after the shared checks.

    Parameters
    ----------
    vertices : (n, 3) float
        Coordinates as stored in the file (copied, never modified).
    faces : (m, 3) int or None
        Triangles; ``None`` or empty for a points-only file.
    path : path-like
        The file, named in error messages.
    name : str
        Name of the returned object.

    Raises
    ------
    InputError
        No points, non-finite coordinates, fewer than three points, or a face
        that indexes a vertex the file does not have.
    """
    points = np.asarray(vertices, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise InputError(
            f"{os.fspath(path)}: no points found (got an array of shape {points.shape}); the file holds no geometry"
        )
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        raise InputError(
            f"{os.fspath(path)}: {len(bad)} vertices have NaN or infinite coordinates "
            f"(first: vertex {bad[0]} = {points[bad[0]].tolist()}); remove or fill them and export the file again"
        )
    check_count(len(points), path, minimum=MIN_SURFACE_POINTS, what="surface")
    triangles = np.zeros((0, 3), dtype=np.int64) if faces is None else np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(triangles) == 0:
        return PointCloud(points, name=name)
    low, high = int(triangles.min()), int(triangles.max())
    if low < 0 or high >= len(points):
        raise InputError(
            f"{os.fspath(path)}: faces index vertices {low}..{high}, but the file has vertices 0..{len(points) - 1}; "
            "the file is truncated or corrupt, export it again"
        )
    return TriSurface(points, triangles, name=name)


def read_text(file: Path) -> str:
    """The text of ``file`` with ``\\n`` line ends (UTF-8 or, with a byte-order mark, UTF-16).

    Undecodable bytes become U+FFFD, so that a stray character in a header
    does not stop the read and one in a row is reported with its line.
    """
    raw = file.read_bytes()
    encoding = "utf-16" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else "utf-8-sig"
    text = raw.decode(encoding, errors="replace")
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text


def is_number(token: str) -> bool:
    """Whether numpy's text parser reads ``token`` as a float."""
    try:
        float(token)
    except ValueError:
        return False
    return "_" not in token  # float() accepts "1_0", numpy.loadtxt does not
