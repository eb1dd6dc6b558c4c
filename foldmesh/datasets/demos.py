"""Seeded synthetic models, generated in code: the demo and the shapes tests use.

Every generator returns the model together with its analytic truth (horizon
functions, fault plane, unit volumes, surface areas), so that meshes can be
checked against exact values.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from foldmesh.datasets.folds import recumbent_fold_model
from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec

__all__ = [
    "Horizon", "Fault", "Truth", "layered_model", "demo_model", "dying_fault_model", "fault_offset_model",
    "fracture_well_model", "write_model", "DEMOS",
]


@dataclass(frozen=True)
class Horizon:
    """An anticlinal horizon ``z = base + amplitude cos(pi (x - xc) / half) + wave sin(2 pi y / wavelength)``."""

    name: str
    base: float
    amplitude: float
    wave: float
    xc: float
    half: float
    wavelength: float

    def __call__(self, x, y):
        return self.base + self.amplitude * np.cos(np.pi * (x - self.xc) / self.half) \
            + self.wave * np.sin(2 * np.pi * y / self.wavelength)

    def gradient(self, x, y):
        gx = -self.amplitude * np.pi / self.half * np.sin(np.pi * (x - self.xc) / self.half)
        gy = self.wave * 2 * np.pi / self.wavelength * np.cos(2 * np.pi * y / self.wavelength)
        return gx, gy


@dataclass(frozen=True)
class Fault:
    """A planar fault ``x = x0 + a (y - y0) + b (z - z0)``, reaching all walls it crosses."""

    name: str
    x0: float
    y0: float
    z0: float
    a: float
    b: float

    def __call__(self, y, z):
        return self.x0 + self.a * (y - self.y0) + self.b * (z - self.z0)


@dataclass(frozen=True)
class Truth:
    """Analytic facts of a generated model."""

    box: Box
    horizons: tuple[Horizon, ...]
    fault: Fault | None
    unit_volumes: dict[str, float]
    surface_areas: dict[str, float]


@lru_cache(maxsize=4)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def _integrate(box: Box, f, n: int = 160) -> float:
    """Gauss-Legendre rule (n x n nodes) of a smooth f(x, y) over the footprint of the box.

    The demo's surfaces are analytic: 160 nodes per axis integrate them to rounding (a 1200 x 1200 midpoint rule,
    90 times the evaluations, is 1e-7 off).
    """
    (x0, y0, _), (x1, y1, _) = box.lower, box.upper
    t, w = _gauss_legendre(n)
    x, y = x0 + 0.5 * (t + 1) * (x1 - x0), y0 + 0.5 * (t + 1) * (y1 - y0)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return float(np.einsum("i,j,ij->", w, w, f(xx, yy)) * 0.25 * (x1 - x0) * (y1 - y0))


def _sample_horizon(h: Horizon, box: Box, n: int, noise: float, rng, coverage: float) -> np.ndarray:
    lo, hi = np.asarray(box.lower[:2]), np.asarray(box.upper[:2])
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * coverage
    xy = mid - half + rng.random((n, 2)) * 2 * half
    z = h(xy[:, 0], xy[:, 1]) + noise * rng.standard_normal(n)
    return np.column_stack([xy, z])


def _sample_fault(f: Fault, box: Box, n: int, noise: float, rng) -> np.ndarray:
    (_, y0, z0), (_, y1, z1) = box.lower, box.upper
    y = y0 + rng.random(n) * (y1 - y0)
    z = z0 + rng.random(n) * (z1 - z0)
    return np.column_stack([f(y, z) + noise * rng.standard_normal(n), y, z])


def layered_model(
    *,
    box: Box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0)),
    horizons: tuple[Horizon, ...] | None = None,
    fault: Fault | None | bool = True,
    refine_length: float = 100.0,
    points_per_surface: int = 1500,
    noise: float = 2.0,
    coverage: float = 1.0,
    seed: int = 0,
    name: str = "anticline_fault",
) -> tuple[Model, Truth]:
    """A box with anticlinal horizons crosscut by an inclined fault, as noisy point clouds.

    Parameters
    ----------
    box : Box
    horizons : tuple of Horizon, optional
        Default: three anticlinal horizons (the paper's synthetic model 1).
    fault : Fault, bool or None
        ``True`` for the default fault dipping 70 degrees, striking 10 degrees
        off north; ``None`` or ``False`` for no fault.
    refine_length : float
    points_per_surface : int
    noise : float
        Standard deviation of the height noise, model units.
    coverage : float
        Fraction of the box footprint (per axis, centred) that the horizon
        data cover; below 1 the horizons must be extended to the walls.
    seed : int
    name : str

    Returns
    -------
    model : Model
        With in-memory point clouds and one unit per layer, seeded on both
        sides of the fault.
    truth : Truth
    """
    rng = np.random.default_rng(seed)
    (x0, y0, z0), (x1, y1, z1) = box.lower, box.upper
    lx, ly, lz = x1 - x0, y1 - y0, z1 - z0
    if horizons is None:
        horizons = tuple(
            Horizon(f"H{k + 1}", z0 + lz * frac, amp * lz, 0.025 * lz, x0 + lx / 2, lx / 2, ly)
            for k, (frac, amp) in enumerate([(0.22, 0.15), (0.48, 0.12), (0.76, 0.09)])
        )
    if fault is True:
        fault = Fault("F1", x0 + 0.55 * lx, y0 + ly / 2, z0 + lz / 2, np.tan(np.radians(10)),
                      1 / np.tan(np.radians(70)))
    fault = fault or None
    surfaces = [SurfaceSpec(h.name, role="horizon",
                            data=PointCloud(_sample_horizon(h, box, points_per_surface, noise, rng, coverage), h.name))
                for h in horizons]
    if fault is not None:
        pts = _sample_fault(fault, box, points_per_surface, noise / 2, rng)
        surfaces.append(SurfaceSpec(fault.name, role="fault", data=PointCloud(pts, fault.name)))
    units, volumes = _units(box, horizons, fault)
    areas = {h.name: _integrate(box, lambda x, y, h=h: np.sqrt(1 + sum(g**2 for g in h.gradient(x, y))))
             for h in horizons}
    if fault is not None:
        areas[fault.name] = ly * lz * float(np.sqrt(1 + fault.a**2 + fault.b**2))
    areas.update({"domain_xmin": ly * lz, "domain_xmax": ly * lz, "domain_ymin": lx * lz,
                  "domain_ymax": lx * lz, "domain_zmin": lx * ly, "domain_zmax": lx * ly})
    model = Model(name=name, surfaces=tuple(surfaces), domain=box, units=tuple(units),
                  mesh=MeshOptions(refine_length=refine_length))
    return model, Truth(box, tuple(horizons), fault, volumes, areas)


def _units(box: Box, horizons, fault):
    (x0, y0, z0), (x1, y1, z1) = box.lower, box.upper
    bounds = [lambda x, y: np.full_like(x, z0)] + list(horizons) + [lambda x, y: np.full_like(x, z1)]
    names = ["Basement"] + [f"Unit{k + 1}" for k in range(len(horizons) - 1)] + ["Cover"] if horizons else ["Rock"]
    if len(horizons) == 1:
        names = ["Lower", "Upper"]
    ym = 0.5 * (y0 + y1)
    xs = [x0 + 0.15 * (x1 - x0), x0 + 0.85 * (x1 - x0)] if fault is not None else [x0 + 0.5 * (x1 - x0)]
    units, volumes = [], {}
    for k, name in enumerate(names):
        below, above = bounds[k], bounds[k + 1]
        seeds = tuple((x, ym, float(0.5 * (below(np.array(x), np.array(ym)) + above(np.array(x), np.array(ym)))))
                      for x in xs)
        units.append(UnitSpec(name, k, seeds))
        volumes[name] = _integrate(box, lambda x, y, a=above, b=below: a(x, y) - b(x, y))
    return units, volumes


def demo_model(*, refine_length: float = 100.0, points_per_surface: int = 1500, seed: int = 0,
               **kwargs) -> tuple[Model, Truth]:
    """The embedded demo: three anticlinal horizons and one inclined fault in a 2 x 1.5 x 1 km box."""
    return layered_model(refine_length=refine_length, points_per_surface=points_per_surface, seed=seed, **kwargs)


def write_model(model: Model, directory) -> Path:
    """Write a model with in-memory clouds as a model file plus data files; returns the TOML path."""
    directory = Path(directory)
    (directory / "data").mkdir(parents=True, exist_ok=True)
    lines = [f'[model]\nname = "{model.name}"\n']
    if model.domain:
        lines.append(f"[domain]\nbox = {list(model.domain.lower) + list(model.domain.upper)}\n")
    m = model.mesh
    lines.append(f"[mesh]\nrefine_length = {m.refine_length}\nmin_angle = {m.min_angle}\n"
                 f'max_radius_edge = {m.max_radius_edge}\nmesher = "{m.mesher}"\noptimize = "{m.optimize}"\n'
                 f"min_dihedral = {m.min_dihedral}\n"
                 + (f"radius_edge_bound = {m.radius_edge_bound}\n" if m.radius_edge_bound is not None else ""))
    for s in model.surfaces:
        path = directory / "data" / f"{s.name}.xyz"
        np.savetxt(path, s.data.points, fmt="%.17g", header="x y z", comments="")
        lines.append(f'[[surface]]\nname = "{s.name}"\nrole = "{s.role}"\nsource = "data/{path.name}"\n'
                     f'interpolation = "{s.interpolation}"\n')
        if s.refine_length is not None:
            lines.append(f"refine_length = {s.refine_length}\n")
        if not s.extend:
            lines.append("extend = false\n")
        if s.bounded_by is not None:
            lines.append(f"bounded_by = {list(s.bounded_by)}\n".replace("'", '"'))
        if s.depth_sigma is not None:
            lines.append(f"depth_sigma = {s.depth_sigma!r}\ncorrelation_length = {s.correlation_length!r}\n")
    for w in model.wells:
        path = directory / "data" / f"{w.name}.csv"
        np.savetxt(path, w.data.points, fmt="%.17g", delimiter=",", header="x,y,z", comments="")
        lines.append(f'[[well]]\nname = "{w.name}"\nsource = "data/{path.name}"\n')
        if w.refine_length is not None:
            lines.append(f"refine_length = {w.refine_length}\n")
    for u in model.units:
        lines.append(f'[[unit]]\nname = "{u.name}"\nmaterial_id = {u.material_id}\n'
                     f"seeds = {[list(p) for p in u.seeds]}\n")
    if tuple(model.export) != ("vtu",):
        lines.append(f"[export]\nformats = {list(model.export)!r}\n".replace("'", '"'))
    path = directory / "model.toml"
    path.write_text("\n".join(lines))
    return path


def dying_fault_model(
    *,
    refine_length: float = 100.0,
    tip_y: float = 900.0,
    spacing: float = 25.0,
    seed: int = 0,
) -> tuple[Model, Truth]:
    """Two horizons cut by a fault that dies out inside the box (the paper's "dying fault").

    The fault is the plane ``x = 1000 + cot(70 deg) (z + 500)``; its data cover
    ``y < tip_y`` only, so its tip line crosses the box from bottom to top and
    the horizons continue unbroken beyond it.  The fault data are a grid in
    the fault plane that includes its edges, so the patch area is exact.
    """
    box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
    horizons = (Horizon("H1", -650.0, 60.0, 15.0, 1000.0, 1000.0, 1500.0),
                Horizon("H2", -350.0, 60.0, 15.0, 1000.0, 1000.0, 1500.0))
    fault = Fault("F1", 1000.0, 750.0, -500.0, 0.0, 1 / np.tan(np.radians(70)))
    model, truth = layered_model(box=box, horizons=horizons, fault=None, refine_length=refine_length,
                                 points_per_surface=1500, noise=1.0, seed=seed, name="dying_fault")
    y = np.arange(-100.0, tip_y + 1e-9, spacing)
    z = np.arange(-1100.0, 100.0 + 1e-9, spacing)
    yy, zz = np.meshgrid(y, z, indexing="ij")
    pts = np.column_stack([fault(yy.ravel(), zz.ravel()), yy.ravel(), zz.ravel()])
    surfaces = model.surfaces + (SurfaceSpec("F1", role="fault", extend=False, data=PointCloud(pts, "F1")),)
    areas = dict(truth.surface_areas)
    areas["F1"] = tip_y * 1000.0 * float(np.sqrt(1 + fault.b**2))
    from dataclasses import replace

    return replace(model, surfaces=surfaces), Truth(box, horizons, fault, truth.unit_volumes, areas)


def fault_offset_model(
    *,
    refine_length: float = 100.0,
    throw: float = 120.0,
    points_per_surface: int = 800,
    seed: int = 0,
) -> tuple[Model, Truth, dict]:
    """Flat horizons displaced by a normal fault (the paper's "fault offset" benchmark).

    The fault is the plane ``x = 1000 + cot(60 deg) (z + 500)``; west of it
    (footwall) the horizons lie at z = -700 and -400, east of it (hanging wall)
    ``throw`` lower.  Each horizon is two patches (``H1_fw``, ``H1_hw``, ...)
    whose data stop 30 m short of the fault; the pipeline extends them to it
    and clips them there.  Units share a material on both sides.

    Returns
    -------
    model, truth
    side_volumes : dict
        (unit name, "fw" or "hw") -> analytic volume.
    """
    rng = np.random.default_rng(seed)
    box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
    b = 1 / np.tan(np.radians(60))
    fault = Fault("F", 1000.0, 750.0, -500.0, 0.0, b)
    levels = {"fw": (-700.0, -400.0), "hw": (-700.0 - throw, -400.0 - throw)}
    surfaces = []
    for side, zs in levels.items():
        for k, z in enumerate(zs):
            xy = rng.random((points_per_surface, 2)) * [2000.0, 1500.0]
            gap = xy[:, 0] - fault(xy[:, 1], np.full(len(xy), z))
            xy = xy[(gap < -30) if side == "fw" else (gap > 30)]
            pts = np.column_stack([xy, z + 0.5 * rng.standard_normal(len(xy))])
            surfaces.append(SurfaceSpec(f"H{k + 1}_{side}", data=PointCloud(pts)))
    y = rng.random(points_per_surface) * 1500.0
    z = -1000.0 + rng.random(points_per_surface) * 1000.0
    surfaces.append(SurfaceSpec("F", role="fault", data=PointCloud(np.column_stack([fault(y, z), y, z]))))
    names = ("Lower", "Middle", "Upper")
    side_volumes = {}
    for side, zs in levels.items():
        bounds = (-1000.0,) + zs + (0.0,)
        for name, z1, z2 in zip(names, bounds[:-1], bounds[1:]):
            # West of the fault at height z the width is x_f(z); integrate over z.
            west = 1500.0 * (1000.0 * (z2 - z1) + b * ((z2 + 500.0) ** 2 - (z1 + 500.0) ** 2) / 2)
            side_volumes[(name, side)] = west if side == "fw" else 1500.0 * 2000.0 * (z2 - z1) - west
    seeds = {}
    for name, k in zip(names, range(3)):
        fw = (-1000.0,) + levels["fw"] + (0.0,)
        hw = (-1000.0,) + levels["hw"] + (0.0,)
        seeds[name] = ((300.0, 750.0, 0.5 * (fw[k] + fw[k + 1])), (1800.0, 750.0, 0.5 * (hw[k] + hw[k + 1])))
    units = tuple(UnitSpec(name, k, seeds[name]) for k, name in enumerate(names))
    volumes = {name: side_volumes[(name, "fw")] + side_volumes[(name, "hw")] for name in names}
    model = Model("fault_offset", tuple(surfaces), domain=box, units=units,
                  mesh=MeshOptions(refine_length=refine_length))
    return model, Truth(box, (), fault, volumes, {}), side_volumes


def fracture_well_model(
    *,
    refine_length: float = 150.0,
    fracture_length: float = 25.0,
    spacing: float = 10.0,
    seed: int = 0,
) -> tuple[Model, Truth]:
    """Hydraulic fractures crossed by a deviated well in a km-scale box, with one horizon.

    Four vertical fractures (200 m x 200 m, planes x = 900 ... 1500) with a
    fine local refine length; the well descends from the top to 600 m depth
    and runs horizontally through all fractures.
    """
    from foldmesh.datatypes import Polyline
    from foldmesh.model import WellSpec

    box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
    horizon = Horizon("Top_reservoir", -350.0, 40.0, 10.0, 1000.0, 1000.0, 1500.0)
    model, truth = layered_model(box=box, horizons=(horizon,), fault=None, refine_length=refine_length,
                                 points_per_surface=1200, noise=0.5, seed=seed, name="fracture_well")
    y = np.arange(650.0, 850.0 + 1e-9, spacing)
    z = np.arange(-700.0, -500.0 + 1e-9, spacing)
    yy, zz = np.meshgrid(y, z, indexing="ij")
    surfaces = list(model.surfaces)
    areas = dict(truth.surface_areas)
    for k, x in enumerate((900.0, 1100.0, 1300.0, 1500.0)):
        pts = np.column_stack([np.full(yy.size, x), yy.ravel(), zz.ravel()])
        name = f"Frac{k + 1}"
        surfaces.append(SurfaceSpec(name, role="fault", extend=False, refine_length=fracture_length,
                                    data=PointCloud(pts, name)))
        areas[name] = 200.0 * 200.0
    trajectory = np.array([[300.0, 760.0, 0.0], [700.0, 760.0, -450.0], [1000.0, 760.0, -600.0],
                           [1700.0, 760.0, -600.0]])
    well = WellSpec("GT1", refine_length=50.0, data=Polyline(trajectory, name="GT1"))
    from dataclasses import replace

    return replace(model, surfaces=tuple(surfaces), wells=(well,)), Truth(box, (horizon,), None,
                                                                         truth.unit_volumes, areas)


#: The demos of ``foldmesh demo NAME``: name -> (description, function returning (model, truth)).
DEMOS = {
    "anticline_fault": ("three anticlinal horizons cut by an inclined fault (the default)", demo_model),
    "dying_fault": ("two horizons cut by a fault that dies out inside the box", dying_fault_model),
    "fault_offset": ("flat horizons displaced by a normal fault, one patch per fault block",
                     lambda **kw: fault_offset_model(**kw)[:2]),
    "fracture_well": ("four hydraulic fractures crossed by a deviated well, one horizon", fracture_well_model),
    "recumbent_fold": ("a recumbent fold whose limbs overlap in plan view (Isomap), core and host units",
                       recumbent_fold_model),
}
