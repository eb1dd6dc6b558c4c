"""The model: what the user asks foldmesh to mesh.

A model is read from a TOML file (see ``DESIGN.md``) by :func:`load_model`, or
built in Python from the dataclasses below.  Validation happens here, once:
unknown keys are listed with the allowed ones, wrong types and values say what
was expected, and source paths are resolved against the model file.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from foldmesh.errors import ModelError

__all__ = [
    "Box",
    "MeshOptions",
    "SurfaceSpec",
    "WellSpec",
    "UnitSpec",
    "Model",
    "load_model",
    "model_from_dict",
    "ROLES",
    "BOUNDARY_METHODS",
    "UNFOLD_METHODS",
    "INTERPOLATIONS",
    "MESHERS",
    "EXPORT_FORMATS",
]

ROLES = ("horizon", "fault", "boundary")
BOUNDARY_METHODS = ("auto", "convex", "alpha", "angular_gap", "mesh")
UNFOLD_METHODS = ("auto", "pca", "isomap")
INTERPOLATIONS = ("tps", "idw")
MESHERS = ("tetgen", "tetwild")
#: ``[export] formats``: "vtu" (mesh.vtu + surfaces.vtu, always), "exodus" (mesh.exo), "gmsh" (mesh.msh),
#: "ogs" (ogs/<surface>.vtu boundary meshes), "stl" / "obj" (surfaces/<surface>.stl / .obj).
EXPORT_FORMATS = ("vtu", "exodus", "gmsh", "ogs", "stl", "obj")

Role = Literal["horizon", "fault", "boundary"]


@dataclass(frozen=True)
class Box:
    """An axis-aligned domain box; its six faces become boundary surfaces."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        lower = tuple(float(v) for v in self.lower)
        upper = tuple(float(v) for v in self.upper)
        if not all(np.isfinite(lower + upper)) or any(lo >= hi for lo, hi in zip(lower, upper)):
            raise ModelError(
                f"domain box {list(lower) + list(upper)} is empty or not finite: "
                "give [xmin, ymin, zmin, xmax, ymax, zmax] with each min < max"
            )
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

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


@dataclass(frozen=True)
class MeshOptions:
    """Global meshing options (``[mesh]``)."""

    refine_length: float = 50.0
    min_angle: float = 25.0
    max_radius_edge: float = 1.2
    mesher: Literal["tetgen", "tetwild"] = "tetgen"
    max_volume: float | None = None
    preserve_surfaces: bool = True


@dataclass(frozen=True)
class SurfaceSpec:
    """One ``[[surface]]``: a horizon, fault or boundary surface.

    ``data`` lets Python users pass a :class:`~foldmesh.datatypes.PointCloud` or
    :class:`~foldmesh.datatypes.TriSurface` instead of a file.
    """

    name: str
    source: Path | None = None
    role: Role = "horizon"
    as_points: bool = False
    boundary: str = "auto"
    unfold: str = "auto"
    interpolation: str = "tps"
    refine_length: float | None = None
    smoothing: float = 0.0
    extend: bool = True
    bounded_by: tuple[str, ...] | None = None
    data: Any = None


@dataclass(frozen=True)
class WellSpec:
    """One ``[[well]]``: a trajectory given as ordered x, y, z rows."""

    name: str
    source: Path | None = None
    refine_length: float | None = None
    data: Any = None


@dataclass(frozen=True)
class UnitSpec:
    """One ``[[unit]]``: a geological unit named by one or more seed points."""

    name: str
    material_id: int
    seeds: tuple[tuple[float, float, float], ...] = ()


