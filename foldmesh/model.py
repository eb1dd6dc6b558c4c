"""The model: what the user asks foldmesh to mesh.

A model is read from a TOML file (see ``DESIGN.md``) by :func:`load_model`, or
built in Python from the dataclasses below.  Validation happens in one place,
the ``__post_init__`` of each dataclass, whichever way the model is built (and
again on :func:`dataclasses.replace`): types, ranges and choices of every
field, unique names and material ids, ``bounded_by`` naming faults of the
model, seeds inside the domain.  The TOML loader only parses: it lists unknown
keys with the allowed ones, resolves source paths against the model file, and
prefixes every message with the file's name.  Messages name the table or the
surface, well or unit, the key, the value given and what is expected, e.g.
``[mesh] refine_length = 0: must be a positive length (model units)``.
"""

from __future__ import annotations

import hashlib
import json
import os
import tomllib
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import InputError, ModelError

__all__ = [
    # The data types a SurfaceSpec / WellSpec takes as `data=` (defined in foldmesh.datatypes), here for the
    # model builder: `from foldmesh.model import PointCloud, SurfaceSpec`.
    "PointCloud",
    "TriSurface",
    "Polyline",
    "Box",
    "check_surface_data",
    "MeshOptions",
    "SurfaceSpec",
    "WellSpec",
    "UnitSpec",
    "Model",
    "Realization",
    "Stratigraphy",
    "model_hash",
    "load_model",
    "model_from_dict",
    "export_formats",
    "ROLES",
    "BOUNDARY_METHODS",
    "UNFOLD_METHODS",
    "INTERPOLATIONS",
    "MESHERS",
    "OPTIMIZERS",
    "EXPORT_FORMATS",
    "RELATIONS",
    "ON_CROSSING",
]

Role = Literal["horizon", "fault", "boundary"]
BoundaryMethod = Literal["auto", "convex", "alpha", "angular_gap", "mesh"]
UnfoldMethod = Literal["auto", "pca", "isomap"]
Interpolation = Literal["tps", "idw"]
Mesher = Literal["tetgen", "tetwild"]
#: ``[mesh] optimize``: "mmg" (MMG3D's optimisation then a local repair, every surface kept), "tetgen" (TetGen's
#: own -O optimisation and dihedral bound), "none".
Optimizer = Literal["mmg", "tetgen", "none"]
#: ``[export] formats``: "vtu" (mesh.vtu + surfaces.vtu, always), "exodus" (mesh.exo), "gmsh" (mesh.msh),
#: "ogs" (ogs/<surface>.vtu boundary meshes), "stl" / "obj" (surfaces/<surface>.stl / .obj).
ExportFormat = Literal["vtu", "exodus", "gmsh", "ogs", "stl", "obj"]
#: ``[stratigraphy] relations``: how a horizon relates to the older ones below it (GemPy: ERODE, ONLAP; the
#: oldest horizon of the column is GemPy's BASEMENT).
Relation = Literal["conformable", "erode", "onlap"]
#: ``[stratigraphy] on_crossing``: what happens where two conformable horizons' fits cross inside the domain.
OnCrossing = Literal["resolve", "error"]

ROLES: tuple[str, ...] = get_args(Role)
BOUNDARY_METHODS: tuple[str, ...] = get_args(BoundaryMethod)
UNFOLD_METHODS: tuple[str, ...] = get_args(UnfoldMethod)
INTERPOLATIONS: tuple[str, ...] = get_args(Interpolation)
MESHERS: tuple[str, ...] = get_args(Mesher)
OPTIMIZERS: tuple[str, ...] = get_args(Optimizer)
EXPORT_FORMATS: tuple[str, ...] = get_args(ExportFormat)
RELATIONS: tuple[str, ...] = get_args(Relation)
ON_CROSSING: tuple[str, ...] = get_args(OnCrossing)

#: Triangle does not terminate for minimum angles above about 34 degrees.
MAX_MIN_ANGLE = 34.0
#: TetGen's radius-edge bound cannot go below the regular tetrahedron's sqrt(6)/4 ~ 0.612.
MIN_RADIUS_EDGE = 0.62
#: No tetrahedron has all dihedral angles above the regular one's arccos(1/3) ~ 70.53 degrees.
MAX_MIN_DIHEDRAL = 70.0
#: ``[mesh] radius_edge_bound`` when not given (with max_radius_edge above it, that): TetGen's own meshes reach
#: 1.8-2.1 next to preserved surfaces whatever its target, and the optimisation meets 2 on the demos.
DEFAULT_RADIUS_EDGE_BOUND = 2.0
#: Material ids are written as int32 (``MaterialIDs``).
MAX_MATERIAL_ID = 2**31 - 1
#: Default ``[mesh] max_elements``: tetrahedra + surface triangles + well nodes a run may plan (about 10 GB and an
#: hour of TetGen on one core).
MAX_ELEMENTS = 20_000_000
#: Second over first singular value of a surface's centred points below which they lie on a line: data snapped to
#: the data grid (1e-6 of the model) keep a spread of at least that much across any real surface.
COLLINEAR = 1e-7
#: Surface names with this prefix are reserved for the six faces of the domain box.
RESERVED_PREFIX = "domain_"


# --- field checks: each returns the normalised value or raises a ModelError naming label, key and value ----------


