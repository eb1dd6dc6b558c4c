"""One surface's triangles of the final mesh, as STL, OBJ or VTP.

``foldmesh extract OUT --surface NAME -o fault.stl`` reads ``OUT/surfaces.vtu``
(the marked triangles of the tet mesh, ``FacetMarkers`` and the
``Surface:<name>`` field data) and writes exactly the triangles of that
surface; ``[export] formats = ["stl"]`` / ``["obj"]`` write every surface as
``OUT/surfaces/<name>.stl`` / ``.obj`` during meshing.

STL stores single-precision coordinates (about 0.5 model units at UTM
northings); OBJ and VTP keep double precision.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from foldmesh.errors import InputError

__all__ = ["SURFACE_FORMATS", "extract_surface", "surface_triangles", "write_triangles", "read_surfaces"]

#: Extensions :func:`write_triangles` writes.
SURFACE_FORMATS = (".stl", ".obj", ".vtp")


def surface_triangles(points: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Compact ``faces`` (k, 3) to the points they use: (vertices (j, 3), triangles (k, 3))."""
    used, local = np.unique(np.asarray(faces, dtype=np.int64), return_inverse=True)
    return np.asarray(points, dtype=np.float64)[used], local.reshape(-1, 3)


def write_triangles(path, vertices: np.ndarray, triangles: np.ndarray) -> Path:
    """Write a triangle mesh; the extension (``.stl``, ``.obj``, ``.vtp``) picks the format.

    Parameters
    ----------
    path : path-like
    vertices : (j, 3) float
    triangles : (k, 3) int
        0-based.

    Raises
    ------
    InputError
        Another extension.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in SURFACE_FORMATS:
        raise InputError(f"{path}: cannot write a surface as {ext or '(no extension)'!r}; "
                         f"use one of {', '.join(SURFACE_FORMATS)}")
    if ext == ".obj":
        from foldmesh.io.text import format_rows

        text = format_rows("v %.17g %.17g %.17g\n", vertices) + format_rows("f %d %d %d\n", np.asarray(triangles) + 1)
        path.write_text("# foldmesh surface\n" + text, encoding="utf-8")
        return path
    import pyvista as pv

    cells = np.hstack([np.full((len(triangles), 1), 3), triangles]).astype(np.int64).ravel()
    pv.PolyData(np.asarray(vertices, dtype=np.float64), faces=cells).save(str(path), binary=True)
    return path


def read_surfaces(outdir) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, int]]:
    """Read ``OUT/surfaces.vtu``: points (n, 3), triangles (k, 3), markers (k,), name -> marker.

    Raises
    ------
    InputError
        The folder has no ``surfaces.vtu`` or it lacks ``FacetMarkers``.
    """
    import pyvista as pv

    path = Path(outdir) / "surfaces.vtu"
    if not path.is_file():
        raise InputError(f"{path} not found: give the output folder of `foldmesh mesh` (or `foldmesh demo`)")
    grid = pv.read(str(path))
    if "FacetMarkers" not in grid.cell_data:
        raise InputError(f"{path} has no FacetMarkers cell array: it was not written by foldmesh; mesh again")
    triangles = grid.cells.reshape(-1, 4)[:, 1:].astype(np.int64)
    names = {key.split(":", 1)[1]: int(np.asarray(grid.field_data[key]).ravel()[0])
             for key in grid.field_data if key.startswith("Surface:")}
    return np.asarray(grid.points, dtype=np.float64), triangles, np.asarray(grid.cell_data["FacetMarkers"]), names


def extract_surface(outdir, name: str, path) -> tuple[Path, int]:
    """Write the triangles of surface ``name`` from ``OUT/surfaces.vtu`` to ``path``.

    Returns
    -------
    path : Path
    count : int
        Number of triangles written.

    Raises
    ------
    InputError
        Unknown surface name (the message lists the names), or an extension
        :func:`write_triangles` cannot write.
    """
    path = Path(path)
    if path.suffix.lower() not in SURFACE_FORMATS:
        raise InputError(f"{path}: cannot write a surface as {path.suffix or '(no extension)'!r}; "
                         f"use one of {', '.join(SURFACE_FORMATS)}")
    points, triangles, markers, names = read_surfaces(outdir)
    if name not in names:
        raise InputError(f"surface {name!r} is not in {Path(outdir) / 'surfaces.vtu'}; "
                         f"its surfaces are {', '.join(sorted(names, key=names.get))}")
    vertices, local = surface_triangles(points, triangles[markers == names[name]])
    path.parent.mkdir(parents=True, exist_ok=True)
    # Written under a temporary name first, so a failure leaves no partial file.
    staging = path.with_name(f".{path.stem}.foldmesh-tmp{path.suffix}")
    try:
        write_triangles(staging, vertices, local)
        os.replace(staging, path)
    finally:
        staging.unlink(missing_ok=True)
    return path, len(local)
