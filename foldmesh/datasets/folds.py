"""Seeded folded surfaces, generated in code: upright, recumbent and isoclinal folds.

Each fold is a cylindrical (developable) surface: a smooth profile curve in
the x-z plane, extruded along y.  Its arc length ``s`` along the profile and
its ``y`` are exact intrinsic coordinates, so areas, geodesic distances and
the true boundary are known analytically.  :func:`recumbent_fold_model` puts
the recumbent fold into a box as the single horizon between two units, with
analytic unit volumes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec

__all__ = [
    "Fold",
    "FoldTruth",
    "upright_fold",
    "recumbent_fold",
    "isoclinal_fold",
    "recumbent_fold_model",
    "finite_fold_model",
    "faulted_fold_model",
    "hinge_for_separation",
]

#: Samples per model unit of profile length used for the exact profile.
_DENSE = 4.0


@dataclass(frozen=True)
class Fold:
    """A cylindrical fold: a profile in the x-z plane extruded along y.

    The profile starts at ``start`` (x, z) heading at angle ``heading``
    (radians from +x towards +z), runs straight for ``limbs[0]``, turns by
    ``turn`` over a hinge of arc length ``hinge`` (curvature rising and
    falling smoothly), and runs straight for ``limbs[1]``.  ``wobble`` adds
    a gentle undulation (radians) to the heading along the limbs.

    Attributes
    ----------
    s : (m,) float
        Arc length of the dense profile samples.
    xz : (m, 2) float
        Dense profile, about four samples per unit length.
    """

    name: str
    start: tuple[float, float]
    heading: float
    limbs: tuple[float, float]
    turn: float
    hinge: float
    y_range: tuple[float, float]
    wobble: float = 0.0
    wavelength: float = 1000.0

    @property
    def length(self) -> float:
        """Arc length of the profile."""
        return float(self.limbs[0] + self.hinge + self.limbs[1])

    def heading_at(self, s: np.ndarray) -> np.ndarray:
        """Heading of the profile (radians) at arc lengths ``s`` (m,)."""
        s = np.asarray(s, dtype=float)
        t = np.clip((s - self.limbs[0]) / self.hinge, 0.0, 1.0)
        smooth = t * t * (3 - 2 * t)
        return self.heading + self.turn * smooth + self.wobble * np.sin(2 * np.pi * s / self.wavelength)

    @property
    def s(self) -> np.ndarray:
        return np.linspace(0.0, self.length, int(np.ceil(self.length * _DENSE)) + 1)

    @property
    def xz(self) -> np.ndarray:
        s = self.s
        # Midpoint rule on a fine grid: the profile is exact to far below any mesh tolerance.
        mid = 0.5 * (s[1:] + s[:-1])
        theta = self.heading_at(mid)
        step = np.diff(s)
        x = self.start[0] + np.concatenate([[0.0], np.cumsum(np.cos(theta) * step)])
        z = self.start[1] + np.concatenate([[0.0], np.cumsum(np.sin(theta) * step)])
        return np.column_stack([x, z])

    @property
    def area(self) -> float:
        """Area of the whole sheet: profile length times its extent along y."""
        return self.length * float(self.y_range[1] - self.y_range[0])

    def at(self, s: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Points (m, 3) at intrinsic coordinates ``s`` (m,) and ``y`` (m,)."""
        xz = self.xz
        s = np.asarray(s, dtype=float)
        x = np.interp(s, self.s, xz[:, 0])
        z = np.interp(s, self.s, xz[:, 1])
        return np.column_stack([x, np.asarray(y, dtype=float), z])

    def normal_at(self, s: np.ndarray) -> np.ndarray:
        """Unit normals (m, 3) of the sheet at arc lengths ``s``."""
        theta = self.heading_at(s)
        return np.column_stack([-np.sin(theta), np.zeros_like(theta), np.cos(theta)])

    def intrinsic(self, points: np.ndarray) -> np.ndarray:
        """Intrinsic coordinates (m, 2) ``(s, y)`` of points (m, 3) on or near the sheet.

        ``s`` is the arc length of the nearest profile point in the x-z plane.
        """
        from scipy.spatial import cKDTree

        points = np.asarray(points, dtype=float)
        xz = self.xz
        _, k = cKDTree(xz).query(points[:, [0, 2]])
        # Refine on the nearer of the two dense segments around the nearest sample.
        s_grid = self.s
        best_s = s_grid[k].copy()
        best_d = np.full(len(points), np.inf)
        for lo in (np.maximum(k - 1, 0), np.minimum(k, len(xz) - 2)):
            a, b = xz[lo], xz[lo + 1]
            d = b - a
            t = np.clip(np.einsum("ij,ij->i", points[:, [0, 2]] - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
            dist = np.linalg.norm(a + t[:, None] * d - points[:, [0, 2]], axis=1)
            better = dist < best_d
            best_d[better] = dist[better]
            best_s[better] = (s_grid[lo] + t * (s_grid[lo + 1] - s_grid[lo]))[better]
        return np.column_stack([best_s, points[:, 1]])

    def sample(self, n: int, *, noise: float = 0.0, seed: int = 0, jitter: float | None = 1.0) -> np.ndarray:
        """About ``n`` points spread over the sheet, displaced along the normal.

        Parameters
        ----------
        n : int
        noise : float
            Standard deviation of the displacement, model units.
        seed : int
        jitter : float or None
            Stratified sampling: one point per cell of a grid of ``n`` cells
            in the intrinsic coordinates, moved off the cell centre uniformly by
            up to ``jitter`` cells (1: anywhere in its cell).  ``None``: ``n``
            independent uniformly random points, whose gaps are much wider.

        Returns
        -------
        (m, 3) float
            ``m == n`` for random sampling; for stratified sampling the grid's
            cell count, within a few percent of ``n``.
        """
        rng = np.random.default_rng(seed)
        (y0, y1), length = self.y_range, self.length
        if jitter is None:
            s = rng.random(n) * length
            y = y0 + rng.random(n) * (y1 - y0)
        else:
            cell = np.sqrt(length * (y1 - y0) / n)
            ns, ny = max(int(round(length / cell)), 1), max(int(round((y1 - y0) / cell)), 1)
            i, j = (g.ravel() for g in np.meshgrid(np.arange(ns), np.arange(ny), indexing="ij"))
            s = (i + 0.5 + jitter * (rng.random(len(i)) - 0.5)) * length / ns
            y = y0 + (j + 0.5 + jitter * (rng.random(len(j)) - 0.5)) * (y1 - y0) / ny
        points = self.at(s, y)
        if noise:
            points = points + noise * rng.standard_normal(len(s))[:, None] * self.normal_at(s)
        return points

    def boundary(self, step: float) -> np.ndarray:
        """The true boundary of the sheet sampled every ``step`` along it, shape (m, 3)."""
        (y0, y1), length = self.y_range, self.length
        ns = max(int(np.ceil(length / step)), 1)
        ny = max(int(np.ceil((y1 - y0) / step)), 1)
        s = np.concatenate([np.linspace(0, length, ns, endpoint=False), np.full(ny, length),
                            np.linspace(length, 0, ns, endpoint=False), np.zeros(ny)])
        y = np.concatenate([np.full(ns, y0), np.linspace(y0, y1, ny, endpoint=False), np.full(ns, y1),
                            np.linspace(y1, y0, ny, endpoint=False)])
        return self.at(s, y)

    def limb_separation(self) -> float:
        """Distance between the two limbs' ends for a fold that turns by pi (straight limbs)."""
        xz = self.xz
        return float(np.linalg.norm(xz[-1] - xz[0])) if abs(abs(self.turn) - np.pi) < 1e-9 else np.nan


def upright_fold(*, name: str = "upright") -> Fold:
    """A tight upright antiform: limbs dipping 75 degrees, 700 long, a rounded hinge 400 long.

    Its best-fit plane is vertical, parallel to the axial plane, and the
    projection onto it folds the two limbs onto each other.
    """
    heading = np.radians(75.0)
    return Fold(name, (-200.0, -700.0), heading, (700.0, 700.0), -2 * heading, 400.0, (0.0, 1600.0),
                wobble=0.03, wavelength=900.0)


def recumbent_fold(*, y_range=(-150.0, 1650.0), start=(-150.0, -720.0), limb: float = 1450.0,
                   hinge: float = 700.0, name: str = "recumbent") -> Fold:
    """A recumbent fold: a lower limb running +x, a hinge turning by pi, an upper limb running back.

    The limbs overlap in plan view; with the defaults they are about 400
    apart, and the sheet reaches 150 past x = 0 and past y = 0 and y = 1500,
    so that it crosses those walls of :func:`recumbent_fold_model`'s box.
    """
    return Fold(name, start, 0.0, (limb, limb), np.pi, hinge, y_range, wobble=0.04, wavelength=1100.0)


def hinge_for_separation(separation: float) -> float:
    """Arc length of the smooth-step hinge turning by pi whose straight limbs end up ``separation`` apart."""
    # For the smooth-step hinge the separation is hinge * integral_0^1 sin(pi * smoothstep(t)) dt.
    t = (np.arange(20000) + 0.5) / 20000
    return separation / float(np.mean(np.sin(np.pi * t * t * (3 - 2 * t))))


def isoclinal_fold(*, separation: float = 120.0, limb: float = 900.0, y_range=(0.0, 1200.0),
                   name: str = "isoclinal") -> Fold:
    """An isoclinal fold: parallel straight limbs ``separation`` apart joined by a tight hinge."""
    return Fold(name, (0.0, 0.0), 0.0, (limb, limb), np.pi, hinge_for_separation(separation), y_range)


@dataclass(frozen=True)
class FoldTruth:
    """Analytic facts of :func:`recumbent_fold_model`."""

    box: Box
    fold: Fold
    unit_volumes: dict[str, float]
    surface_areas: dict[str, float]
    spacing: float


def _clip_profile(xz: np.ndarray, s: np.ndarray, x_min: float) -> tuple[np.ndarray, float]:
    """The part of a profile with ``x >= x_min`` between its first and last crossing, and its arc length."""
    inside = xz[:, 0] >= x_min
    first, last = int(np.argmax(inside)), len(inside) - 1 - int(np.argmax(inside[::-1]))

    def crossing(i, j):
        t = (x_min - xz[i, 0]) / (xz[j, 0] - xz[i, 0])
        return xz[i] + t * (xz[j] - xz[i]), s[i] + t * (s[j] - s[i])

    p0, s0 = crossing(first - 1, first)
    p1, s1 = crossing(last, last + 1)
    return np.vstack([p0, xz[first: last + 1], p1]), float(s1 - s0)


def recumbent_fold_model(
    *,
    box: Box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0)),
    refine_length: float = 100.0,
    spacing: float = 40.0,
    noise: float = 0.0,
    seed: int = 0,
    unfold: str = "auto",
    boundary: str = "auto",
    name: str = "recumbent_fold",
    y_gap: float | None = None,
) -> tuple[Model, FoldTruth]:
    """A box split by one recumbent fold into its core and the rock around it.

    The fold's limbs leave the box through the ``x = xmin`` wall and its
    sheet reaches past both ``y`` walls, so the core (between the limbs,
    closed by the wall) and the surrounding rock are two compartments.
    With ``y_gap`` the data stop that far short of both ``y`` walls instead:
    the sheet must be extended along its fold axis to reach them, and the
    analytic volumes are those of the fold continued along the axis.

    Parameters
    ----------
    box : Box
    refine_length : float
    spacing : float
        Mean point spacing of the cloud (``sqrt(area per point)``).
    noise : float
        Standard deviation of the displacement along the normal.
    seed : int
    unfold, boundary : str
        The surface's routing options (default ``"auto"``).
    name : str
    y_gap : float, optional
        Data stop this far inside both ``y`` walls (default: they reach a
        tenth of the box past them).

    Returns
    -------
    model : Model
        Units ``Core`` (material 1) and ``Host`` (material 2).
    truth : FoldTruth
    """
    (x0, y0, z0), (x1, y1, z1) = box.lower, box.upper
    lx, ly, lz = x1 - x0, y1 - y0, z1 - z0
    margin = 0.1 * min(lx, ly)
    y_range = (y0 - margin, y1 + margin) if y_gap is None else (y0 + y_gap, y1 - y_gap)
    fold = recumbent_fold(y_range=y_range, start=(x0 - margin, z0 + 0.28 * lz),
                          limb=0.72 * lx + margin, hinge=0.35 * lx)
    n = int(round(fold.area / spacing**2))
    points = fold.sample(n, noise=noise, seed=seed)
    spacing = float(np.sqrt(fold.area / len(points)))
    core_profile, inside_length = _clip_profile(fold.xz, fold.s, x0)
    x, z = core_profile[:, 0], core_profile[:, 1]
    core_area = 0.5 * abs(float(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1))))
    core = core_area * ly
    # Seeds: the middle of the core, and a point beyond the hinge.
    xz = fold.xz
    lower = xz[np.argmin(np.abs(fold.s - 0.5 * fold.limbs[0]))]
    upper = xz[np.argmin(np.abs(fold.s - (fold.length - 0.5 * fold.limbs[1])))]
    core_seed = (float(0.5 * (lower[0] + upper[0])), y0 + 0.5 * ly, float(0.5 * (lower[1] + upper[1])))
    host_seed = (x0 + 0.97 * lx, y0 + 0.5 * ly, z0 + 0.5 * lz)
    units = (UnitSpec("Core", 1, (core_seed,)), UnitSpec("Host", 2, (host_seed,)))
    surface = SurfaceSpec(fold.name, role="horizon", unfold=unfold, boundary=boundary,
                          data=PointCloud(points, fold.name))
    model = Model(name=name, surfaces=(surface,), domain=box, units=units,
                  mesh=MeshOptions(refine_length=refine_length))
    areas = {fold.name: inside_length * ly, "domain_xmin": ly * lz, "domain_xmax": ly * lz,
             "domain_ymin": lx * lz, "domain_ymax": lx * lz, "domain_zmin": lx * ly, "domain_zmax": lx * ly}
    return model, FoldTruth(box, fold, {"Core": core, "Host": box.volume - core}, areas, spacing)


