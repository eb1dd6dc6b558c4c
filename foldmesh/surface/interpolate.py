"""Fields over a parameter plane fitted to scattered data (thin-plate spline or IDW): heights ``w(u, v)`` or points."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from foldmesh.errors import SurfaceError
from foldmesh.geometry.rbf import GlobalThinPlate, LocalThinPlate
from foldmesh.surface.smoothing import choose_smoothing

__all__ = ["HeightField", "fit_field", "fit_height", "merge_duplicates"]

#: Up to this many points a thin-plate spline is solved globally; above, each
#: evaluation uses its nearest ``LOCAL_NEIGHBORS`` data points
#: (:class:`foldmesh.geometry.rbf.LocalThinPlate`, scipy's neighbour-limited
#: ``RBFInterpolator`` compiled).
GLOBAL_LIMIT = 2000
LOCAL_NEIGHBORS = 32
IDW_NEIGHBORS = 8


def merge_duplicates(uv: np.ndarray, w: np.ndarray, *, radius: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Merge points closer than ``radius`` in the parameter plane.

    Real clouds hold exact and near duplicates, often with the same ``(x, y)``
    and different ``z`` (two surveys, picks on two traces).  A thin-plate
    spline through both is singular or oscillates; each cluster becomes one
    point at its mean.

    Parameters
    ----------
    uv : (n, 2) float
    w : (n,) float
    radius : float
        Points within this distance (transitively) form one cluster.

    Returns
    -------
    uv, w : (k, 2), (k,) float
    info : dict
        ``merged`` (points removed) and ``max_spread`` (largest range of ``w``
        within one cluster).
    """
    pairs = cKDTree(uv).query_pairs(radius, output_type="ndarray") if radius > 0 else np.zeros((0, 2), int)
    if len(pairs) == 0:
        return uv, w, {"merged": 0, "max_spread": 0.0}
    n = len(uv)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    counts = np.bincount(labels)
    uv_m = np.column_stack([np.bincount(labels, uv[:, k]) for k in range(2)]) / counts[:, None]
    w_m = np.bincount(labels, w) / counts
    w_max = np.full(len(counts), -np.inf)
    w_min = np.full(len(counts), np.inf)
    np.maximum.at(w_max, labels, w)
    np.minimum.at(w_min, labels, w)
    return uv_m, w_m, {"merged": int(n - len(counts)), "max_spread": float(np.max(w_max - w_min))}


@dataclass(frozen=True, eq=False)
class HeightField:
    """A field fitted to scattered data over a parameter plane; call it with (m, 2) points.

    The values are heights ``w(u, v)`` (a :class:`~foldmesh.surface.Sheet`,
    shape (m,)) or points ``(x, y, z)(u, v)`` (a mapped sheet, shape (m, 3)):
    one fit, made by :func:`fit_field`.

    Parameters
    ----------
    method : {"tps", "idw"}
    center : (2,) float
        Centre of the data in the parameter plane.
    scale : float
        Size of the data: coordinates and values are fitted divided by it.
    spacing : float
        Median nearest-neighbour distance of the data (model units).
    offset : (d,) float or None
        Mean of vector values, removed before the fit; None for heights.
    smoothing : float
        The thin-plate spline smoothing used (chosen by GCV for ``"auto"``).
    """

    method: str
    center: np.ndarray
    scale: float
    spacing: float
    _local: object
    _global: object
    _tree: cKDTree
    offset: np.ndarray | None = None
    smoothing: float = 0.0

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        """Values (m,) or (m, d) at (m, 2) parameter points."""
        q = (np.asarray(uv, dtype=float).reshape(-1, 2) - self.center) / self.scale
        if self._local is None:
            out = self._global(q)
        elif self._global is None:
            out = self._local(q)
        else:
            out = self._blend_far_field(q)
        out = out * self.scale
        return out if self.offset is None else out + self.offset

    def _blend_far_field(self, q: np.ndarray) -> np.ndarray:
        # Far from the data, blend into a global spline on a thinned cloud so
        # that the extension is smooth instead of following whichever local
        # neighbour set happens to be nearest.  Where the blend is all global
        # (beyond 8 spacings) the local spline is not evaluated: (1 - 1) * local
        # + 1 * global is the global value, bit for bit.
        d, _ = self._tree.query(q)
        s = self.spacing / self.scale
        t = np.clip((d - 2 * s) / (6 * s), 0.0, 1.0)
        beta = t * t * (3 - 2 * t)
        near, far = beta < 1, beta > 0
        local = self._local(q[near])
        out = np.empty((len(q),) + local.shape[1:])
        out[near] = local
        if np.any(far):
            glob = self._global(q[far])
            b = beta[far].reshape((-1,) + (1,) * (out.ndim - 1))
            band = near[far]  # the far points where the local spline still counts
            out[far & near] = (1 - b[band]) * out[far & near] + b[band] * glob[band]
            out[far & ~near] = glob[~band]
        return out

    def distance_to_data(self, uv: np.ndarray) -> np.ndarray:
        """Distance in the plane from each (m, 2) point to the nearest data point, shape (m,)."""
        d, _ = self._tree.query((np.asarray(uv, dtype=float).reshape(-1, 2) - self.center) / self.scale)
        return d * self.scale


