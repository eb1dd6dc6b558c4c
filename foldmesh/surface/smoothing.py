"""``smoothing = "auto"``: the thin-plate spline smoothing of a height field chosen by generalized cross-validation.

The smoothing spline ``f`` minimises ``sum (w_i - f(q_i))**2 + lam * J(f)``
(``J`` the bending energy), which is the linear system
``(K + lam I) c + P d = w``, ``P' c = 0`` that
:class:`scipy.interpolate.RBFInterpolator` solves with ``smoothing = lam``.
With ``Q`` an orthonormal basis of the null space of ``P'`` and
``Q' K Q = V diag(e) V'``, the residual is
``r(lam) = lam Q V diag(1 / (e + lam)) V' Q' w`` and the trace of ``I - A(lam)``
is ``sum lam / (e + lam)``, so the generalized cross-validation score
``GCV(lam) = n |r|**2 / tr(I - A)**2`` (Craven & Wahba 1979) costs one
eigendecomposition for every ``lam`` at once.  Noise-free data of a smooth
surface give their smallest score as ``lam -> 0``, and the data of a plane fit
equally well at any ``lam`` (an estimated noise below :data:`NOISE_FLOOR`): the
choice is then exactly 0 (interpolation), so ``"auto"`` is the same as
``smoothing = 0`` on such data.
Clouds above :data:`GCV_POINTS` choose on a spatially even subset and scale the
choice to the full cloud (the data term grows with the number of points, the
bending energy does not).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist
from threadpoolctl import threadpool_limits

__all__ = ["choose_smoothing", "GCV_POINTS", "CANDIDATES"]

#: Most points the eigendecomposition is made on (about 0.5 s on one core at 1000; the cost grows as the cube).
GCV_POINTS = 1000
#: The smoothing values tried (coordinates and heights scaled to the unit size of the data, as fitted).
CANDIDATES = np.logspace(-10, 1, 89)
#: A choice whose GCV score is within this relative margin of the score as lam -> 0 is no better than
#: interpolating: the data are taken as exact and the smoothing is 0.
NO_GAIN = 0.02
#: Estimated noise (relative to the size of the data) below which the data are exact: ten times the grid that
#: clouds are snapped to when read (:attr:`foldmesh.tol.Tolerance.data_grid`, 1e-6 of the model), whose rounding
#: GCV would otherwise smooth away on a plane, where every smoothing fits equally well.
NOISE_FLOOR = 1e-5


def choose_smoothing(q: np.ndarray, w: np.ndarray, *, seed: int = 0) -> tuple[float, dict]:
    """The smoothing ``lam`` minimising the GCV score of a thin-plate spline through (n, 2) ``q`` with heights ``w``.

    ``q`` and ``w`` ((n,) heights or (n, d) vector values, which share one
    smoothing) are in the scaled coordinates the spline is fitted in
    (:func:`foldmesh.surface.interpolate.fit_field`).

    Returns
    -------
    lam : float
        For the full cloud of ``len(q)`` points; 0 when smoothing does not
        lower the score (exact data).
    info : dict
        ``method`` ("gcv"), ``points_used``, ``noise`` (the estimated
        standard deviation of the data about the surface, in the scaled units).
    """
    q, w = np.asarray(q, dtype=float), np.asarray(w, dtype=float)
    w = w.reshape(len(w), -1)  # vector values (a mapped sheet's points) share one smoothing
    n = len(q)
    subset = _even_subset(q, GCV_POINTS, seed=seed) if n > GCV_POINTS else np.arange(n)
    qs, ws = q[subset], w[subset]
    m = len(qs)
    r = cdist(qs, qs)
    with np.errstate(divide="ignore", invalid="ignore"):
        kernel = np.where(r > 0, r * r * np.log(r), 0.0)
    poly = np.column_stack([np.ones(m), qs])
    # One BLAS thread: as fast at this size on a shared machine, and the same bits on every run.
    with threadpool_limits(limits=1):
        basis, _ = np.linalg.qr(poly, mode="complete")
        null = basis[:, 3:]
        e, v = np.linalg.eigh(null.T @ kernel @ null)
    e = np.maximum(e, 0.0)
    z2 = np.sum((v.T @ (null.T @ ws)) ** 2, axis=1)
    lam = CANDIDATES[:, None]
    shrink = lam / (e[None, :] + lam)
    residual = np.sum(shrink**2 * z2[None, :], axis=1)
    trace = np.sum(shrink, axis=1)
    score = m * residual / trace**2
    # The limit lam -> 0: residual ~ lam^2 sum (z/e)^2, trace ~ lam sum 1/e.
    positive = e > e.max() * 1e-14
    limit = m * np.sum(z2[positive] / e[positive] ** 2) / np.sum(1.0 / e[positive]) ** 2
    best = int(np.argmin(score))
    info = {"method": "gcv", "points_used": int(m),
            "noise": float(np.sqrt(residual[best] / trace[best] / w.shape[1]))}
    if not score[best] < (1.0 - NO_GAIN) * limit or info["noise"] < NOISE_FLOOR:
        info["noise"] = 0.0
        return 0.0, info
    return float(CANDIDATES[best] * n / m), info


def _even_subset(q: np.ndarray, target: int, *, seed: int) -> np.ndarray:
    """Indices of about ``target`` points spread evenly over the cloud (one random point per square bin)."""
    lo, hi = q.min(axis=0), q.max(axis=0)
    cell = np.sqrt(float(np.prod(np.maximum(hi - lo, 1e-12))) / target)
    keys = np.floor((q - lo) / cell).astype(np.int64)
    order = np.random.default_rng(seed).permutation(len(q))
    _, first = np.unique(keys[order], axis=0, return_index=True)
    chosen = order[first]
    if len(chosen) > target:
        chosen = np.random.default_rng(seed).choice(chosen, target, replace=False)
    return np.sort(chosen)
