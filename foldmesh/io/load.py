"""Stage 1 for a model: each surface's and well's data, checked and moved into the run's local frame.

The pipeline works relative to the domain's lower corner with its input snapped
to a scale-relative grid, so that the same model at UTM coordinates gives
bit-identical input to every later stage and the same mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError, ModelError
from foldmesh.geometry.pieces import split_pieces
from foldmesh.geometry.quality import triangle_areas
from foldmesh.geometry.random_field import depth_field, field_seed
from foldmesh.io import read, read_polyline
from foldmesh.model import Model, Realization, SurfaceSpec, WellSpec, check_surface_data
from foldmesh.tol import Tolerance

__all__ = ["load_surface", "load_well", "data_points", "perturb_depths", "split_sources", "Sources"]


def data_points(data: PointCloud | TriSurface) -> np.ndarray:
    """The (n, 3) points of a cloud, or the vertices of a triangulated surface."""
    return data.vertices if isinstance(data, TriSurface) else data.points


def load_surface(spec: SurfaceSpec, *, origin, tol: Tolerance,
                 realization: Realization | None = None) -> PointCloud | TriSurface:
    """The surface's data in local coordinates (``- origin``), snapped; perturbed in a realization.

    With a ``realization`` and a surface that declares ``depth_sigma``, every
    data point moves vertically by the surface's random depth field of that
    realization (:func:`perturb_depths`), evaluated in the local frame, so a
    model at UTM coordinates gets the same perturbation.

    A TriSurface when the surface is meshed by its own triangles (``boundary``
    ``"auto"`` or ``"mesh"`` and not ``as_points``), else a cloud.  A
    triangulated surface is snapped to a grid fine enough to keep its boundary
    (``tol.merge``), a cloud to the data grid.

    Raises
    ------
    InputError
        A source file with NaN or infinite coordinates, or fewer than 3
        points: refused by its reader (naming the file and line), or here,
        as a ModelError, for whatever a reader lets through.
    ModelError
        ``boundary = "mesh"`` for a source file that holds only points.
    """
    # In-memory data were checked when the SurfaceSpec was made; a file is checked here, once read.
    data = spec.data if spec.data is not None else _checked(read(spec.source, name=spec.name), spec)
    if isinstance(data, TriSurface) and (spec.as_points or spec.boundary not in ("auto", "mesh")):
        data = PointCloud(data.vertices, spec.name)
    elif isinstance(data, TriSurface):
        data = TriSurface(data.vertices, data.faces, spec.name)
    grid = tol.merge if isinstance(data, TriSurface) else tol.data_grid
    local = tol.quantize(data_points(data) - origin, grid=grid)
    if realization is not None and spec.depth_sigma is not None:
        local = tol.quantize(perturb_depths(local, spec, realization), grid=grid)
    if isinstance(data, TriSurface):
        return TriSurface(local, data.faces, data.name)
    return PointCloud(local, data.name)


def perturb_depths(points: np.ndarray, spec: SurfaceSpec, realization: Realization | None) -> np.ndarray:
    """(n, 3) points moved in z by ``spec``'s depth field of ``realization``; unchanged without either."""
    if realization is None or spec.depth_sigma is None:
        return points
    shift = depth_field(points[:, :2], sigma=spec.depth_sigma, correlation_length=spec.correlation_length,
                        seed=field_seed(realization.seed, realization.index, spec.name))
    return points + np.column_stack([np.zeros((len(points), 2)), shift])


def _checked(data: PointCloud | TriSurface, spec: SurfaceSpec) -> PointCloud | TriSurface:
    """The data read from ``spec.source``, refused when they cannot make a surface."""
    if spec.boundary == "mesh" and isinstance(data, PointCloud):
        raise ModelError(f"surface {spec.name!r}: boundary = \"mesh\" needs a triangulated source (its edges used by "
                         f"one triangle are the boundary), but {spec.source} holds only points; use boundary = "
                         '"alpha" or "convex" for a cloud')
    check_surface_data(f"surface {spec.name!r} (file {spec.source})", data)
    return data


