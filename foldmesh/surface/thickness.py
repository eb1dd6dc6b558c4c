"""``[stratigraphy] min_thickness``: a horizon moved smoothly off another where its data do not hold it.

Where two conformable horizons would come closer than ``t`` (or cross),
:func:`push_apart` moves the one whose data do not constrain the place along
its normal, away from the other, by a smooth correction ``delta(u, v)``: on a
grid over its parameter plane, the missing thickness ``t - gap`` is made
non-negative by a C1 smooth maximum (width ``t``), faded to 0 near the
surface's own data (exactly 0 at every grid node the spline uses around a data
point, so no data point moves) and made smooth by a uniform bicubic B-spline
whose control values they are (C2, and local: a point depends on the 4 x 4
nodes around it only).
Where the data are too close to let it move far enough, the column falls back
to making the two touch (see :mod:`foldmesh.surface.column`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foldmesh.surface.interpolate import HeightField
from foldmesh.surface.sheet import Sheet
from foldmesh.tol import COLUMN_FOOTPRINT

__all__ = ["PushedHeight", "GridSpline", "push_apart", "smooth_positive"]

#: Most grid cells along the longer side of the correction's grid (its step is the data spacing, at most half the
#: refine length, unless that would exceed this).
MAX_GRID = 400
#: Smallest cosine between the two sheets' normals used to turn a gap along the other's normal into a move along
#: the pushed sheet's own (sub-horizontal horizons: close to 1).
MIN_COSINE = 0.5


@dataclass(frozen=True, eq=False)
class GridSpline:
    """A uniform bicubic B-spline over a grid of control values: ``spline(uv)`` for (m, 2) points, shape (m,).

    Parameters
    ----------
    lower : (2,) float
        The first grid node.
    step : (2,) float
        Node spacing along u and v.
    values : (nu, nv) float
        Control values; a point depends on the 4 x 4 nodes around it (outside the grid, on the edge nodes').
    """

    lower: np.ndarray
    step: np.ndarray
    values: np.ndarray

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        x = (uv - self.lower) / self.step
        cell = np.floor(x).astype(np.int64)
        t = x - cell
        weights = [_basis(t[:, k]) for k in range(2)]  # (m, 4) along u, along v
        out = np.zeros(len(uv))
        for a in range(4):
            i = np.clip(cell[:, 0] + a - 1, 0, self.values.shape[0] - 1)
            for b in range(4):
                j = np.clip(cell[:, 1] + b - 1, 0, self.values.shape[1] - 1)
                out += weights[0][:, a] * weights[1][:, b] * self.values[i, j]
        return out


def _basis(t: np.ndarray) -> np.ndarray:
    """Uniform cubic B-spline weights of the four nodes around each fraction ``t`` in [0, 1): shape (m, 4)."""
    return np.column_stack([(1 - t) ** 3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3]) / 6.0


@dataclass(frozen=True, eq=False)
class PushedHeight:
    """A fitted height field plus a smooth correction: what a sheet's ``height`` is after :func:`push_apart`.

    It answers everything a :class:`~foldmesh.surface.interpolate.HeightField` does; ``distance_to_data``,
    ``method``, ``smoothing`` and ``spacing`` are the fit's.
    """

    base: HeightField
    correction: GridSpline

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        return self.base(uv) + self.correction(uv)

    def distance_to_data(self, uv: np.ndarray) -> np.ndarray:
        return self.base.distance_to_data(uv)

    method = property(lambda self: self.base.method)
    smoothing = property(lambda self: self.base.smoothing)
    spacing = property(lambda self: self.base.spacing)


def smooth_positive(x: np.ndarray, width: float) -> np.ndarray:
    """A C1 smooth ``max(x, 0)`` that is never below it: 0 below ``-width``, ``x`` above ``width``."""
    x = np.asarray(x, dtype=float)
    middle = (x + width) ** 2 / (4.0 * width)
    return np.where(x <= -width, 0.0, np.where(x >= width, x, middle))


def push_apart(sheet: Sheet, other, *, away: float, thickness: float, spacing: float, corners: np.ndarray,
               height_above) -> tuple[Sheet, float]:
    """``sheet`` moved smoothly away from ``other`` to keep ``thickness`` between them where its data allow.

    Parameters
    ----------
    sheet : Sheet
        A height-field sheet (not finite).
    other : Sheet
    away : {1.0, -1.0}
        +1: ``sheet`` must lie above ``other`` (it is the younger), -1: below.
    thickness : float
        The least distance to keep, model units (> 0).
    spacing : float
        The sheet's median data spacing.
    corners : (8, 3) float
        The domain (grown): the grid covers their projection.
    height_above : callable
        ``height_above(points)``: signed height of (n, 3) points above ``other``, positive up.

    Returns
    -------
    sheet : Sheet
        The moved sheet (the same object when nothing moves).
    largest : float
        The largest move, model units.
    """
    uv = sheet.to_uv(corners)
    lower, upper = uv.min(axis=0), uv.max(axis=0)
    step = max(min(0.5 * sheet.length, spacing), float(np.max(upper - lower)) / MAX_GRID)
    u = np.linspace(lower[0], upper[0], max(int(np.ceil((upper[0] - lower[0]) / step)), 3) + 1)
    v = np.linspace(lower[1], upper[1], max(int(np.ceil((upper[1] - lower[1]) / step)), 3) + 1)
    grid = np.stack(np.meshgrid(u, v, indexing="ij"), axis=-1).reshape(-1, 2)
    points = sheet.lift(grid)
    gap = away * height_above(points)
    normal, other_normal = sheet.frame.axes[2], other.frame.axes[2]
    cosine = max(abs(float(normal @ other_normal)), MIN_COSINE)
    missing = smooth_positive(thickness - gap, thickness) / cosine
    # Zero at every grid node the B-spline uses at a data point (within 2 sqrt(2) steps of it): data do not move.
    d = sheet.distance_to_data(grid)
    fade = np.clip((d - 3.0 * step) / ((COLUMN_FOOTPRINT - 1.0) * spacing), 0.0, 1.0)
    fade = fade * fade * (3.0 - 2.0 * fade)
    delta = missing * fade
    if not np.any(delta > 0):
        return sheet, 0.0
    # The sheet's w axis points along its normal; "up" is the side of its normal's z.
    sign = away * np.sign(normal[2])
    correction = GridSpline(np.array([u[0], v[0]]), np.array([u[1] - u[0], v[1] - v[0]]),
                            (sign * delta).reshape(len(u), len(v)))
    pushed = Sheet(sheet.name, sheet.marker, sheet.role, sheet.frame, PushedHeight(sheet.height, correction),
                   sheet.length, sheet.loops)
    return pushed, float(delta.max())