def finite_fold_model(
    *,
    separation: float = 100.0,
    limb: float = 1000.0,
    width: float = 1000.0,
    clearance: float = 300.0,
    refine_length: float = 100.0,
    points: int = 8000,
    noise: float = 0.0,
    seed: int = 0,
    name: str = "fold_nappe",
) -> tuple[Model, FoldTruth]:
    """A recumbent fold that lies wholly inside the box: a fold nappe, free edge on every side.

    The limbs run ``limb`` along x, ``separation`` apart (they overlap in plan
    over about ``limb``), ``width`` along the fold axis y; the box leaves
    ``clearance`` around the sheet on every side.  The sheet separates no
    rock, so the box is one unit (``Rock``, material 1) whose volume is the
    box's; ``points`` is the size of the stratified cloud.

    Returns
    -------
    model : Model
        The surface has ``extend = False``.
    truth : FoldTruth
        ``surface_areas`` holds the whole sheet's area.
    """
    hinge = hinge_for_separation(separation)
    fold = Fold(name.split("_")[-1], (clearance, clearance + separation), 0.0, (limb, limb), np.pi, hinge,
                (clearance, clearance + width), wobble=0.01, wavelength=1100.0)
    sample = fold.sample(points, noise=noise, seed=seed)
    xz = fold.xz
    top = float(xz[:, 1].max())
    box = Box((0.0, 0.0, 0.0), (float(xz[:, 0].max()) + clearance, width + 2 * clearance, top + clearance))
    # The profile starts below the hinge's top: shift so that the lowest limb point is clearance above z = 0.
    lift = clearance - float(xz[:, 1].min())
    sample = sample + [0.0, 0.0, lift]
    fold = Fold(fold.name, (fold.start[0], fold.start[1] + lift), fold.heading, fold.limbs, fold.turn, fold.hinge,
                fold.y_range, fold.wobble, fold.wavelength)
    box = Box((0.0, 0.0, 0.0), (box.upper[0], box.upper[1], float(fold.xz[:, 1].max()) + clearance))
    spacing = float(np.sqrt(fold.area / len(sample)))
    surface = SurfaceSpec(fold.name, role="horizon", extend=False, data=PointCloud(sample, fold.name))
    seed_point = (0.5 * clearance, 0.5 * box.upper[1], 0.5 * box.upper[2])
    model = Model(name=name, surfaces=(surface,), domain=box, units=(UnitSpec("Rock", 1, (seed_point,)),),
                  mesh=MeshOptions(refine_length=refine_length))
    return model, FoldTruth(box, fold, {"Rock": box.volume}, {fold.name: fold.area}, spacing)


