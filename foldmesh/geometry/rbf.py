"""Thin-plate spline interpolation in the plane, compiled: neighbour-limited and global.

:class:`LocalThinPlate` evaluates exactly what
``scipy.interpolate.RBFInterpolator(y, d, kernel="thin_plate_spline",
smoothing=s, neighbors=k)`` evaluates — for each query the thin-plate spline
with a linear polynomial through its ``k`` nearest data points, the
polynomial on those points shifted and scaled to [-1, 1], the data's
smoothing on the diagonal — to round-off (the same system, solved by LU with
partial pivoting).  scipy builds and solves one small system per distinct
neighbourhood in a Python loop (about 60 µs each, a quarter of a million of
them for a horizon of 12,000 points evaluated on its working grid); here the
systems are built, solved and evaluated in one compiled loop over the
neighbourhoods, in parallel.

:class:`GlobalThinPlate` is ``RBFInterpolator(y, d,
kernel="thin_plate_spline", smoothing=s)`` without neighbours: the same
system, solved by the same LAPACK call (``dgesv``); its evaluation (scipy:
a (queries x data) matrix built on one thread, then a product) is one
compiled parallel loop over the queries.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.linalg.lapack import dgesv
from scipy.spatial import cKDTree

from foldmesh.geometry.jit import njit

__all__ = ["LocalThinPlate", "GlobalThinPlate"]

#: Monomials of the linear polynomial: 1, x, y (scipy's order for degree 1 in two dimensions).
_MONOMIALS = 3


class LocalThinPlate:
    """A thin-plate spline through the ``neighbors`` nearest data points of each query.

    Parameters
    ----------
    y : (p, 2) float
        Data points (distinct).
    d : (p,) or (p, s) float
        Values at them.
    smoothing : float
        Added to the kernel matrix's diagonal (0 interpolates).
    neighbors : int
        Data points per query (at most ``p``).
    """

    def __init__(self, y: np.ndarray, d: np.ndarray, *, smoothing: float, neighbors: int):
        self.y = np.ascontiguousarray(y, dtype=np.float64)
        values = np.asarray(d, dtype=np.float64)
        self.value_shape = values.shape[1:]
        self.d = np.ascontiguousarray(values.reshape(len(values), -1))
        self.smoothing = float(smoothing)
        self.neighbors = int(min(neighbors, len(self.y)))
        self.tree = cKDTree(self.y)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Values at (q, 2) points: (q,) or (q, s)."""
        x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 2)
        if len(x) == 0:
            return np.zeros((0,) + self.value_shape)
        _, index = self.tree.query(x, self.neighbors, workers=-1)
        index = np.sort(np.asarray(index, dtype=np.int64).reshape(len(x), -1), axis=1)
        sets, order, starts = _group(index)
        out = np.empty((len(x), self.d.shape[1]))
        if _evaluate(self.y, self.d, self.smoothing, sets, x, order, starts, out):
            raise np.linalg.LinAlgError("Singular matrix: the nearest data points of a query lie on one line (the "
                                        "linear polynomial through them is not determined).")
        return out.reshape((len(x),) + self.value_shape)


