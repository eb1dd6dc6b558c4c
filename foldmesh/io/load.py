"""Stage 1 for a model: each surface's and well's data, checked and moved into the run's local frame.

The pipeline works relative to the domain's lower corner with its input snapped
to a scale-relative grid, so that the same model at UTM coordinates gives
bit-identical input to every later stage and the same mesh.
"""

from __future__ import annotations

import numpy as np

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError, ModelError
from foldmesh.geometry.random_field import depth_field, field_seed
from foldmesh.io import read, read_polyline
from foldmesh.model import Realization, SurfaceSpec, WellSpec, check_surface_data
from foldmesh.tol import Tolerance

__all__ = ["load_surface", "load_well", "data_points", "perturb_depths"]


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