def faulted_fold_model(
    *,
    box: Box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0)),
    offset: float = 100.0,
    fault_y: float = 750.0,
    gap: float = 50.0,
    refine_length: float = 100.0,
    spacing: float = 40.0,
    bounded: bool = True,
    triangulated: bool = False,
    seed: int = 0,
    name: str = "faulted_fold",
) -> tuple[Model, FoldTruth]:
    """The recumbent fold of :func:`recumbent_fold_model` cut across by a vertical fault and offset ``offset`` down.

    The fault is the plane ``y = fault_y``; its line with the fold runs across
    both limbs and the hinge.  The fold is two patches, ``fold_west`` (``y``
    below the fault) and ``fold_east`` (above it, moved down by ``offset``),
    whose data stop ``gap`` short of the fault; each is bounded by the fault
    (``bounded_by``, or found automatically with ``bounded=False``).  Units
    per block: ``Core_west``, ``Host_west``, ``Core_east``, ``Host_east``.
    ``triangulated``: the patches are given as triangulated sheets (their
    exact intrinsic grid) instead of clouds.

    Returns
    -------
    model : Model
    truth : FoldTruth
        ``unit_volumes`` per unit; the core's cross-section does not change
        with the offset (the core is closed by the ``x = xmin`` wall).
    """
    from foldmesh.datatypes import TriSurface

    (x0, y0, z0), (x1, y1, z1) = box.lower, box.upper
    lx, ly, lz = x1 - x0, y1 - y0, z1 - z0
    margin = 0.1 * min(lx, ly)
    blocks = {"west": ((y0 - margin, fault_y - gap), 0.0), "east": ((fault_y + gap, y1 + margin), -offset)}
    surfaces, units = [], []
    fault_points = np.mgrid[x0 - margin: x1 + margin: spacing, z0 - margin: z1 + margin: spacing].reshape(2, -1).T
    fault = np.column_stack([fault_points[:, 0], np.full(len(fault_points), fault_y), fault_points[:, 1]])
    reference = recumbent_fold(y_range=(y0, y1), start=(x0 - margin, z0 + 0.28 * lz), limb=0.72 * lx + margin,
                               hinge=0.35 * lx)
    core_profile, _ = _clip_profile(reference.xz, reference.s, x0)
    cx, cz = core_profile[:, 0], core_profile[:, 1]
    core_area = 0.5 * abs(float(np.dot(cx, np.roll(cz, -1)) - np.dot(cz, np.roll(cx, -1))))
    volumes = {}
    xz = reference.xz
    lower = xz[np.argmin(np.abs(reference.s - 0.5 * reference.limbs[0]))]
    upper = xz[np.argmin(np.abs(reference.s - (reference.length - 0.5 * reference.limbs[1])))]
    for k, (block, (y_range, dz)) in enumerate(blocks.items()):
        fold = recumbent_fold(y_range=y_range, start=(x0 - margin, z0 + 0.28 * lz + dz), limb=0.72 * lx + margin,
                              hinge=0.35 * lx, name=f"fold_{block}")
        if triangulated:
            data = TriSurface(*_intrinsic_mesh(fold, spacing), name=fold.name)
        else:
            data = PointCloud(fold.sample(int(round(fold.area / spacing**2)), seed=seed + k), fold.name)
        surfaces.append(SurfaceSpec(fold.name, role="horizon", data=data,
                                    bounded_by=("fault",) if bounded else None))
        width = (fault_y - y0) if block == "west" else (y1 - fault_y)
        mid_y = 0.5 * (y0 + fault_y) if block == "west" else 0.5 * (fault_y + y1)
        core_seed = (float(0.5 * (lower[0] + upper[0])), mid_y, float(0.5 * (lower[1] + upper[1])) + dz)
        host_seed = (x0 + 0.97 * lx, mid_y, z0 + 0.5 * lz)
        units += [UnitSpec(f"Core_{block}", 2 * k + 1, (core_seed,)), UnitSpec(f"Host_{block}", 2 * k + 2, (host_seed,))]
        volumes[f"Core_{block}"] = core_area * width
        volumes[f"Host_{block}"] = lx * lz * width - core_area * width
    surfaces.append(SurfaceSpec("fault", role="fault", data=PointCloud(fault, "fault")))
    model = Model(name=name, surfaces=tuple(surfaces), domain=box, units=tuple(units),
                  mesh=MeshOptions(refine_length=refine_length))
    return model, FoldTruth(box, reference, volumes, {}, spacing)


def _intrinsic_mesh(fold: Fold, step: float) -> tuple[np.ndarray, np.ndarray]:
    """The fold's sheet triangulated on a grid of its intrinsic coordinates (s, y), lifted by the generator."""
    (y0, y1), length = fold.y_range, fold.length
    ns, ny = int(np.ceil(length / step)), int(np.ceil((y1 - y0) / step))
    s, y = np.meshgrid(np.linspace(0.0, length, ns + 1), np.linspace(y0, y1, ny + 1), indexing="ij")
    index = np.arange(s.size).reshape(s.shape)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return fold.at(s.ravel(), y.ravel()), faces
