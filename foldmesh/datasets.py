"""Seeded synthetic models, generated in code: the demo and the shapes tests use.

Every generator returns the model together with its analytic truth (horizon
functions, fault plane, unit volumes, surface areas), so that meshes can be
checked against exact values.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec

__all__ = ["Horizon", "Fault", "Truth", "layered_model", "demo_model", "write_model"]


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


def _integrate(box: Box, f, n: int = 1200) -> float:
    """Midpoint rule of f(x, y) over the footprint of the box."""
    (x0, y0, _), (x1, y1, _) = box.lower, box.upper
    x = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    y = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return float(f(xx, yy).mean() * (x1 - x0) * (y1 - y0))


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


def demo_model(**kwargs) -> tuple[Model, Truth]:
    """The embedded demo: three anticlinal horizons and one inclined fault in a 2 x 1.5 x 1 km box."""
    return layered_model(**kwargs)


def write_model(model: Model, directory) -> Path:
    """Write a model with in-memory clouds as a model file plus data files; returns the TOML path."""
    directory = Path(directory)
    (directory / "data").mkdir(parents=True, exist_ok=True)
    lines = [f'[model]\nname = "{model.name}"\n']
    if model.domain:
        lines.append(f"[domain]\nbox = {list(model.domain.lower) + list(model.domain.upper)}\n")
    m = model.mesh
    lines.append(f"[mesh]\nrefine_length = {m.refine_length}\nmin_angle = {m.min_angle}\n"
                 f'max_radius_edge = {m.max_radius_edge}\nmesher = "{m.mesher}"\n')
    for s in model.surfaces:
        path = directory / "data" / f"{s.name}.xyz"
        np.savetxt(path, s.data.points, fmt="%.17g", header="x y z", comments="")
        lines.append(f'[[surface]]\nname = "{s.name}"\nrole = "{s.role}"\nsource = "data/{path.name}"\n'
                     f'interpolation = "{s.interpolation}"\n')
        if s.refine_length is not None:
            lines.append(f"refine_length = {s.refine_length}\n")
    for u in model.units:
        lines.append(f'[[unit]]\nname = "{u.name}"\nmaterial_id = {u.material_id}\n'
                     f"seeds = {[list(p) for p in u.seeds]}\n")
    path = directory / "model.toml"
    path.write_text("\n".join(lines))
    return path
