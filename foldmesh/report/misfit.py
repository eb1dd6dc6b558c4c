"""How well the mesh honours its data: the distance of each surface's input points to its meshed triangles.

The input clouds are read again from the model's sources (``summary.json``
keeps their paths); a point outside the domain box is not meshed and is
left out (and counted).  Distances are to the surface's marked faces in the
full mesh.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud, TetMesh
from foldmesh.errors import FoldmeshError
from foldmesh.geometry.proximity import closest_on_triangles
from foldmesh.report.facts import histogram

__all__ = ["read_clouds", "surface_misfit", "MISFIT_BINS"]

log = logging.getLogger(__name__)

#: Histogram bins of the misfit, from 0 to the largest 99.5th percentile over the surfaces.
MISFIT_BINS = 30


def read_clouds(summary: dict, surface_names: dict[int, str]) -> tuple[dict[int, np.ndarray], dict[str, str]]:
    """The input points of each model surface, from the sources listed in ``summary["model"]``.

    Returns
    -------
    clouds : dict
        Facet marker -> (q, 3) points (vertices of a triangulated source).
    missing : dict
        Surface name -> why its points are not available (no file: built in memory; unreadable).
    """
    from foldmesh.io import read

    markers = {name: marker for marker, name in surface_names.items()}
    model_file = summary.get("model", {}).get("path")
    base = Path(model_file).parent if model_file else Path.cwd()  # sources are relative to the model file
    clouds, missing = {}, {}
    for spec in summary.get("model", {}).get("surfaces", []):
        name, source = spec.get("name"), spec.get("source")
        if name not in markers:
            continue
        if not source:
            missing[name] = "data given in memory, not in a file"
            continue
        try:
            data = read(base / source, name=name)
        except (FoldmeshError, OSError) as exc:
            log.warning("surface %r: its input points are not shown (%s)", name, exc)
            missing[name] = f"cannot read {source}: {exc}"
            continue
        clouds[markers[name]] = np.asarray(data.points if isinstance(data, PointCloud) else data.vertices, dtype=float)
    return clouds, missing


def surface_misfit(mesh: TetMesh, clouds: dict[int, np.ndarray], box: tuple | None, *,
                   center: np.ndarray | None = None) -> dict[int, dict]:
    """Distances of each surface's input points (inside ``box``) to the surface's meshed triangles.

    Parameters
    ----------
    mesh : TetMesh
    clouds : dict
        Facet marker -> (q, 3) points.
    box : sequence of 6 floats, optional
        ``xmin ymin zmin xmax ymax zmax``; points outside are left out.
    center : (3,) float, optional
        Where the distances are measured from (for precision); default the centre of the mesh's points.

    Returns
    -------
    dict
        Facet marker -> ``points``, ``inside``, ``rms``, ``p99``, ``max``, ``mean`` (m), ``where`` (the
        input point farthest from its surface) and ``histogram`` (bins shared by all surfaces), plus
        ``distances`` ((inside,) float, not for JSON).
    """
    if center is None:
        center = 0.5 * (mesh.points.min(axis=0) + mesh.points.max(axis=0))
    out = {}
    for marker, cloud in sorted(clouds.items()):
        faces = mesh.faces[mesh.facet_markers == marker]
        inside = np.ones(len(cloud), dtype=bool)
        if box is not None:
            lo, hi = np.asarray(box[:3], dtype=float), np.asarray(box[3:], dtype=float)
            pad = 1e-9 * float(np.linalg.norm(hi - lo))
            inside = np.all((cloud >= lo - pad) & (cloud <= hi + pad), axis=1)
        if not len(faces) or not inside.any():
            continue
        d, _ = closest_on_triangles(mesh.points - center, faces, cloud[inside] - center)
        out[marker] = {"points": int(len(cloud)), "inside": int(inside.sum()), "rms": float(np.sqrt(np.mean(d * d))),
                       "mean": float(d.mean()), "p99": float(np.percentile(d, 99)), "max": float(d.max()),
                       "where": cloud[inside][int(np.argmax(d))].tolist(), "distances": d}
    top = max([float(np.percentile(f["distances"], 99.5)) for f in out.values()] + [0.0])
    edges = np.linspace(0.0, top if top > 0 else 1.0, MISFIT_BINS + 1)
    for f in out.values():
        f["histogram"] = histogram(f["distances"], edges)
    return out
