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

__all__ = ["read", "check_header"]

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


#: Bytes of each PLY scalar type (both spellings of the standard).
_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
          "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4, "double": 8, "float64": 8}
_DTYPES = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "i2", "ushort": "u2", "int16": "i2",
           "uint16": "u2", "int": "i4", "uint": "u4", "int32": "i4", "uint32": "u4", "float": "f4", "float32": "f4",
           "double": "f8", "float64": "f8"}
_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")
#: Longest PLY header read (a real one is a few hundred bytes).
_MAX_HEADER = 1 << 16
#: Coordinates beyond this magnitude are not coordinates on Earth in any unit: misread bytes.
_MAX_COORDINATE = 1e12


def check_header(file: Path) -> dict:
    """Parse and check the header of a PLY file against its body, before any reader trusts it.

    Checks the magic line, the ``format`` line, every ``element`` count
    (non-negative, and not more than the body can hold), the property types,
    and that the body holds at least the declared vertices and faces (ASCII:
    lines; binary: bytes).  For a binary body whose vertex properties are all
    scalars, the coordinates are read with the declared byte order: values
    that are not finite or beyond any coordinate (misread bytes, e.g. a
    little-endian body declared big-endian) are refused.

    Returns
    -------
    dict
        ``format``, ``elements`` (list of (name, count, properties)), ``body`` (offset).

    Raises
    ------
    InputError
        Naming the file, what the header says, what the body holds and the fix.
    """
    raw = file.read_bytes()
    end = raw.find(b"end_header", 0, _MAX_HEADER)
    if not raw.startswith(b"ply") or end < 0:
        raise InputError(f"{file}: not a readable PLY file (no 'ply' magic line or no 'end_header' in the first "
                         f"{_MAX_HEADER} bytes); export it again as PLY")
    newline = raw.find(b"\n", end)
    body = len(raw) if newline < 0 else newline + 1
    lines = raw[:end].decode("ascii", errors="replace").replace("\r", "").split("\n")[1:]
    fmt, elements = None, []
    for number, line in enumerate(lines, start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            if len(words) != 3 or words[1] not in _FORMATS or words[2] != "1.0":
                raise InputError(f"{file}: header line {number} {line.strip()!r} is not a PLY format line; expected "
                                 f"'format <{'|'.join(_FORMATS)}> 1.0' — export the file again")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].lstrip("-").isdigit() or int(words[2]) < 0:
                raise InputError(f"{file}: header line {number} {line.strip()!r}: an element needs a name and a "
                                 "count of 0 or more — the header is corrupt, export the file again")
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            is_list = len(words) >= 2 and words[1] == "list"
            types = words[2:4] if is_list else words[1:2]
            if (not elements or len(words) != (5 if is_list else 3) or any(t not in _SIZES for t in types)):
                raise InputError(f"{file}: header line {number} {line.strip()!r} is not a valid PLY property; "
                                 f"types are {sorted(set(_SIZES))} — export the file again")
            elements[-1][2].append((words[-1], words[1:-1]))
    if fmt is None:
        raise InputError(f"{file}: the PLY header has no 'format' line; export the file again")
    header = {"format": fmt, "elements": elements, "body": body}
    _check_body(file, raw, header)
    return header


def _check_body(file: Path, raw: bytes, header: dict) -> None:
    """The body holds at least what the header declares (see :func:`check_header`)."""
    fmt, elements, body = header["format"], header["elements"], header["body"]
    declared = ", ".join(f"{count} {name}" for name, count, _ in elements) or "no elements"
    if fmt == "ascii":
        rows = raw[body:].count(b"\n") + (0 if raw.endswith(b"\n") or len(raw) == body else 1)
        need = sum(count for _, count, _ in elements)
        if rows < need:
            raise InputError(f"{file}: the header declares {declared} ({need} rows), but the body holds only {rows} "
                             "rows; the file is truncated or its header is wrong — export it again")
        return
    need = 0
    for _, count, properties in elements:
        # A list property takes at least its count field (an empty list); scalars their size.
        need += count * sum(_SIZES[types[-1] if types[0] != "list" else types[1]] for _, types in properties)
    if len(raw) - body < need:
        raise InputError(f"{file}: the header declares {declared}, which needs at least {need} bytes, but the body "
                         f"has {len(raw) - body}; the file is truncated or its header is wrong — export it again")
    first = elements[0] if elements else None
    if first and first[0] == "vertex" and first[1] and all(t[0] != "list" for _, t in first[2]):
        order = "<" if fmt == "binary_little_endian" else ">"
        dtype = np.dtype([(n or f"p{i}", order + _DTYPES[t[0]]) for i, (n, t) in enumerate(first[2])])
        names = [n for n in ("x", "y", "z") if n in dtype.names]
        with np.errstate(all="ignore"):
            vertices = np.frombuffer(raw, dtype=dtype, count=first[1], offset=body)
            xyz = np.column_stack([vertices[n].astype(np.float64) for n in names]) if names else np.zeros((0, 3))
        if len(xyz) and not np.all(np.isfinite(xyz) & (np.abs(xyz) < _MAX_COORDINATE)):
            raise InputError(f"{file}: read as {fmt.replace('_', ' ')} (as the header says), the vertex coordinates "
                             f"are not finite or beyond {_MAX_COORDINATE:g}: the body is in another byte order "
                             "than the header declares, or corrupt — export the file again")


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
    check_header(file)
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
