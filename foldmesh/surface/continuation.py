"""A folded surface continued beyond its data in its unfolded map: along the fold axis, down the limbs.

A thin-plate spline lift ``(u, v) -> (x, y, z)`` is the least-bent surface
through the data, so far beyond them it relaxes towards a plane: a fold
continued along its axis opens up, its hinge flattening.  A folded sheet
whose data stop hundreds of metres short of a wall must be continued the way
a geologist would draw it: straight on along the outward direction, keeping
the shape it has at the data's edge.  :class:`ContinuedMap` does that in the
map: a point ``q`` outside the data region (a loop in the map) is carried
from *stations* on the smoothed region loop, each station ``s`` contributing
its second-order Taylor step along the loop and its first-order step across
it::

    lift(s) + J(s) (q - s) + 1/2 t^2 d2lift/dtau2(s)        t = (q - s) . tau(s)

weighted by how nearly ``q`` lies on the station's outward normal
(``exp(-t^2 / 2 sigma^2)``, only stations ``q`` lies beyond), so a
cylindrical fold continues exactly along its axis and a straight limb stays
straight.  The weights vary smoothly with ``q``, so the continuation has no
seam where the nearest station changes; over the first half refine length
outside the loop it blends from the spline into the continuation.  The slope
across the loop is a secant over the last :data:`SECANT` refine lengths of
data (the spline's own slope at its edge is tilted by sampling noise where
the fold is tight).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from foldmesh.boundary import corners, points_in_loop
from foldmesh.geometry.resample import resample_loop
from foldmesh.surface.interpolate import HeightField

__all__ = ["ContinuedMap", "continue_map", "STATION_STEP", "STATION_SMOOTHING", "SECANT"]

#: Stations lie this many refine lengths apart along the region loop (also the derivative step).
STATION_STEP = 0.25
#: A station's tangent is the loop's chord over this many refine lengths each side (between corners): the
#: angular-gap vertices zig-zag at the point spacing, and an error of a degree in a station's normal bends
#: a continuation of 600 m by metres across a hinge.
STATION_SMOOTHING = 3.0
#: The slope across the loop is the secant over this many refine lengths of data inside it.
SECANT = 2.0
#: Query point x station pairs handled at once (bounds the (m, stations, 3) temporaries to tens of MB).
_PAIRS = 1_000_000


@dataclass(frozen=True, eq=False)
class ContinuedMap:
    """A map ``(u, v) -> (x, y, z)``: the spline inside the data region, its continuation outside.

    Build it with :func:`continue_map`.  Called like the
    :class:`~foldmesh.surface.interpolate.HeightField` it wraps.

    Attributes
    ----------
    base : HeightField
        The spline through the data.
    region : (k, 2) float
        The data region, CCW.
    stations : (s, 2) float
        Points on the smoothed region loop.
    tangents, normals : (s, 2) float
        Unit tangent (CCW) and outward normal at each station.
    values : (s, 3) float
        The lift at each station.
    jacobians : (s, 3, 2) float
        d(x, y, z) / d(u, v) at each station.
    bends : (s, 3) float
        Second derivative of the lift along the loop at each station.
    width : float
        Sigma of the weights along the loop; the spline blends into the continuation over twice it outside the loop.
    """

    base: HeightField
    region: np.ndarray
    stations: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    values: np.ndarray
    jacobians: np.ndarray
    bends: np.ndarray
    width: float
    _loop_tree: cKDTree

    @property
    def method(self) -> str:
        """The spline's method, for reports."""
        return self.base.method

    @property
    def spacing(self) -> float:
        return self.base.spacing

    def distance_to_data(self, uv: np.ndarray) -> np.ndarray:
        """Distance in the map from (m, 2) points to the nearest data point, shape (m,)."""
        return self.base.distance_to_data(uv)

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """(m, 2) map points -> (m, 3) points: the spline inside the region, blended into the continuation outside."""
        q = np.asarray(uv, dtype=float).reshape(-1, 2)
        out = self.base(q)
        outside = ~points_in_loop(q, self.region)
        if not outside.any():
            return out
        d, _ = self._loop_tree.query(q[outside])
        blend = np.clip(d / (2 * self.width), 0.0, 1.0)
        blend = blend * blend * (3 - 2 * blend)
        far = blend > 0
        rows = np.flatnonzero(outside)[far]
        b = blend[far, None]
        out[rows] = (1 - b) * out[rows] + b * self.continued(q[rows])
        return out

    def continued(self, q: np.ndarray) -> np.ndarray:
        """The continuation alone at (m, 2) map points outside the region, shape (m, 3)."""
        q = np.asarray(q, dtype=float).reshape(-1, 2)
        out = np.empty((len(q), 3))
        chunk = max(1, _PAIRS // len(self.stations))
        for lo in range(0, len(q), chunk):
            out[lo: lo + chunk] = self._continued(q[lo: lo + chunk])
        return out

    def _continued(self, q: np.ndarray) -> np.ndarray:
        r = q[:, None, :] - self.stations[None]                      # (m, s, 2)
        t = np.einsum("msk,sk->ms", r, self.tangents)
        a = np.einsum("msk,sk->ms", r, self.normals)
        dist = np.linalg.norm(r, axis=2)
        beyond = np.clip(a / self.width, 0.0, 1.0)                   # only stations q lies beyond, smoothly
        # Around a convex corner no station's normal points exactly at q: widen to the best one there is.
        best = np.min(np.where(beyond > 0, np.abs(t), np.inf), axis=1)
        sigma = np.maximum(self.width, np.where(np.isfinite(best), best, 0.0))[:, None]
        near = dist - np.min(dist, axis=1, keepdims=True)
        weight = beyond * np.exp(-0.5 * (t / sigma) ** 2 - near / (4 * self.width))
        lost = weight.sum(axis=1) <= 0                                # no station faces q: nearest ones decide
        weight[lost] = np.exp(-near[lost] / self.width)
        weight /= weight.sum(axis=1, keepdims=True)
        terms = (self.values[None] + np.einsum("sdk,msk->msd", self.jacobians, r)
                 + 0.5 * (t * t)[:, :, None] * self.bends[None])
        return np.einsum("ms,msd->md", weight, terms)


def _run_tangents(points: np.ndarray, half: int) -> np.ndarray:
    """Directions (m, 2) along an open run of points: the chord over ``2 half`` points, shifted inside near the ends."""
    m = len(points)
    width = min(2 * half, m - 1)
    start = np.clip(np.arange(m) - half, 0, m - 1 - width)
    return points[start + width] - points[start]


def _stations(region: np.ndarray, step: float, smoothing: float) -> tuple[np.ndarray, np.ndarray]:
    """Stations every ``step`` on the region loop and their unit tangents, measured over ``smoothing`` each side.

    A station's tangent is the chord of the loop over ``smoothing`` either
    side of it (the loop's angular-gap vertices zig-zag at the point
    spacing), measured between the loop's corners
    (:func:`foldmesh.boundary.corners`) only: near a corner the chord
    shifts to the station's own side, so a rectangular data patch keeps its
    straight edges' normals up to its corners.  Stations stay on the loop,
    where the data are.
    """
    stations, _ = resample_loop(region, step)
    n = len(stations)
    half = max(min(int(round(smoothing / step)), (n - 1) // 2), 1)
    cut = corners(stations, scale=smoothing) if n >= 8 else np.zeros(0, dtype=np.int64)
    if len(cut) == 0:
        index = np.arange(n)
        tangents = stations[(index + half) % n] - stations[(index - half) % n]
    else:
        shift = int(cut[0])
        rolled = np.roll(stations, -shift, axis=0)
        bounds = np.append(np.sort((cut - shift) % n), n)
        closed = np.vstack([rolled, rolled[:1]])
        tangents = np.vstack([_run_tangents(closed[a: b + 1], half)[:-1] for a, b in zip(bounds[:-1], bounds[1:])])
        tangents = np.roll(tangents, shift, axis=0)
    tangents = tangents / np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-300)
    return stations, tangents


def continue_map(base: HeightField, region: np.ndarray, length: float) -> ContinuedMap:
    """The continuation of ``base`` beyond the CCW data ``region`` loop, with stations every quarter ``length``.

    Parameters
    ----------
    base : HeightField
        The lift ``(u, v) -> (x, y, z)`` fitted to the data.
    region : (k, 2) float
        The data region in the map, counter-clockwise.
    length : float
        Target edge length: stations, derivative steps and the weights' width scale with it.
    """
    region = np.asarray(region, dtype=float)
    step = STATION_STEP * length
    stations, tangents = _stations(region, step, STATION_SMOOTHING * length)
    normals = np.column_stack([tangents[:, 1], -tangents[:, 0]])  # outward of a CCW loop
    values = base(stations)
    along = step * tangents
    ahead, behind = base(stations + along), base(stations - along)
    # Across the loop: the secant over the last SECANT lengths of data, not the spline's slope at its edge,
    # which sampling noise tilts by degrees where the fold is tight (a hinge).
    reach = SECANT * length
    across = (values - base(stations - reach * normals)) / reach
    jacobians = (((ahead - behind) / (2 * step))[:, :, None] * tangents[:, None, :]
                 + across[:, :, None] * normals[:, None, :])
    bends = (ahead - 2 * values + behind) / step**2
    return ContinuedMap(base, region, stations, tangents, normals, values, jacobians, bends, step,
                        cKDTree(resample_loop(region, 0.1 * step)[0]))