@dataclass(frozen=True)
class Model:
    """A complete model: domain, options, surfaces, wells and units."""

    name: str
    surfaces: tuple[SurfaceSpec, ...]
    domain: Box | None = None
    mesh: MeshOptions = field(default_factory=MeshOptions)
    wells: tuple[WellSpec, ...] = ()
    units: tuple[UnitSpec, ...] = ()
    path: Path | None = None
    export: tuple[str, ...] = ("vtu",)

    def __post_init__(self) -> None:
        object.__setattr__(self, "surfaces", tuple(self.surfaces))
        object.__setattr__(self, "wells", tuple(self.wells))
        object.__setattr__(self, "units", tuple(self.units))
        object.__setattr__(self, "export", (self.export,) if isinstance(self.export, str) else tuple(self.export))
        unknown_formats = [f for f in self.export if f not in EXPORT_FORMATS]
        if unknown_formats:
            raise ModelError(f"model {self.name!r}: export formats {unknown_formats} are not available; choose from "
                             f"{list(EXPORT_FORMATS)} (mesh.vtu, surfaces.vtu and summary.json are always written)")
        _check_unique("surface", [s.name for s in self.surfaces])
        _check_unique("well", [w.name for w in self.wells])
        _check_unique("unit", [u.name for u in self.units])
        if not self.surfaces:
            raise ModelError(f"model {self.name!r} has no [[surface]]: add at least one surface with a source file")
        names = {s.name for s in self.surfaces}
        for s in self.surfaces:
            unknown = sorted(set(s.bounded_by or ()) - names)
            if unknown or s.name in (s.bounded_by or ()):
                raise ModelError(f"surface {s.name!r}: bounded_by names {unknown or [s.name]}, which is not another "
                                 f"surface of the model; choose from {sorted(names - {s.name})}")
        ids = [u.material_id for u in self.units]
        if len(set(ids)) != len(ids):
            # Several units may not share an id: one unit already takes several seeds.
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise ModelError(f"material_id {dup} used by more than one [[unit]]: give each unit its own id, "
                             "and list several compartments of one unit under its `seeds`")

    def refine_length(self, surface: SurfaceSpec) -> float:
        """The target edge length of a surface (its own, else the model's)."""
        return surface.refine_length if surface.refine_length is not None else self.mesh.refine_length

    def shifted(self, offset) -> "Model":
        """The same model translated by ``offset`` (3,): for tests of scale independence."""
        from foldmesh.datatypes import PointCloud, Polyline, TriSurface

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


def _check_unique(kind: str, names: list[str]) -> None:
    seen = set()
    for name in names:
        if name in seen:
            raise ModelError(f"two [[{kind}]] entries are named {name!r}: names must be unique")
        seen.add(name)


# --- TOML --------------------------------------------------------------------------------------

_TABLES = {"model", "domain", "mesh", "surface", "well", "unit", "export"}
_KEYS = {
    "model": {"name": str},
    "domain": {"box": list},
    "mesh": {
        "refine_length": float,
        "min_angle": float,
        "max_radius_edge": float,
        "mesher": str,
        "max_volume": float,
        "preserve_surfaces": bool,
    },
    "surface": {
        "name": str,
        "role": str,
        "source": str,
        "as_points": bool,
        "boundary": str,
        "unfold": str,
        "interpolation": str,
        "refine_length": float,
        "smoothing": float,
        "extend": bool,
        "bounded_by": list,
    },
    "well": {"name": str, "source": str, "refine_length": float},
    "unit": {"name": str, "material_id": int, "seed": list, "seeds": list},
    "export": {"formats": list},
}
_CHOICES = {
    ("surface", "role"): ROLES,
    ("surface", "boundary"): BOUNDARY_METHODS,
    ("surface", "unfold"): UNFOLD_METHODS,
    ("surface", "interpolation"): INTERPOLATIONS,
    ("mesh", "mesher"): MESHERS,
}
_POSITIVE = {("mesh", "refine_length"), ("mesh", "max_volume"), ("surface", "refine_length"), ("well", "refine_length")}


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
        The file is missing, is not TOML, or does not follow the schema.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"model file {str(path)!r} does not exist: check the path")
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: not a valid TOML file ({exc}); fix the syntax at the place named") from None
    return model_from_dict(document, base=path.parent, where=str(path), path=path)


def model_from_dict(document: dict, *, base=".", where: str = "model", path: Path | None = None) -> Model:
    """Validate a parsed model document (the TOML as a dict) and build a :class:`Model`."""
    base = Path(base)
    unknown = set(document) - _TABLES
    if unknown:
        raise ModelError(f"{where}: unknown table(s) {sorted(unknown)}; allowed: {sorted(_TABLES)}")
    model_table = _table(document, "model", where)
    mesh_table = _table(document, "mesh", where)
    domain_table = _table(document, "domain", where)
    surfaces = [_surface(t, i, base, where) for i, t in enumerate(_array(document, "surface", where))]
    wells = [_well(t, i, base, where) for i, t in enumerate(_array(document, "well", where))]
    units = [_unit(t, i, where) for i, t in enumerate(_array(document, "unit", where))]
    export = _table(document, "export", where)
    formats = export.get("formats", ["vtu"])
    unknown_formats = [f for f in formats if not isinstance(f, str) or f not in EXPORT_FORMATS]
    if unknown_formats:
        raise ModelError(f"{where}: [export] formats {unknown_formats} are not available; choose from "
                         f"{list(EXPORT_FORMATS)} (mesh.vtu, surfaces.vtu and summary.json are always written)")
    domain = None
    if "box" in domain_table:
        box = _floats(domain_table["box"], 6, f"{where}: [domain] box")
        domain = Box(tuple(box[:3]), tuple(box[3:]))
    mesh = MeshOptions(**mesh_table)
    if mesh.max_radius_edge < 0.62:
        raise ModelError(f"{where}: [mesh] max_radius_edge = {mesh.max_radius_edge} is below the theoretical "
                         "minimum of about 0.612; use 1.2 or more (2.0 for difficult models)")
    if not 0 < mesh.min_angle <= 34:
        raise ModelError(f"{where}: [mesh] min_angle = {mesh.min_angle} must lie in (0, 34] degrees "
                         "(Triangle does not terminate above about 34)")
    name = model_table.get("name", path.stem if path else "model")
    return Model(name=name, surfaces=tuple(surfaces), domain=domain, mesh=mesh, wells=tuple(wells),
                 units=tuple(units), path=path, export=tuple(formats))


