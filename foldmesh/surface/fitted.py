"""The result of fitting one surface: its sheet and the facts summary.json reports about the fit."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["FittedSurface"]


@dataclass(frozen=True, eq=False)
class FittedSurface:
    """One model surface fitted to its data.

    Attributes
    ----------
    sheet : Sheet, MappedSheet or MeshSheet
        The surface: parameter map, lift, outline, working mesh.
    data_loop : (k, 2) float
        The data's boundary in the sheet's parameter plane (what lies outside
        it is extension).
    planarity : float
        PCA ratio s3/s2 of the data.
    points : int
        Data points (or vertices) used.
    spacing : float
        Median data spacing.
    boundary : str
        The boundary method that was used.
    duplicates_merged : int
        Duplicate or near-duplicate points merged before fitting.
    duplicate_spread : float
        Largest height spread among merged points.
    routing : dict or None
        The routing decision and the numbers behind it, as reported.
    loops : tuple of int
        Vertex counts of a triangulated source's boundary loops.
    smoothing : float or None
        The thin-plate spline smoothing used (chosen by GCV for ``smoothing =
        "auto"``); None where the lift is not a height field.
    fit_misfit : dict or None
        Misfit of the (merged) data to the fitted height field: ``rms``,
        ``max`` (model units), ``where`` (the worst point, local
        coordinates) and ``points`` (the data points measured: all of them
        with smoothing, an even sample of ``FIT_CHECK_SAMPLE`` for an
        interpolating spline, whose misfit is rounding); None where the lift
        is not a height field.
    pending : bool
        A folded sheet that faults may bound: fitted at the longest
        extension, its reach still to be decided
        (:func:`foldmesh.surface.fit.bound_folds`).
    unfolding : CloudUnfolding or None
        The unfolding of a folded cloud, kept to extend its sheet again.
    """

    sheet: object
    data_loop: np.ndarray
    planarity: float
    points: int
    spacing: float
    boundary: str
    duplicates_merged: int = 0
    duplicate_spread: float = 0.0
    routing: dict | None = None
    loops: tuple[int, ...] = field(default_factory=tuple)
    smoothing: float | None = None
    fit_misfit: dict | None = None
    pending: bool = False
    unfolding: object = None