def load_well(spec: WellSpec, *, origin, tol: Tolerance) -> Polyline:
    """The well's trajectory in local coordinates, snapped to the data grid.

    Raises
    ------
    InputError
        A source file with fewer than 2 rows, or rows that are not finite.
    """
    data = spec.data if spec.data is not None else read_polyline(spec.source, name=spec.name)
    if len(data.points) < 2 or not np.all(np.isfinite(data.points)):
        raise InputError(f"well {spec.name!r}: {spec.source} needs at least 2 finite x, y, z rows")
    return Polyline(tol.quantize(data.points - origin, grid=tol.data_grid), name=spec.name)


@dataclass(frozen=True, eq=False)
class Sources:
    """The surfaces a run meshes once multi-piece sources are split (:func:`split_sources`).

    Attributes
    ----------
    model : Model
        The model with every multi-piece source replaced by its pieces
        ``NAME.1 ... NAME.k`` (largest first; ``bounded_by`` lists naming the
        source name every piece); what the later stages mesh.
    data : list of PointCloud or TriSurface
        Each surface's data, in the order of ``model.surfaces`` (local frame).
    markers : tuple of int
        Facet marker of each surface; the pieces of a ``merge_pieces`` source share one.
    names : dict
        Facet marker -> name in the outputs (``NAME`` for merged pieces).
    pieces : tuple of dict
        Per multi-piece source: ``name``, ``pieces`` (count), ``surfaces`` (the
        pieces' names), ``input_areas`` (each piece's input area), ``merged``.
    """

    model: Model
    data: list
    markers: tuple[int, ...]
    names: dict
    pieces: tuple[dict, ...] = ()

    @property
    def next_marker(self) -> int:
        """The first marker after the model's surfaces (the box faces start there)."""
        return max(self.markers) + 1


def split_sources(model: Model, data: list) -> Sources:
    """Split every triangulated source made of several separate pieces into one surface per piece.

    A piece is a set of triangles joined through shared vertices
    (:func:`foldmesh.geometry.pieces.split_pieces`); piece ``i`` of surface
    ``NAME`` becomes ``NAME.i``, largest area first, each with its own facet
    marker unless the source says ``merge_pieces = true`` (one marker, named
    ``NAME``, for all).  A surface that names ``NAME`` in ``bounded_by`` is
    bounded by all its pieces.  A model without multi-piece sources is
    returned as it is, with markers 1, 2, ... in model order.

    Raises
    ------
    ModelError
        A piece's name ``NAME.i`` is already the name of another surface.
    """
    specs, items, markers, names, report, expanded = [], [], [], {}, [], {}
    for spec, item in zip(model.surfaces, data):
        marker = (max(markers) if markers else 0) + 1
        parts = split_pieces(item.vertices, item.faces) if isinstance(item, TriSurface) else []
        if len(parts) <= 1:
            specs.append(spec)
            items.append(item)
            markers.append(marker)
            names[marker] = spec.name
            continue
        piece_names = [f"{spec.name}.{i + 1}" for i in range(len(parts))]
        taken = sorted(set(piece_names) & {s.name for s in model.surfaces})
        if taken:
            raise ModelError(f"surface {spec.name!r} is made of {len(parts)} separate pieces, named "
                             f"{piece_names[0]!r} ... {piece_names[-1]!r}, but {taken[0]!r} is already a surface of "
                             "the model; rename that surface, or set merge_pieces = true")
        expanded[spec.name] = piece_names
        for i, ((vertices, faces), piece) in enumerate(zip(parts, piece_names)):
            specs.append(replace(spec, name=piece))
            items.append(TriSurface(vertices, faces, piece))
            markers.append(marker if spec.merge_pieces else marker + i)
            names[markers[-1]] = spec.name if spec.merge_pieces else piece
        report.append({"name": spec.name, "pieces": len(parts), "surfaces": piece_names, "merged": spec.merge_pieces,
                       "input_areas": [float(triangle_areas(v, f).sum()) for v, f in parts]})
    if not expanded:
        return Sources(model, list(data), tuple(markers), names)
    specs = [s if s.bounded_by is None else replace(s, bounded_by=tuple(
        n for name in s.bounded_by for n in expanded.get(name, [name]))) for s in specs]
    return Sources(replace(model, surfaces=tuple(specs)), items, tuple(markers), names, tuple(report))