def _table(document: dict, key: str, where: str) -> dict:
    table = document.get(key, {})
    if not isinstance(table, dict):
        raise ModelError(f"{where}: [{key}] must be a table, got {type(table).__name__}; write it as [{key}]")
    return _checked(table, key, where, f"[{key}]")


def _array(document: dict, key: str, where: str) -> list[dict]:
    items = document.get(key, [])
    if isinstance(items, dict) or not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
        raise ModelError(f"{where}: {key} must be an array of tables; write each one as [[{key}]]")
    return [_checked(t, key, where, f"[[{key}]] #{i + 1}") for i, t in enumerate(items)]


def _checked(table: dict, kind: str, where: str, label: str) -> dict:
    allowed = _KEYS[kind]
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ModelError(f"{where}: {label} has unknown key(s) {unknown}; allowed keys: {sorted(allowed)}")
    out = {}
    for key, value in table.items():
        expected = allowed[key]
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, expected) or (expected is not bool and isinstance(value, bool)):
            raise ModelError(f"{where}: {label} {key} = {value!r} must be of type {expected.__name__}")
        choices = _CHOICES.get((kind, key))
        if choices and value not in choices:
            raise ModelError(f"{where}: {label} {key} = {value!r} is not one of {list(choices)}")
        if (kind, key) in _POSITIVE and not value > 0:
            raise ModelError(f"{where}: {label} {key} = {value!r} must be a positive length")
        out[key] = value
    return out


def _floats(value, count: int | None, label: str) -> list[float]:
    ok = isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or (count is not None and len(value) != count) or not np.all(np.isfinite(value)):
        raise ModelError(f"{label} = {value!r} must be a list of {count} finite numbers")
    return [float(v) for v in value]


def _source(table: dict, base: Path, label: str) -> Path:
    if "source" not in table:
        raise ModelError(f"{label} has no `source`: give the data file, relative to the model file")
    source = (base / table["source"]).resolve()
    if not source.is_file():
        raise ModelError(f"{label} source {table['source']!r} not found (looked for {source}); "
                         "paths are relative to the model file")
    return source


def _surface(table: dict, index: int, base: Path, where: str) -> SurfaceSpec:
    label = f"{where}: [[surface]] #{index + 1}"
    if "name" not in table:
        raise ModelError(f"{label} has no `name`: give every surface a unique name")
    label = f"{where}: surface {table['name']!r}"
    fields = dict(table)
    fields["source"] = _source(table, base, label)
    if "bounded_by" in fields:
        names = fields["bounded_by"]
        if not all(isinstance(n, str) for n in names):
            raise ModelError(f"{label} bounded_by = {names!r} must be a list of surface names")
        fields["bounded_by"] = tuple(names)
    return SurfaceSpec(**fields)


def _well(table: dict, index: int, base: Path, where: str) -> WellSpec:
    if "name" not in table:
        raise ModelError(f"{where}: [[well]] #{index + 1} has no `name`: give every well a unique name")
    label = f"{where}: well {table['name']!r}"
    return WellSpec(name=table["name"], source=_source(table, base, label), refine_length=table.get("refine_length"))


def _unit(table: dict, index: int, where: str) -> UnitSpec:
    label = f"{where}: [[unit]] #{index + 1}"
    for key in ("name", "material_id"):
        if key not in table:
            raise ModelError(f"{label} has no `{key}`: every unit needs a name and a material_id")
    label = f"{where}: unit {table['name']!r}"
    if table["material_id"] < 0:
        raise ModelError(f"{label} material_id = {table['material_id']} must be >= 0")
    seeds = []
    if "seed" in table:
        seeds.append(tuple(_floats(table["seed"], 3, f"{label} seed")))
    if "seeds" in table:
        if not isinstance(table["seeds"], list):
            raise ModelError(f"{label} seeds must be a list of [x, y, z] points")
        seeds.extend(tuple(_floats(s, 3, f"{label} seeds")) for s in table["seeds"])
    return UnitSpec(name=table["name"], material_id=table["material_id"], seeds=tuple(seeds))