def fit_height(
    uv: np.ndarray,
    w: np.ndarray,
    *,
    method: Literal["tps", "idw"] = "tps",
    smoothing: float | str = 0.0,
    name: str = "surface",
) -> HeightField:
    """Fit a height field to scattered data.

    Parameters
    ----------
    uv : (n, 2) float
        Parameter coordinates of the data, without duplicates (see
        :func:`merge_duplicates`).
    w : (n,) float
        Heights above the parameter plane.
    method : {"tps", "idw"}
        See :func:`fit_field`.
    smoothing : float or "auto"
        Thin-plate spline smoothing in coordinates scaled to the unit size of
        the data; 0 interpolates exactly, "auto" chooses by generalized
        cross-validation (:func:`foldmesh.surface.smoothing.choose_smoothing`).
    name : str
        Surface name for messages.
    """
    _check_method(method, name)
    uv = np.asarray(uv, dtype=float)
    if len(uv) < 3:
        raise SurfaceError(f"surface {name!r}: {len(uv)} distinct points after merging duplicates; "
                           "at least 3 non-collinear points are needed")
    q = (uv - uv.mean(axis=0)) / (float(np.ptp(uv, axis=0).max()) or 1.0)
    if np.linalg.matrix_rank(np.column_stack([q, np.ones(len(q))]), tol=1e-9) < 3:
        raise SurfaceError(f"surface {name!r}: its {len(uv)} points are collinear in the parameter plane; "
                           "a surface needs points spread in two directions")
    return fit_field(uv, np.asarray(w, dtype=float), method=method, smoothing=smoothing, name=name)


def fit_field(
    uv: np.ndarray,
    values: np.ndarray,
    *,
    method: Literal["tps", "idw"] = "tps",
    smoothing: float | str = 0.0,
    centre_values: bool = False,
    name: str = "surface",
) -> HeightField:
    """Fit heights (n,) or vector values (n, d) over distinct parameter points.

    Parameters
    ----------
    uv : (n, 2) float
        Parameter coordinates of the data, distinct, at least 3.
    values : (n,) or (n, d) float
        The values at them.
    method : {"tps", "idw"}
        Thin-plate spline (global up to ``GLOBAL_LIMIT`` points, neighbour
        limited above, with a smooth global far field) or inverse distance
        weighting of the nearest ``IDW_NEIGHBORS`` points.
    smoothing : float or "auto"
        Thin-plate spline smoothing in coordinates scaled to the unit size of
        the data; 0 interpolates exactly; "auto" chooses it by generalized
        cross-validation (0 for IDW, which does not smooth).
    centre_values : bool
        Remove the mean of the values before the fit (for coordinates, whose
        magnitude can be far larger than their range).
    name : str
        Surface name for messages.
    """
    _check_method(method, name)
    uv = np.asarray(uv, dtype=float)
    values = np.asarray(values, dtype=float)
    center = uv.mean(axis=0)
    scale = float(np.ptp(uv, axis=0).max()) or 1.0
    offset = values.mean(axis=0) if centre_values else None
    q = (uv - center) / scale
    vn = (values if offset is None else values - offset) / scale
    tree = cKDTree(q)
    spacing = float(np.median(tree.query(q, k=2)[0][:, 1])) * scale
    if isinstance(smoothing, str):
        if smoothing != "auto":
            raise SurfaceError(f"surface {name!r}: smoothing {smoothing!r} is neither a number >= 0 nor \"auto\"")
        smoothing = choose_smoothing(q, vn)[0] if method == "tps" else 0.0
    if method == "idw":
        local, glob = _idw(q, vn, tree), None
    elif len(q) <= GLOBAL_LIMIT:
        local, glob = None, GlobalThinPlate(q, vn, smoothing=smoothing)
    else:
        local = LocalThinPlate(q, vn, smoothing=smoothing, neighbors=LOCAL_NEIGHBORS)
        qt, vt = _thin(q, vn, GLOBAL_LIMIT // 2)
        glob = GlobalThinPlate(qt, vt, smoothing=max(smoothing, 1e-6))
    return HeightField(method, center, scale, spacing, local, glob, tree, offset, float(smoothing))


def _check_method(method: str, name: str) -> None:
    if method not in ("tps", "idw"):
        raise SurfaceError(f"surface {name!r}: interpolation {method!r} is not one of ['tps', 'idw']")


def _idw(q: np.ndarray, vn: np.ndarray, tree: cKDTree):
    k = min(IDW_NEIGHBORS, len(q))
    columns = vn.reshape(len(vn), -1)

    def evaluate(x: np.ndarray) -> np.ndarray:
        d, i = tree.query(x, k=k)
        weight = 1.0 / np.maximum(d, 1e-12) ** 2
        out = np.sum(weight[:, :, None] * columns[i], axis=1) / np.sum(weight, axis=1)[:, None]
        exact = d[:, 0] <= 1e-12
        out[exact] = columns[i[exact, 0]]
        return out.reshape((len(x),) + vn.shape[1:])

    return evaluate


def _thin(q: np.ndarray, vn: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Average the data in square bins so that about ``target`` points remain."""
    lo, hi = q.min(axis=0), q.max(axis=0)
    area = float(np.prod(np.maximum(hi - lo, 1e-12)))
    cell = np.sqrt(area / target)
    keys = np.floor((q - lo) / cell).astype(np.int64)
    _, labels = np.unique(keys, axis=0, return_inverse=True)
    labels = labels.ravel()
    counts = np.bincount(labels)
    columns = vn.reshape(len(vn), -1)
    qt = np.column_stack([np.bincount(labels, q[:, k]) for k in range(2)]) / counts[:, None]
    vt = np.column_stack([np.bincount(labels, columns[:, k]) for k in range(columns.shape[1])]) / counts[:, None]
    return qt, vt.reshape((len(vt),) + vn.shape[1:])