def _fail(label: str, key: str, value, problem: str) -> ModelError:
    if isinstance(value, np.generic):
        value = value.item()  # a plain number in the message, not np.float64(...)
    return ModelError(f"{label} {key} = {value!r}: {problem}")


def _number(label: str, key: str, value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise _fail(label, key, value, f"must be a number, not {type(value).__name__}")
    return float(value)


def _length(label: str, key: str, value, *, unit: str = "length (model units)") -> float:
    number = _number(label, key, value)
    if not (np.isfinite(number) and number > 0):
        raise _fail(label, key, value, f"must be a positive {unit}")
    return number


def _optional_length(label: str, key: str, value, **kwargs) -> float | None:
    return None if value is None else _length(label, key, value, **kwargs)


def _choice(label: str, key: str, value, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise _fail(label, key, value, f"must be one of {list(choices)}")
    return value


def _flag(label: str, key: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise _fail(label, key, value, "must be true or false")
    return bool(value)


def _name(kind: str, value) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ModelError(f"{kind} name = {value!r}: must be a non-empty string")
    return value


def _path(label: str, key: str, value) -> Path | None:
    if value is None or isinstance(value, Path):
        return value
    if not isinstance(value, (str, os.PathLike)):
        raise _fail(label, key, value, "must be a file path")
    return Path(value)


def _is_point(value) -> bool:
    """Whether ``value`` is a sequence of three numbers (bools are not numbers here)."""
    return isinstance(value, (list, tuple, np.ndarray)) and np.shape(value) == (3,) and all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_)) for v in value)


def _point(label: str, key: str, value) -> tuple[float, float, float]:
    if not _is_point(value) or not np.all(np.isfinite(np.asarray(value, dtype=float))):
        raise _fail(label, key, value, "must be a list of 3 finite numbers [x, y, z]")
    return tuple(float(v) for v in value)


def _names(label: str, key: str, value) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = (value,) if isinstance(value, str) else value
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise _fail(label, key, value, "must be a list of surface names")
    return tuple(names)


def _typed(label: str, key: str, value, kind: type) -> tuple:
    items = (value,) if isinstance(value, kind) else value
    if not isinstance(items, (list, tuple)) or not all(isinstance(v, kind) for v in items):
        raise ModelError(f"{label} {key} must be a list of {kind.__name__}, got {value!r:.200}")
    return tuple(items)


def export_formats(values, *, label: str = "[export] formats") -> tuple[str, ...]:
    """``values`` (a format name or a list of them) as a tuple, after checking each is in :data:`EXPORT_FORMATS`.

    Raises
    ------
    ModelError
        An unknown format; the message lists the available ones.
    """
    formats = (values,) if isinstance(values, str) else values
    if not isinstance(formats, (list, tuple)):
        raise ModelError(f"{label} = {values!r}: must be a list of format names; choose from {list(EXPORT_FORMATS)}")
    unknown = [f for f in formats if not isinstance(f, str) or f not in EXPORT_FORMATS]
    if unknown:
        raise ModelError(f"{label}: {unknown} are not available; choose from {list(EXPORT_FORMATS)} "
                         "(mesh.vtu, surfaces.vtu and summary.json are always written)")
    return tuple(formats)


def _set(obj, **values) -> None:
    for key, value in values.items():
        object.__setattr__(obj, key, value)