class GlobalThinPlate:
    """A thin-plate spline with a linear polynomial through all of its data points.

    Parameters
    ----------
    y : (p, 2) float
        Data points (distinct, not all on one line).
    d : (p,) or (p, s) float
        Values at them.
    smoothing : float
        Added to the kernel matrix's diagonal (0 interpolates).
    """

    def __init__(self, y: np.ndarray, d: np.ndarray, *, smoothing: float):
        self.y = np.ascontiguousarray(y, dtype=np.float64)
        values = np.asarray(d, dtype=np.float64)
        self.value_shape = values.shape[1:]
        lo, hi = self.y.min(axis=0), self.y.max(axis=0)
        self.shift = 0.5 * (hi + lo)
        scale = 0.5 * (hi - lo)
        self.scale = np.where(scale == 0.0, 1.0, scale)
        n = len(self.y)
        monomials = np.column_stack([np.ones(n), (self.y - self.shift) / self.scale])
        if n < _MONOMIALS or np.linalg.matrix_rank(monomials) < _MONOMIALS:
            raise np.linalg.LinAlgError(f"Singular matrix: the {n} data points lie on one line (the linear "
                                        "polynomial through them is not determined).")
        lhs = np.zeros((n + _MONOMIALS, n + _MONOMIALS), order="F")
        _kernel_matrix(self.y, float(smoothing), self.shift, self.scale, lhs)
        rhs = np.zeros((n + _MONOMIALS, values.reshape(n, -1).shape[1]), order="F")
        rhs[:n] = values.reshape(n, -1)
        _, _, coeffs, info = dgesv(lhs, rhs, overwrite_a=True, overwrite_b=True)
        if info > 0:
            raise np.linalg.LinAlgError("Singular matrix: the data points lie on one line, or two coincide.")
        self.coeffs = np.ascontiguousarray(coeffs)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Values at (q, 2) points: (q,) or (q, s)."""
        x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 2)
        out = np.empty((len(x), self.coeffs.shape[1]))
        if len(x):
            _evaluate_global(self.y, self.coeffs, self.shift, self.scale, x, out)
        return out.reshape((len(x),) + self.value_shape)


@njit
def _kernel_matrix(y, smoothing, shift, scale, lhs):  # pragma: no cover - compiled
    """The spline's system (scipy's layout): kernel block with ``smoothing`` on its diagonal, then 1, x, y."""
    n = y.shape[0]
    for i in range(n):
        for j in range(i):
            dx, dy = y[i, 0] - y[j, 0], y[i, 1] - y[j, 1]
            lhs[i, j] = lhs[j, i] = _thin_plate(dx * dx + dy * dy)
        lhs[i, i] = smoothing
        lhs[i, n], lhs[i, n + 1], lhs[i, n + 2] = 1.0, (y[i, 0] - shift[0]) / scale[0], (y[i, 1] - shift[1]) / scale[1]
        lhs[n, i], lhs[n + 1, i], lhs[n + 2, i] = lhs[i, n], lhs[i, n + 1], lhs[i, n + 2]


@njit(parallel=True)
def _evaluate_global(y, coeffs, shift, scale, x, out):  # pragma: no cover - compiled
    n, columns = y.shape[0], coeffs.shape[1]
    for q in numba.prange(x.shape[0]):
        x0, x1 = x[q, 0], x[q, 1]
        h0, h1 = (x0 - shift[0]) / scale[0], (x1 - shift[1]) / scale[1]
        for c in range(columns):
            out[q, c] = coeffs[n, c] + coeffs[n + 1, c] * h0 + coeffs[n + 2, c] * h1
        for j in range(n):
            dx, dy = x0 - y[j, 0], x1 - y[j, 1]
            phi = _thin_plate(dx * dx + dy * dy)
            for c in range(columns):
                out[q, c] += phi * coeffs[j, c]


def _group(index: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Queries with the same neighbourhood share one system (as in scipy): the distinct rows of ``index``, the
    queries ordered by row, and where each row's queries start in that order."""
    codes = _row_codes(index)
    _, first, which = np.unique(codes, return_index=True, return_inverse=True)
    which = which.ravel()
    sets = index[first]
    if not _rows_match(index, sets, which):  # two neighbourhoods with one code (never seen): compare whole rows
        sets, which = np.unique(index, axis=0, return_inverse=True)
        which = which.ravel()
    order = np.argsort(which, kind="stable")
    return sets, order, np.searchsorted(which[order], np.arange(len(sets) + 1))


@njit
def _row_codes(index):  # pragma: no cover - compiled
    """A 64-bit code of each row (FNV-1a over its entries, wrapping)."""
    out = np.empty(index.shape[0], dtype=np.uint64)
    prime = np.uint64(1099511628211)
    for r in range(index.shape[0]):
        h = np.uint64(14695981039346656037)
        for c in range(index.shape[1]):
            h = (h ^ np.uint64(index[r, c])) * prime
        out[r] = h
    return out


@njit
def _rows_match(index, sets, which):  # pragma: no cover - compiled
    for r in range(index.shape[0]):
        for c in range(index.shape[1]):
            if index[r, c] != sets[which[r], c]:
                return False
    return True


