"""What a data file holds, for ``foldmesh info FILE``: counts, boundary loops, extent, planarity.

:func:`describe_file` returns plain JSON-ready data (the library does not
print); :func:`format_description` turns it into the lines the command line
prints.  Handy before writing a model file: it tells whether a surface is
triangulated, whether its boundary is a clean set of loops (or where it is
not a manifold), how big it is and whether a plane projection suits it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from foldmesh import io
from foldmesh.boundary import mesh_loops
from foldmesh.datatypes import PointCloud, TriSurface
from foldmesh.errors import SurfaceError
from foldmesh.io.registry import polyline_extensions, surface_extensions
from foldmesh.geometry.pieces import split_pieces
from foldmesh.geometry.quality import triangle_areas
from foldmesh.unfold import planarity

__all__ = ["describe_file", "format_description", "PLANAR_RATIO"]

#: Planarity ratio s3/s2 below which a PCA plane projection is suitable (DESIGN.md).
PLANAR_RATIO = 0.5


def _box(points: np.ndarray) -> dict:
    lower, upper = points.min(axis=0), points.max(axis=0)
    return {"lower": lower.tolist(), "upper": upper.tolist(), "diagonal": float(np.linalg.norm(upper - lower))}


def _loops(vertices: np.ndarray, faces: np.ndarray, name: str) -> dict:
    try:
        loops = mesh_loops(vertices, faces, name=name)
    except SurfaceError as exc:
        return {"count": None, "problem": str(exc)}
    lengths = [float(np.linalg.norm(vertices[loop] - vertices[np.roll(loop, -1)], axis=1).sum()) for loop in loops]
    return {"count": len(loops), "vertices": [len(loop) for loop in loops], "lengths": lengths,
            "pieces": len(split_pieces(vertices, faces))}


def _pieces(vertices: np.ndarray, faces: np.ndarray) -> list[dict]:
    """The separate pieces, largest first, as a model meshes them (surface ``NAME`` as ``NAME.1 ... NAME.k``)."""
    return [{"piece": i + 1, "vertices": len(v), "triangles": len(f),
             "area": float(triangle_areas(v, f).sum()), "bounding_box": _box(v)}
            for i, (v, f) in enumerate(split_pieces(vertices, faces))]


def describe_file(path) -> dict:
    """Read a surface or well file and summarise it.

    Parameters
    ----------
    path : path-like
        Any surface source (``.xyz``, ``.ply``, ``.obj``, ``.vtp``, ``.ts``,
        ...) or a well file (``.pl``).

    Returns
    -------
    dict
        ``file``, ``kind`` (``"surface"``, ``"points"`` or ``"line"``),
        ``points``, ``triangles`` (surfaces and clouds) or ``lines`` (per
        line: ``points``, ``length``, ``closed``), ``boundary_loops`` (``count``, per-loop
        ``vertices`` and ``lengths``, outer first; or ``problem``: the reason
        the boundary is not a set of loops), ``bounding_box`` (``lower``,
        ``upper``, ``diagonal``), ``planarity_ratio`` (s3/s2), and for GOCAD
        files ``objects`` (name, type, vertices, triangles or segments, parts); a
        surface of several separate pieces has ``pieces`` (per piece, largest
        first: its number ``piece`` (surface ``NAME`` of a model meshes it as
        ``NAME.<piece>``), ``vertices``, ``triangles``,
        ``area``, ``bounding_box``).

    Raises
    ------
    InputError
        The file cannot be read (the reader's message).
    """
    file = Path(path)
    extension = file.suffix.lower()
    info: dict = {"file": os.fspath(path)}
    if extension == ".pl":
        from foldmesh.io.gocad import read_lines

        data = read_lines(file)
    elif extension in polyline_extensions() and extension not in surface_extensions():
        data = [io.read_polyline(file)]
    else:
        data = io.read(file)
    if extension in (".ts", ".pl"):
        from foldmesh.io.gocad import read_objects

        info["objects"] = [{"name": o.name, "type": o.kind, "vertices": len(o.vertices), "triangles": len(o.faces),
                            "segments": len(o.segments), "parts": int(o.parts.max() + 1) if len(o.parts) else 0,
                            "zpositive": o.zpositive, "properties": sorted(o.properties)}
                           for o in read_objects(file)]
    if isinstance(data, list):
        info.update(kind="line", points=sum(len(line.points) for line in data),
                    lines=[{"points": len(line.points), "closed": line.closed, "length": line.length}
                           for line in data])
        points = np.vstack([line.points for line in data])
    elif isinstance(data, TriSurface):
        points = data.vertices
        info.update(kind="surface", points=len(points), triangles=len(data.faces),
                    boundary_loops=_loops(points, data.faces, data.name))
        parts = _pieces(points, data.faces)
        if len(parts) > 1:
            info["pieces"] = parts
    else:
        assert isinstance(data, PointCloud)
        points = data.points
        info.update(kind="points", points=len(points), triangles=0)
    info["bounding_box"] = _box(points)
    info["planarity_ratio"] = planarity(points) if len(points) >= 3 else float("nan")
    return info


def _num(value: float) -> str:
    return f"{value:.6g}"


def format_description(info: dict) -> list[str]:
    """The lines ``foldmesh info`` prints for :func:`describe_file`'s result."""
    out = [f"file: {info['file']}"]
    for obj in info.get("objects", []):
        what = (f"{obj['triangles']} triangles" if obj["type"].lower() == "tsurf" else f"{obj['segments']} segments")
        out.append(f"  GOCAD {obj['type']} {obj['name']!r}: {obj['vertices']} vertices, {what}, {obj['parts']} "
                   f"part(s), ZPOSITIVE {obj['zpositive']}" + (f", properties {', '.join(obj['properties'])}"
                                                                if obj["properties"] else ""))
    kind = {"surface": "triangulated surface", "points": "point cloud", "line": "polyline (well)"}[info["kind"]]
    out.append(f"kind: {kind}")
    out.append(f"points: {info['points']}")
    if info["kind"] == "line":
        out.append(f"lines: {len(info['lines'])} (" + "; ".join(
            f"{line['points']} points, length {_num(line['length'])}{', closed' if line['closed'] else ''}"
            for line in info["lines"]) + ")")
    else:
        out.append(f"triangles: {info['triangles']}")
    loops = info.get("boundary_loops")
    if loops is not None:
        if loops["count"] is None:
            out.append(f"boundary loops: none — {loops['problem']}")
        elif loops["count"] == 0:
            out.append("boundary loops: 0 (a closed surface)")
        else:
            parts = [f"{n} vertices, length {_num(length)}" for n, length in zip(loops["vertices"], loops["lengths"])]
            pieces = f" in {loops['pieces']} separate pieces" if loops["pieces"] > 1 else ""
            out.append(f"boundary loops: {loops['count']}{pieces} (largest first: " + "; ".join(parts) + ")")
    for piece in info.get("pieces", []):
        lo, hi = piece["bounding_box"]["lower"], piece["bounding_box"]["upper"]
        out.append(f"  piece {piece['piece']}: {piece['triangles']} triangles, {piece['vertices']} vertices, area "
                   f"{_num(piece['area'])}, " + ", ".join(f"{axis} {_num(a)} .. {_num(b)}"
                                                          for axis, a, b in zip("xyz", lo, hi)))
    if info.get("pieces"):
        out.append(f"  (a [[surface]] NAME of this source meshes piece i as its own surface NAME.i, largest first; "
                   "merge_pieces = true keeps one marker for all)")
    box = info["bounding_box"]
    out.append("bounding box: " + ", ".join(f"{axis} {_num(lo)} .. {_num(hi)}"
                                            for axis, lo, hi in zip("xyz", box["lower"], box["upper"]))
               + f" (diagonal {_num(box['diagonal'])})")
    ratio = info["planarity_ratio"]
    verdict = "a plane projection suits it" if ratio < PLANAR_RATIO else "strongly curved: not a plane projection"
    out.append(f"planarity ratio s3/s2: {ratio:.3g} ({verdict}; threshold {PLANAR_RATIO})")
    return out