# --- the model ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Box:
    """An axis-aligned domain box (``[domain] box``); its six faces become boundary surfaces."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        if not (_is_point(self.lower) and _is_point(self.upper)):
            raise ModelError(f"[domain] box = lower {self.lower!r}, upper {self.upper!r}: give two corners of 3 "
                             "numbers each ([xmin, ymin, zmin, xmax, ymax, zmax] in a model file)")
        lower, upper = tuple(float(v) for v in self.lower), tuple(float(v) for v in self.upper)
        fix = "give [xmin, ymin, zmin, xmax, ymax, zmax] with each min < max"
        if not np.all(np.isfinite(lower + upper)):
            raise ModelError(f"[domain] box = {list(lower + upper)}: not finite; {fix}")
        empty = [f"{axis}min {lo:g} >= {axis}max {hi:g}" for axis, lo, hi in zip("xyz", lower, upper) if not lo < hi]
        if empty:
            raise ModelError(f"[domain] box = {list(lower + upper)}: empty ({', '.join(empty)}); {fix}")
        _set(self, lower=lower, upper=upper)

    @property
    def extent(self) -> np.ndarray:
        """Side lengths, shape (3,)."""
        return np.subtract(self.upper, self.lower)

    @property
    def volume(self) -> float:
        return float(np.prod(self.extent))

    @property
    def diagonal(self) -> float:
        return float(np.linalg.norm(self.extent))

    @property
    def corners(self) -> np.ndarray:
        """The eight corners, shape (8, 3)."""
        lo, hi = np.asarray(self.lower), np.asarray(self.upper)
        bits = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], dtype=bool)
        return np.where(bits, hi, lo)

    def contains(self, points: np.ndarray, *, tol: float = 0.0) -> np.ndarray:
        """Which of the (n, 3) points lie inside the box grown by ``tol``; shape (n,)."""
        points = np.asarray(points, dtype=float)
        return np.all((points >= np.subtract(self.lower, tol)) & (points <= np.add(self.upper, tol)), axis=1)

    def shifted(self, offset) -> "Box":
        offset = np.asarray(offset, dtype=float)
        return Box(tuple(np.add(self.lower, offset)), tuple(np.add(self.upper, offset)))

    def grown(self, margin: float) -> "Box":
        """The box grown by ``margin`` (model units) on every side."""
        return Box(tuple(np.subtract(self.lower, margin)), tuple(np.add(self.upper, margin)))


@dataclass(frozen=True)
class MeshOptions:
    """Global meshing options (``[mesh]``).

    Parameters
    ----------
    refine_length : float
        Target edge length of every surface without its own, model units.
    min_angle : float
        Triangle's minimum angle, degrees, in (0, 34].
    max_radius_edge : float
        TetGen's radius-edge quality bound, at least 0.62.
    mesher : {"tetgen", "tetwild"}
    max_volume : float, optional
        Largest tetrahedron volume; by default that of a regular tetrahedron
        of side ``refine_length``.
    preserve_surfaces : bool
        No Steiner points on the PLC facets (TetGen ``-Y``).
    max_elements : int
        Largest estimated mesh (tetrahedra + surface triangles + well nodes)
        a run may start (:func:`foldmesh.volume.estimate_size`); above it the
        run is refused before any expensive stage.
    optimize : {"mmg", "tetgen", "none"}
        Element optimisation after TetGen (see :mod:`foldmesh.volume.optimization`).
    min_dihedral : float
        Smallest dihedral angle asked for, degrees, in (0, 70]; reported in
        summary.json ``quality.bounds_met`` together with the radius-edge bound.
    radius_edge_bound : float, optional
        Largest radius-edge ratio the final mesh must meet (what
        ``quality.bounds_met.max_radius_edge`` reports against, what the
        optimisation aims at and what the CLI warns about); at least
        ``max_radius_edge``.  By default max(2, ``max_radius_edge``)
        (:attr:`final_radius_edge_bound`): ``max_radius_edge`` is TetGen's
        refinement target, which it cannot reach next to preserved surfaces.
    """

    refine_length: float = 50.0
    min_angle: float = 25.0
    max_radius_edge: float = 1.2
    mesher: Mesher = "tetgen"
    max_volume: float | None = None
    preserve_surfaces: bool = True
    max_elements: int = MAX_ELEMENTS
    optimize: Optimizer = "mmg"
    min_dihedral: float = 10.0
    radius_edge_bound: float | None = None

    @property
    def final_radius_edge_bound(self) -> float:
        """``radius_edge_bound``, or by default max(:data:`DEFAULT_RADIUS_EDGE_BOUND`, ``max_radius_edge``)."""
        if self.radius_edge_bound is not None:
            return self.radius_edge_bound
        return max(DEFAULT_RADIUS_EDGE_BOUND, self.max_radius_edge)

    def __post_init__(self) -> None:
        label = "[mesh]"
        min_angle = _number(label, "min_angle", self.min_angle)
        if not 0 < min_angle <= MAX_MIN_ANGLE:
            raise _fail(label, "min_angle", self.min_angle, f"must lie in (0, {MAX_MIN_ANGLE:g}] degrees "
                        f"(Triangle does not terminate above about {MAX_MIN_ANGLE:g})")
        radius_edge = _number(label, "max_radius_edge", self.max_radius_edge)
        if not (np.isfinite(radius_edge) and radius_edge >= MIN_RADIUS_EDGE):
            raise _fail(label, "max_radius_edge", self.max_radius_edge, f"must be at least {MIN_RADIUS_EDGE} (the "
                        "theoretical minimum is about 0.612); use 1.2 or more (2.0 for difficult models)")
        _set(self, refine_length=_length(label, "refine_length", self.refine_length), min_angle=min_angle,
             max_radius_edge=radius_edge, mesher=_choice(label, "mesher", self.mesher, MESHERS),
             max_volume=_optional_length(label, "max_volume", self.max_volume, unit="volume (model units cubed)"),
             preserve_surfaces=_flag(label, "preserve_surfaces", self.preserve_surfaces),
             max_elements=_count(label, "max_elements", self.max_elements),
             optimize=_choice(label, "optimize", self.optimize, OPTIMIZERS))
        dihedral = _number(label, "min_dihedral", self.min_dihedral)
        if not (np.isfinite(dihedral) and 0 < dihedral <= MAX_MIN_DIHEDRAL):
            raise _fail(label, "min_dihedral", self.min_dihedral, f"must lie in (0, {MAX_MIN_DIHEDRAL:g}] degrees (the "
                        "regular tetrahedron's is 70.53); 10 is reached on the demos")
        _set(self, min_dihedral=dihedral)
        if self.radius_edge_bound is not None:
            bound = _number(label, "radius_edge_bound", self.radius_edge_bound)
            if not (np.isfinite(bound) and bound > MIN_RADIUS_EDGE and bound >= radius_edge):
                raise _fail(label, "radius_edge_bound", self.radius_edge_bound, f"must be finite, above "
                            f"{MIN_RADIUS_EDGE} and at least max_radius_edge = {radius_edge:g} (TetGen's target; the "
                            f"final mesh cannot be better than it is asked to be); leave it out for "
                            f"max({DEFAULT_RADIUS_EDGE_BOUND:g}, max_radius_edge)")
            _set(self, radius_edge_bound=bound)


def _count(label: str, key: str, value) -> int:
    integer = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if isinstance(value, (float, np.floating)) and np.isfinite(value) and value == int(value):
        integer, value = True, int(value)
    if not (integer and value > 0):
        raise _fail(label, key, value, "must be a positive whole number")
    return int(value)


@dataclass(frozen=True)
class SurfaceSpec:
    """One ``[[surface]]``: a horizon, fault or boundary surface.

    ``data`` lets Python users pass a :class:`~foldmesh.datatypes.PointCloud` or
    :class:`~foldmesh.datatypes.TriSurface` instead of a file; one of
    ``source`` and ``data`` is needed.  ``depth_sigma`` and
    ``correlation_length`` (model units, both or neither) make the surface
    uncertain: a model run as realization k (:class:`Realization`, ``foldmesh
    batch --realizations``) moves its data vertically by a smooth random field
    of that standard deviation and correlation length
    (:func:`foldmesh.geometry.random_field.depth_field`).  A triangulated
    source made of several separate pieces is meshed as surfaces
    ``NAME.1 ... NAME.k`` (largest first, each its own facet marker;
    :func:`foldmesh.io.load.split_sources`); ``merge_pieces = True`` keeps one
    marker, named ``NAME``, for all of them.
    """

    name: str
    source: Path | None = None
    role: Role = "horizon"
    as_points: bool = False
    boundary: BoundaryMethod = "auto"
    unfold: UnfoldMethod = "auto"
    interpolation: Interpolation = "tps"
    refine_length: float | None = None
    smoothing: float | str = 0.0
    extend: bool = True
    bounded_by: tuple[str, ...] | None = None
    depth_sigma: float | None = None
    correlation_length: float | None = None
    merge_pieces: bool = False
    data: Any = None

    def __post_init__(self) -> None:
        name = _name("[[surface]]", self.name)
        label = f"surface {name!r}"
        if name.startswith(RESERVED_PREFIX):
            raise ModelError(f"{label}: names starting with {RESERVED_PREFIX!r} are reserved for the faces of the "
                             "domain box; rename the surface")
        if self.source is None and self.data is None:
            raise ModelError(f"{label} has no source: give `source` (a data file) or `data` (a PointCloud or "
                             "TriSurface)")
        if self.data is not None:
            check_surface_data(label, self.data)
        smoothing = _smoothing(label, self.smoothing)
        _set(self, source=_path(label, "source", self.source), role=_choice(label, "role", self.role, ROLES),
             as_points=_flag(label, "as_points", self.as_points),
             boundary=_choice(label, "boundary", self.boundary, BOUNDARY_METHODS),
             unfold=_choice(label, "unfold", self.unfold, UNFOLD_METHODS),
             interpolation=_choice(label, "interpolation", self.interpolation, INTERPOLATIONS),
             refine_length=_optional_length(label, "refine_length", self.refine_length), smoothing=smoothing,
             extend=_flag(label, "extend", self.extend), merge_pieces=_flag(label, "merge_pieces", self.merge_pieces),
             bounded_by=_names(label, "bounded_by", self.bounded_by),
             depth_sigma=_optional_length(label, "depth_sigma", self.depth_sigma, unit="standard deviation "
                                          "(model units)"),
             correlation_length=_optional_length(label, "correlation_length", self.correlation_length))
        if (self.depth_sigma is None) != (self.correlation_length is None):
            given, missing = (("depth_sigma", "correlation_length") if self.depth_sigma is not None
                              else ("correlation_length", "depth_sigma"))
            raise ModelError(f"{label}: {given} is given but {missing} is not; realizations perturb a surface by a "
                             "smooth random depth field that needs both (a standard deviation and a correlation "
                             "length, model units)")
        if self.boundary == "mesh" and (self.as_points or isinstance(self.data, PointCloud)):
            raise ModelError(f"{label}: boundary = \"mesh\" needs a triangulated source (its edges used by one "
                             "triangle are the boundary), but "
                             + ("as_points = true" if self.as_points else "its data hold only points")
                             + '; use boundary = "alpha" or "convex" for a cloud')


def _smoothing(label: str, value) -> float | str:
    if value == "auto":
        return "auto"
    problem = 'must be a finite number >= 0 (0 interpolates exactly) or "auto" (chosen from the data\'s noise)'
    if isinstance(value, str):
        raise _fail(label, "smoothing", value, problem)
    smoothing = _number(label, "smoothing", value)
    if not (np.isfinite(smoothing) and smoothing >= 0):
        raise _fail(label, "smoothing", value, problem)
    return smoothing


def check_surface_data(label: str, data) -> None:
    """Surface data (in memory, or as read from a file): a PointCloud or TriSurface of at least 3 finite points.

    Raises
    ------
    ModelError
        Naming ``label`` (the surface, and the file it came from) and the fix.
    """
    if not isinstance(data, (PointCloud, TriSurface)):
        raise ModelError(f"{label} data must be a PointCloud or a TriSurface, got {type(data).__name__}")
    points = data.points if isinstance(data, PointCloud) else data.vertices
    bad = ~np.all(np.isfinite(points), axis=1)
    if np.any(bad):
        raise ModelError(f"{label}: {int(bad.sum())} point(s) with NaN or infinite coordinates "
                         f"(first: row {int(np.flatnonzero(bad)[0]) + 1}); remove or fill those rows")
    if len(points) < 3:
        raise ModelError(f"{label}: {len(points)} point(s) given, at least 3 are needed")
    distinct = np.unique(points, axis=0)
    if len(distinct) < 3:
        raise ModelError(f"{label}: its {len(points)} points are only {len(distinct)} distinct point(s) "
                         f"(first {[float(f'{c:.10g}') for c in distinct[0]]}); a surface needs at least 3 points "
                         "that span an area — check the file's columns")
    centred = distinct - distinct.mean(axis=0)
    spread = np.linalg.svd(centred[:: max(1, len(centred) // 100000)], compute_uv=False)
    if spread[1] <= COLLINEAR * spread[0]:
        raise ModelError(f"{label}: its {len(distinct)} distinct points lie on one straight line (from "
                         f"{[float(f'{c:.10g}') for c in distinct[0]]} to {[float(f'{c:.10g}') for c in distinct[-1]]}); "
                         "a surface needs points that span an area — check the file's columns")


@dataclass(frozen=True)
class WellSpec:
    """One ``[[well]]``: a trajectory given as ordered x, y, z rows.

    ``data`` (a :class:`~foldmesh.datatypes.Polyline` or an (n, 3) array,
    stored as a Polyline) replaces the file for Python users.
    """

    name: str
    source: Path | None = None
    refine_length: float | None = None
    data: Any = None

    def __post_init__(self) -> None:
        name = _name("[[well]]", self.name)
        label = f"well {name!r}"
        if self.source is None and self.data is None:
            raise ModelError(f"{label} has no source: give `source` (x, y, z rows in order) or `data` (a Polyline)")
        data = self.data
        if data is not None and not isinstance(data, Polyline):
            try:
                data = Polyline(np.asarray(data, dtype=float), name=name)
            except (InputError, TypeError, ValueError) as exc:
                raise ModelError(f"{label} data: {exc}") from None
        if data is not None and (len(data.points) < 2 or not np.all(np.isfinite(data.points))):
            raise ModelError(f"{label}: a trajectory needs at least 2 finite x, y, z rows, got {len(data.points)} "
                             "rows" + ("" if np.all(np.isfinite(data.points)) else " with NaN or infinite values"))
        _set(self, source=_path(label, "source", self.source), data=data,
             refine_length=_optional_length(label, "refine_length", self.refine_length))


@dataclass(frozen=True)
class UnitSpec:
    """One ``[[unit]]``: a geological unit named by one or more seed points.

    ``seeds`` is a list of (x, y, z) points, one per compartment of the unit
    (e.g. both sides of a fault); a unit without seeds names no compartment.
    """

    name: str
    material_id: int
    seeds: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        name = _name("[[unit]]", self.name)
        label = f"unit {name!r}"
        mid = self.material_id
        integer = isinstance(mid, (int, np.integer)) and not isinstance(mid, (bool, np.bool_))
        if not (integer and 0 <= mid <= MAX_MATERIAL_ID):
            raise _fail(label, "material_id", mid,
                        f"must be an integer in 0..{MAX_MATERIAL_ID} (MaterialIDs are int32)")
        seeds = self.seeds
        sequence = (list, tuple, np.ndarray)
        if not isinstance(seeds, sequence) or (len(seeds) == 3 and not isinstance(seeds[0], sequence)):
            raise _fail(label, "seeds", seeds, "must be a list of [x, y, z] points (one seed: seeds=[(x, y, z)])")
        _set(self, material_id=int(mid), seeds=tuple(_point(label, f"seed #{k + 1}", p) for k, p in enumerate(seeds)))


@dataclass(frozen=True)
class Realization:
    """Realization ``index`` of an ensemble drawn with ``seed``: which random depth fields perturb the surfaces.

    The fields depend only on (``seed``, ``index``, surface name), so the same
    realization gives the same mesh on any machine.
    """

    seed: int = 0
    index: int = 0

    def __post_init__(self) -> None:
        for key in ("seed", "index"):
            value = getattr(self, key)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
                raise _fail("realization", key, value, "must be an integer >= 0")
        _set(self, seed=int(self.seed), index=int(self.index))


@dataclass(frozen=True)
class Stratigraphy:
    """The stratigraphic column (``[stratigraphy]``): the order of the horizons and how each meets the older ones.

    Parameters
    ----------
    order : tuple of str, optional
        Every horizon of the model, youngest (top) first.  Default: inferred
        from the data (which horizon lies above which where both have data),
        written to summary.json.
    relations : dict
        (Stored as a tuple of ``(name, relation)`` pairs.)  Horizon name -> ``"conformable"`` (default), ``"erode"`` (an
        unconformity: every older horizon's part above it is cut away) or
        ``"onlap"`` (it ends against the older horizons it meets).
    min_thickness : float
        Where conformable horizons would come closer than this (model units)
        or cross, the one whose data do not constrain the place is moved
        smoothly away from the other; where its data are too close for that,
        the two touch.  0 (default): they touch wherever they would cross.
    on_crossing : {"resolve", "error"}
        Where two conformable horizons' fits cross inside the domain (a data
        gap, an extension): "resolve" makes one end against the other (the
        one whose data do not constrain the crossing) and warns; "error"
        refuses the model.
    """

    order: tuple[str, ...] | None = None
    relations: dict | tuple = ()
    on_crossing: OnCrossing = "resolve"
    min_thickness: float = 0.0

    def __post_init__(self) -> None:
        label = "[stratigraphy]"
        order = _names(label, "order", self.order)
        if order is not None:
            seen = [n for k, n in enumerate(order) if n in order[:k]]
            if seen:
                raise ModelError(f"{label} order = {list(order)}: {seen[0]!r} is listed twice; list every horizon "
                                 "once, youngest first")
        relations = self.relations
        if isinstance(relations, tuple) and all(isinstance(p, tuple) and len(p) == 2 for p in relations):
            relations = dict(relations)  # as stored (replace() validates again)
        if not isinstance(relations, dict) or not all(isinstance(k, str) for k in relations):
            raise _fail(label, "relations", relations, 'must be a table of horizon name = "conformable" | "erode" | '
                        '"onlap"')
        # Stored as (name, relation) pairs: the model stays hashable.
        relations = tuple((k, _choice(label, f"relations.{k}", v, RELATIONS)) for k, v in relations.items())
        thickness = _number(label, "min_thickness", self.min_thickness)
        if not (np.isfinite(thickness) and thickness >= 0):
            raise _fail(label, "min_thickness", self.min_thickness, "must be a finite length >= 0 (model units; 0: "
                        "horizons touch where they would cross)")
        _set(self, order=order, relations=relations, min_thickness=thickness,
             on_crossing=_choice(label, "on_crossing", self.on_crossing, ON_CROSSING))

    def relation(self, name: str) -> str:
        """How horizon ``name`` meets the older horizons."""
        return dict(self.relations).get(name, "conformable")

    def check(self, surfaces: tuple["SurfaceSpec", ...]) -> None:
        """Refuse a column naming a surface that is not a horizon of the model, or leaving one out."""
        horizons = [s.name for s in surfaces if s.role == "horizon"]
        named = [("order", n) for n in self.order or ()] + [("relations", n) for n, _ in self.relations]
        for key, name in named:
            if name not in horizons:
                raise ModelError(f"[stratigraphy] {key} names {name!r}, which is not a horizon of the model; the "
                                 f"horizons: {horizons}")
        missing = [n for n in horizons if self.order is not None and n not in self.order]
        if missing:
            raise ModelError(f"[stratigraphy] order = {list(self.order)} leaves out the horizon(s) {missing}; list "
                             "every horizon, youngest first (or leave order out to infer it from the data)")


@dataclass(frozen=True)
class Model:
    """A complete model: domain, options, surfaces, wells and units.

    ``domain`` may be ``None`` while the model is built or inspected; meshing
    needs one (see :meth:`require_domain`).  ``realization`` (set by ``foldmesh
    batch --realizations``) perturbs the surfaces that declare ``depth_sigma``.
    """

    name: str
    surfaces: tuple[SurfaceSpec, ...]
    domain: Box | None = None
    mesh: MeshOptions = field(default_factory=MeshOptions)
    wells: tuple[WellSpec, ...] = ()
    units: tuple[UnitSpec, ...] = ()
    path: Path | None = None
    export: tuple[str, ...] = ("vtu",)
    realization: Realization | None = None
    stratigraphy: Stratigraphy = field(default_factory=Stratigraphy)

    def __post_init__(self) -> None:
        name = _name("[model]", self.name)
        label = f"model {name!r}"
        if self.realization is not None and not isinstance(self.realization, Realization):
            raise ModelError(f"{label}: realization must be a Realization, got {type(self.realization).__name__}")
        if self.domain is not None and not isinstance(self.domain, Box):
            raise ModelError(f"{label}: domain must be a Box, got {type(self.domain).__name__}")
        if not isinstance(self.mesh, MeshOptions):
            raise ModelError(f"{label}: mesh must be MeshOptions, got {type(self.mesh).__name__}")
        _set(self, surfaces=_typed(label, "surfaces", self.surfaces, SurfaceSpec),
             wells=_typed(label, "wells", self.wells, WellSpec), units=_typed(label, "units", self.units, UnitSpec),
             export=export_formats(self.export), path=_path(label, "path", self.path))
        if not self.surfaces:
            raise ModelError(f"{label} has no [[surface]]: add at least one surface with a source file")
        _check_unique("surface", [s.name for s in self.surfaces])
        _check_unique("well", [w.name for w in self.wells])
        _check_unique("unit", [u.name for u in self.units])
        _check_bounded_by(self.surfaces)
        if not isinstance(self.stratigraphy, Stratigraphy):
            raise ModelError(f"{label}: stratigraphy must be a Stratigraphy, got {type(self.stratigraphy).__name__}")
        self.stratigraphy.check(self.surfaces)
        ids = [u.material_id for u in self.units]
        if len(set(ids)) != len(ids):
            # Several units may not share an id: one unit already takes several seeds.
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise ModelError(f"material_id {dup} used by more than one [[unit]]: give each unit its own id, "
                             "and list several compartments of one unit under its `seeds`")
        if self.mesh.mesher == "tetwild" and self.wells:
            raise ModelError(f"{label}: mesher = \"tetwild\" cannot keep [[well]] {self.wells[0].name!r} as mesh "
                             'edges (fTetWild moves input vertices); use mesher = "tetgen", or remove the wells')
        if self.domain is not None:
            for unit in self.units:
                outside = [list(p) for p in unit.seeds if not self.domain.contains(np.array([p]))[0]]
                if outside:
                    raise ModelError(f"unit {unit.name!r}: seed {outside[0]} lies outside the domain box "
                                     f"{list(self.domain.lower + self.domain.upper)}; put each seed inside the "
                                     "compartment it names")

    def require_domain(self) -> Box:
        """The domain box, which meshing needs, after checking that the refine lengths fit in it.

        Raises
        ------
        ModelError
            The model has no ``[domain] box``, or a refine length (global, a
            surface's or a well's) is longer than the box's longest side.
        """
        if self.domain is None:
            raise ModelError(f"model {self.name!r} has no [domain] box; give `box = [xmin, ymin, zmin, xmax, ymax, "
                             "zmax]` (models closed by their own boundary surfaces are not supported yet)")
        _check_lengths(self)
        return self.domain

    def refine_length(self, surface: SurfaceSpec) -> float:
        """The target edge length of a surface (its own, else the model's)."""
        return surface.refine_length if surface.refine_length is not None else self.mesh.refine_length

    def shifted(self, offset) -> "Model":
        """The same model translated by ``offset`` (3,): for tests of scale independence."""
        offset = np.asarray(offset, dtype=float)

        def move(data):
            if isinstance(data, PointCloud):
                return PointCloud(data.points + offset, data.name)
            if isinstance(data, TriSurface):
                return TriSurface(data.vertices + offset, data.faces, data.name)
            if isinstance(data, Polyline):
                return Polyline(data.points + offset, data.closed, data.name)
            raise ModelError("Model.shifted needs in-memory data (SurfaceSpec.data, WellSpec.data)")

        return replace(
            self,
            domain=self.domain.shifted(offset) if self.domain else None,
            surfaces=tuple(replace(s, data=move(s.data)) for s in self.surfaces),
            wells=tuple(replace(w, data=move(w.data)) for w in self.wells),
            units=tuple(replace(u, seeds=tuple(tuple(np.add(p, offset)) for p in u.seeds)) for u in self.units),
        )


def _check_lengths(model: Model) -> None:
    """Refuse refine lengths longer than the domain: they cannot resolve it (and once sent TetGen astray)."""
    largest = float(model.domain.extent.max())
    lengths = [("[mesh] refine_length", model.mesh.refine_length)]
    lengths += [(f"surface {s.name!r} refine_length", s.refine_length) for s in model.surfaces if s.refine_length]
    lengths += [(f"well {w.name!r} refine_length", w.refine_length) for w in model.wells if w.refine_length]
    for label, length in lengths:
        if length > largest:
            raise ModelError(f"{label} = {length:g} is longer than the domain box (its longest side is {largest:g}): "
                             f"use at most {largest:g}, e.g. {largest / 10:g} for ten elements along it")
def model_hash(model: Model) -> str:
    """A SHA-256 of what the model's mesh depends on: every option, and the bytes of every source file or array.

    The model file's own path and the sources' paths are left out (a copied
    model with the same data has the same hash); ``foldmesh batch`` resumes a
    task whose ``summary.json`` holds this hash.
    """
    digest = hashlib.sha256()

    def feed(value):
        if isinstance(value, Path):
            digest.update(b"file:")
            try:
                digest.update(hashlib.sha256(value.read_bytes()).digest())
            except OSError:
                digest.update(b"unreadable")  # the run itself will fail naming the file
            return "file"
        if isinstance(value, np.ndarray):
            digest.update(value.dtype.str.encode() + str(value.shape).encode() + np.ascontiguousarray(value).tobytes())
            return "array"
        if hasattr(value, "__dataclass_fields__"):
            return {f.name: feed(getattr(value, f.name)) for f in fields(value)}
        if isinstance(value, (list, tuple)):
            return [feed(v) for v in value]
        return value

    options = {f.name: feed(getattr(model, f.name)) for f in fields(model) if f.name != "path"}
    digest.update(json.dumps(options, sort_keys=True, default=repr).encode())
    return digest.hexdigest()


def _check_unique(kind: str, names: list[str]) -> None:
    seen = set()
    for name in names:
        if name in seen:
            raise ModelError(f"two [[{kind}]] entries are named {name!r}: names must be unique")
        seen.add(name)


def _check_bounded_by(surfaces: tuple[SurfaceSpec, ...]) -> None:
    faults = [s.name for s in surfaces if s.role == "fault"]
    for s in surfaces:
        bad = [n for n in s.bounded_by or () if n not in faults or n == s.name]
        if bad:
            others = [f for f in faults if f != s.name]
            raise ModelError(f"surface {s.name!r} bounded_by = {list(s.bounded_by)}: {bad} "
                             f"{'is not a fault' if len(bad) == 1 else 'are not faults'} of the model; name "
                             f"[[surface]] entries with role = \"fault\" (the faults: {others})")


# --- TOML --------------------------------------------------------------------------------------

_TABLES = {"model", "domain", "mesh", "surface", "well", "unit", "export", "stratigraphy"}
#: Keys each table may hold; their values are checked by the dataclasses.
_KEYS = {
    "model": {"name"},
    "domain": {"box"},
    "mesh": {f.name for f in fields(MeshOptions)},
    "surface": {f.name for f in fields(SurfaceSpec)} - {"data"},
    "well": {f.name for f in fields(WellSpec)} - {"data"},
    "unit": {"name", "material_id", "seed", "seeds"},
    "export": {"formats"},
    "stratigraphy": {f.name for f in fields(Stratigraphy)},
}


def load_model(path) -> Model:
    """Read and validate a model file.

    Parameters
    ----------
    path : str or Path
        A TOML file as described in ``DESIGN.md``.  Source paths inside it are
        relative to the file.

    Returns
    -------
    Model

    Raises
    ------
    ModelError
        The file is missing, is not TOML, or does not follow the schema; the
        message starts with the file's path.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"model file {str(path)!r} does not exist: check the path")
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: not a valid TOML file ({exc}); fix the syntax at the place named") from None
    except OSError as exc:
        raise ModelError(f"{path}: cannot be read ({exc.strerror or exc}); check its permissions") from None
    return model_from_dict(document, base=path.parent, where=str(path), path=path)


@contextmanager
def _located(where: str):
    """Prefix every ModelError raised inside with ``where`` (the model file)."""
    try:
        yield
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None


def model_from_dict(document: dict, *, base=".", where: str = "model", path: Path | None = None) -> Model:
    """Build a :class:`Model` from a parsed model document (the TOML as a dict).

    Sources are resolved against ``base``; every error message starts with ``where``.
    """
    with _located(where):
        base = Path(base)
        unknown = set(document) - _TABLES
        if unknown:
            raise ModelError(f"unknown table(s) {sorted(unknown)}; allowed: {sorted(_TABLES)}")
        model_table = _table(document, "model")
        domain_table = _table(document, "domain")
        mesh = MeshOptions(**_table(document, "mesh"))
        surfaces = tuple(_surface(t, i, base) for i, t in enumerate(_array(document, "surface")))
        wells = tuple(_well(t, i, base) for i, t in enumerate(_array(document, "well")))
        units = tuple(_unit(t, i) for i, t in enumerate(_array(document, "unit")))
        formats = _table(document, "export").get("formats", ["vtu"])
        domain = _box(domain_table["box"]) if "box" in domain_table else None
        column = Stratigraphy(**_table(document, "stratigraphy"))
        return Model(name=model_table.get("name", path.stem if path else "model"), surfaces=surfaces, domain=domain,
                     mesh=mesh, wells=wells, units=units, path=path, export=formats, stratigraphy=column)


def _table(document: dict, key: str) -> dict:
    table = document.get(key, {})
    if not isinstance(table, dict):
        raise ModelError(f"[{key}] must be a table, got {type(table).__name__}; write it as [{key}]")
    return _checked(table, key, f"[{key}]")


def _array(document: dict, key: str) -> list[dict]:
    items = document.get(key, [])
    if isinstance(items, dict) or not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
        raise ModelError(f"{key} must be an array of tables; write each one as [[{key}]]")
    return [_checked(t, key, f"[[{key}]] #{i + 1}") for i, t in enumerate(items)]


def _checked(table: dict, kind: str, label: str) -> dict:
    allowed = _KEYS[kind]
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ModelError(f"{label} has unknown key(s) {unknown}; allowed keys: {sorted(allowed)}")
    return table


def _box(value) -> Box:
    numbers = isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not numbers or len(value) != 6:
        raise ModelError(f"[domain] box = {value!r} must be a list of 6 finite numbers "
                         "[xmin, ymin, zmin, xmax, ymax, zmax]")
    return Box(tuple(value[:3]), tuple(value[3:]))


def _source(table: dict, base: Path, label: str) -> Path:
    if "source" not in table:
        raise ModelError(f"{label} has no `source`: give the data file, relative to the model file")
    if not isinstance(table["source"], str):
        raise ModelError(f"{label} source = {table['source']!r}: must be a file path (a string)")
    source = (base / table["source"]).resolve()
    if not source.is_file():
        raise ModelError(f"{label} source {table['source']!r} not found (looked for {source}); "
                         "paths are relative to the model file")
    return source


def _surface(table: dict, index: int, base: Path) -> SurfaceSpec:
    if "name" not in table:
        raise ModelError(f"[[surface]] #{index + 1} has no `name`: give every surface a unique name")
    return SurfaceSpec(**{**table, "source": _source(table, base, f"surface {table['name']!r}")})


def _well(table: dict, index: int, base: Path) -> WellSpec:
    if "name" not in table:
        raise ModelError(f"[[well]] #{index + 1} has no `name`: give every well a unique name")
    return WellSpec(**{**table, "source": _source(table, base, f"well {table['name']!r}")})


def _unit(table: dict, index: int) -> UnitSpec:
    for key in ("name", "material_id"):
        if key not in table:
            raise ModelError(f"[[unit]] #{index + 1} has no `{key}`: every unit needs a name and a material_id")
    seeds = table.get("seeds", [])
    if not isinstance(seeds, list):
        raise ModelError(f"unit {table['name']!r} seeds = {seeds!r}: must be a list of [x, y, z] points")
    seeds = ([table["seed"]] if "seed" in table else []) + seeds
    return UnitSpec(name=table["name"], material_id=table["material_id"], seeds=tuple(seeds))
