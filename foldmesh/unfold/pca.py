"""Best-fit plane of a point cloud and projection onto it."""

from __future__ import annotations

import logging
from typing import Literal

import numpy as np

from foldmesh.datatypes import PlaneFrame
from foldmesh.errors import UnfoldError

__all__ = ["pca_frame", "planarity", "parameterize", "projection_folds"]

log = logging.getLogger(__name__)


def pca_frame(points: np.ndarray) -> tuple[PlaneFrame, np.ndarray]:
    """Principal axes of a centred cloud.

    Parameters
    ----------
    points : (n, 3) float

    Returns
    -------
    frame : PlaneFrame
        Origin at the centroid; ``e1``, ``e2`` along the two largest principal
        directions; the normal points up (+z) when it is not horizontal, so that
        horizons have heights that grow upwards.
    singular_values : (3,) float
        ``s1 >= s2 >= s3`` of the centred cloud.
    """
    points = np.asarray(points, dtype=float)
    origin = points.mean(axis=0)
    _, s, vt = np.linalg.svd(points - origin, full_matrices=False)
    e1, e2, n = vt
    flip = n[2] < -1e-12 or (abs(n[2]) <= 1e-12 and (n[0] < 0 or (n[0] == 0 and n[1] < 0)))
    if flip:
        n = -n
    e2 = np.cross(n, e1)
    return PlaneFrame(origin, np.vstack([e1, e2, n])), s


def planarity(points: np.ndarray) -> float:
    """The ratio ``s3 / s2`` of PCA singular values: small for a projection-compatible surface."""
    _, s = pca_frame(points)
    return float(s[2] / s[1]) if s[1] > 0 else np.inf


def parameterize(points: np.ndarray, *, method: Literal["pca", "isomap"] = "pca") -> tuple[PlaneFrame, np.ndarray]:
    """2D parameter coordinates of the points of one surface.

    Parameters
    ----------
    points : (n, 3) float
    method : {"pca", "isomap"}
        ``"pca"``: orthogonal projection onto the best-fit plane.
        ``"isomap"``: geodesic unfolding (:func:`foldmesh.unfold.isomap`)
        with its default options; points it leaves out (isolated outliers)
        get NaN.

    Returns
    -------
    frame : PlaneFrame
        The best-fit plane (for ``"isomap"`` only a reference: the map is
        not a projection onto it).
    uv : (n, 2) float
    """
    if method not in ("pca", "isomap"):
        raise UnfoldError(f"unfold method {method!r} is not available here; choose one of ['pca', 'isomap']")
    frame, _ = pca_frame(points)
    if method == "isomap":
        from foldmesh.unfold.isomap import isomap

        return frame, isomap(points).uv
    return frame, frame.to_local(points)[:, :2]


def projection_folds(uv: np.ndarray, triangles: np.ndarray, *, tol: float = 0.0) -> float:
    """Fraction of triangles whose orientation in the plane is flipped against the majority.

    A projection that folds over shows up as triangles of both orientations in
    a triangulation that was consistently oriented on the surface.

    Parameters
    ----------
    uv : (n, 2) float
    triangles : (m, 3) int
    tol : float
        Signed areas within ``tol`` of zero count as neither.
    """
    a, b, c = (uv[triangles[:, k]] for k in range(3))
    area = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
    pos, neg = np.count_nonzero(area > tol), np.count_nonzero(area < -tol)
    return float(min(pos, neg) / max(len(triangles), 1))