@numba.njit(inline="always")
def _thin_plate(r2):  # pragma: no cover - compiled
    """r^2 log r from r^2 (0 at 0); inlined into the kernels, so never compiled (nor cached) on its own."""
    if r2 == 0.0:
        return 0.0
    r = np.sqrt(r2)
    return r * r * np.log(r)


@njit(parallel=True)
def _evaluate(y, d, smoothing, sets, x, order, starts, out):  # pragma: no cover - compiled
    """Solve every neighbourhood's system and evaluate its queries into ``out`` ; the number of singular systems."""
    count, k = sets.shape
    size = k + _MONOMIALS
    columns = d.shape[1]
    failed = 0
    for s in numba.prange(count):
        nb = sets[s]
        a = np.empty((size, size))
        b = np.zeros((size, columns))
        lo0, lo1, hi0, hi1 = np.inf, np.inf, -np.inf, -np.inf
        for i in range(k):
            lo0, hi0 = min(lo0, y[nb[i], 0]), max(hi0, y[nb[i], 0])
            lo1, hi1 = min(lo1, y[nb[i], 1]), max(hi1, y[nb[i], 1])
        shift0, shift1 = 0.5 * (hi0 + lo0), 0.5 * (hi1 + lo1)
        scale0, scale1 = 0.5 * (hi0 - lo0), 0.5 * (hi1 - lo1)
        scale0 = 1.0 if scale0 == 0.0 else scale0
        scale1 = 1.0 if scale1 == 0.0 else scale1
        for i in range(k):
            for j in range(i + 1):
                dx, dy = y[nb[i], 0] - y[nb[j], 0], y[nb[i], 1] - y[nb[j], 1]
                a[i, j] = a[j, i] = _thin_plate(dx * dx + dy * dy)
            a[i, i] += smoothing
            a[i, k], a[i, k + 1], a[i, k + 2] = 1.0, (y[nb[i], 0] - shift0) / scale0, (y[nb[i], 1] - shift1) / scale1
            a[k, i], a[k + 1, i], a[k + 2, i] = a[i, k], a[i, k + 1], a[i, k + 2]
            for c in range(columns):
                b[i, c] = d[nb[i], c]
        for i in range(k, size):
            for j in range(k, size):
                a[i, j] = 0.0
        if not _solve(a, b):
            failed += 1
            continue
        for t in range(starts[s], starts[s + 1]):
            q = order[t]
            xhat0, xhat1 = (x[q, 0] - shift0) / scale0, (x[q, 1] - shift1) / scale1
            for c in range(columns):
                value = b[k, c] + b[k + 1, c] * xhat0 + b[k + 2, c] * xhat1
                for i in range(k):
                    dx, dy = x[q, 0] - y[nb[i], 0], x[q, 1] - y[nb[i], 1]
                    value += _thin_plate(dx * dx + dy * dy) * b[i, c]
                out[q, c] = value
    return failed


@njit
def _solve(a, b):  # pragma: no cover - compiled
    """Solve ``a x = b`` in place (x in ``b``) by LU with partial pivoting; False if a pivot is exactly 0."""
    n = a.shape[0]
    columns = b.shape[1]
    for p in range(n):
        pivot, best = p, abs(a[p, p])
        for i in range(p + 1, n):
            if abs(a[i, p]) > best:
                pivot, best = i, abs(a[i, p])
        if best == 0.0:
            return False
        if pivot != p:
            for j in range(n):
                a[p, j], a[pivot, j] = a[pivot, j], a[p, j]
            for c in range(columns):
                b[p, c], b[pivot, c] = b[pivot, c], b[p, c]
        inverse = 1.0 / a[p, p]
        for i in range(p + 1, n):
            factor = a[i, p] * inverse
            if factor != 0.0:
                for j in range(p + 1, n):
                    a[i, j] -= factor * a[p, j]
                for c in range(columns):
                    b[i, c] -= factor * b[p, c]
    for p in range(n - 1, -1, -1):
        for c in range(columns):
            value = b[p, c]
            for j in range(p + 1, n):
                value -= a[p, j] * b[j, c]
            b[p, c] = value / a[p, p]
    return True
