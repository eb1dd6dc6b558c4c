"""fit_surface: one model surface fitted to its data; fault_blocks and kept_side: which side of a fault a horizon
keeps."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers import UTM

from foldmesh.datasets import Fault, Horizon
from foldmesh.datatypes import PointCloud
from foldmesh.errors import SurfaceError
from foldmesh.io.load import load_surface
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec
from foldmesh.surface import Sheet, fault_blocks, fit_surface, kept_side
from foldmesh.tol import Tolerance

BOX = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
ANTICLINE = Horizon("H", -500.0, 100.0, 20.0, 1000.0, 1000.0, 1500.0)
FAULT = Fault("F", 1100.0, 750.0, -500.0, np.tan(np.radians(10)), 1 / np.tan(np.radians(70)))


def _horizon_cloud(n, *, x=(0.0, 2000.0), seed=0):
    rng = np.random.default_rng(seed)
    xy = np.column_stack([rng.uniform(*x, n), rng.uniform(0.0, 1500.0, n)])
    return np.column_stack([xy, ANTICLINE(xy[:, 0], xy[:, 1])])


def _fault_cloud(n, seed=1):
    rng = np.random.default_rng(seed)
    y, z = rng.uniform(0.0, 1500.0, n), rng.uniform(-1000.0, 0.0, n)
    return np.column_stack([FAULT(y, z), y, z])


def _local(points):
    """Model coordinates without the UTM offset -> the run's local frame (relative to the box's lower corner)."""
    return np.asarray(points, float) - np.asarray(BOX.lower)


def _model(*surfaces, refine_length=150.0):
    return Model("fit", surfaces=tuple(surfaces), domain=BOX.shifted(UTM),
                 mesh=MeshOptions(refine_length=refine_length))


def _fit_all(model):
    """What the pipeline does before the intersection stage, at UTM coordinates."""
    tol = Tolerance(scale=model.domain.diagonal)
    origin = np.asarray(model.domain.lower)
    box = model.domain.shifted(-origin)
    data = [load_surface(spec, origin=origin, tol=tol) for spec in model.surfaces]
    fitted = [fit_surface(spec, d, model=model, box=box, origin=origin, tol=tol)
              for spec, d in zip(model.surfaces, data)]
    return fitted, data, origin


@pytest.fixture(scope="module")
def anticline_and_fault():
    model = _model(SurfaceSpec("H", data=PointCloud(_horizon_cloud(500) + UTM)),
                   SurfaceSpec("F", role="fault", data=PointCloud(_fault_cloud(300) + UTM), refine_length=90.0))
    return (model, *_fit_all(model))


def _distance_to_loop(points, loop):
    a, b = loop, np.roll(loop, -1, axis=0)
    d = b - a
    t = np.clip(np.einsum("pkd,kd->pk", points[:, None] - a[None], d) / np.einsum("kd,kd->k", d, d), 0, 1)
    return np.linalg.norm(a[None] + t[..., None] * d[None] - points[:, None], axis=2).min(axis=1)


# --- fit_surface ---------------------------------------------------------------------------------


def test_a_cloud_becomes_a_sheet_with_its_marker_role_and_length(anticline_and_fault):
    _, fitted, data, _ = anticline_and_fault
    horizon, fault = fitted
    assert isinstance(horizon.sheet, Sheet) and isinstance(fault.sheet, Sheet)
    assert (horizon.sheet.name, horizon.sheet.marker, horizon.sheet.role, horizon.sheet.length) == \
        ("H", 1, "horizon", 150.0)
    assert (fault.sheet.name, fault.sheet.marker, fault.sheet.role, fault.sheet.length) == ("F", 2, "fault", 90.0)
    assert not horizon.sheet.finite  # extend = true: it reaches past the walls
    assert horizon.points == 500 and fault.points == 300
    assert horizon.routing["unfold"] == "pca" and horizon.boundary == "alpha"  # a gentle anticline is planar enough
    assert 0 < horizon.planarity < 0.5 and fault.planarity < horizon.planarity


def test_the_sheet_interpolates_its_data(anticline_and_fault):
    _, fitted, data, _ = anticline_and_fault
    for fit, d in zip(fitted, data):
        # TPS without smoothing passes through every point; near-duplicates (closer than 5 % of the spacing,
        # a few in a random cloud) are merged first, and their heights differ by at most the reported spread.
        assert fit.duplicates_merged < 10
        assert np.abs(fit.sheet.offset(d.points)).max() <= fit.duplicate_spread + 1e-6
    # Between the data, the anticline is followed to well under its 100 m amplitude (measured 0.07 m).
    rng = np.random.default_rng(5)
    xy = rng.uniform([300, 200], [1700, 1300], (200, 2))
    truth = _local(np.column_stack([xy, ANTICLINE(xy[:, 0], xy[:, 1])]))
    assert np.abs(fitted[0].sheet.offset(truth)).max() < 0.5


@pytest.mark.parametrize("smoothing", [0.0, 1e-4], ids=["interpolating", "smoothed"])
def test_the_fit_misfit_is_measured_on_every_point_with_smoothing_and_on_a_sample_without(smoothing):
    """With smoothing the misfit is the fit's, on every data point; an interpolating spline's is rounding, a check
    of its solves on an even sample of at most FIT_CHECK_SAMPLE points (of ~4,500: every third)."""
    from foldmesh.surface.fit import FIT_CHECK_SAMPLE

    cloud = _horizon_cloud(4500, seed=3) + UTM
    model = _model(SurfaceSpec("H", data=PointCloud(cloud), smoothing=smoothing))
    (fit,), (data,), _ = _fit_all(model)
    misfit = fit.fit_misfit
    distinct = fit.points - fit.duplicates_merged  # near-duplicates of the random cloud merged first
    assert distinct > 4400
    assert misfit["points"] == (distinct if smoothing > 0 else len(range(0, distinct, 3)))
    assert smoothing > 0 or misfit["points"] <= FIT_CHECK_SAMPLE
    residual = np.abs(fit.sheet.offset(data.points))
    if smoothing == 0:
        assert misfit["max"] < 1e-6 * model.domain.diagonal and residual.max() < 1e-6 * model.domain.diagonal
    else:  # every point measured: the reported max is the largest residual of all, and sits where reported
        assert misfit["max"] == pytest.approx(residual.max(), rel=1e-6) and misfit["max"] > 1e-3
        worst = data.points[np.argmax(residual)]
        np.testing.assert_allclose(misfit["where"], worst, atol=1e-6 * model.domain.diagonal)


def test_the_data_loop_surrounds_the_data(anticline_and_fault):
    from foldmesh.boundary import points_in_loop

    _, fitted, data, _ = anticline_and_fault
    for fit, d in zip(fitted, data):
        uv = fit.sheet.to_uv(d.points)
        loop = fit.data_loop
        assert loop.shape[1] == 2 and len(loop) >= 3
        on_loop = _distance_to_loop(uv, loop) < 1e-6
        assert np.all(points_in_loop(uv, loop) | on_loop)
        assert on_loop.sum() >= len(loop)  # the alpha shape's vertices are data points
        # Close to the data: the alpha shape encloses most of the convex hull of a convex footprint (measured 96 %).
        area = 0.5 * abs(np.sum(loop[:, 0] * np.roll(loop[:, 1], -1) - np.roll(loop[:, 0], -1) * loop[:, 1]))
        assert area <= 1.0001 * abs(_hull_area(uv))
        assert area >= 0.85 * abs(_hull_area(uv))


def _hull_area(uv):
    from scipy.spatial import ConvexHull

    return ConvexHull(uv).volume


def test_a_surface_outside_the_box_is_refused_naming_it_and_its_span_in_model_coordinates():
    far = _horizon_cloud(60) + [5000.0, 0.0, 0.0] + UTM
    model = _model(SurfaceSpec("Far", data=PointCloud(far)))
    with pytest.raises(SurfaceError, match=r"surface 'Far' lies entirely outside the domain box") as caught:
        _fit_all(model)
    message = str(caught.value)
    spans = re.search(r"its points span \[([^\]]*)\] to \[([^\]]*)\]", message)
    lo, hi = (np.array([float(v) for v in g.split(",")]) for g in spans.groups())
    # Within the data grid's rounding (loading snaps the local coordinates) of the data's own span.
    assert lo == pytest.approx(far.min(axis=0), abs=0.01) and hi == pytest.approx(far.max(axis=0), abs=0.01)
    box = re.search(r"domain box \[([^\]]*)\]", message).group(1)
    assert [float(v) for v in box.split(",")] == list(model.domain.lower) + list(model.domain.upper)


def test_a_surface_that_only_touches_the_box_is_fitted():
    # Data partly outside the box are kept: only data entirely outside are refused.
    model = _model(SurfaceSpec("Half", data=PointCloud(_horizon_cloud(200, x=(1500.0, 2500.0)) + UTM)))
    (fit,), _, _ = _fit_all(model)
    assert fit.sheet.name == "Half" and fit.points == 200


# --- fault_blocks and kept_side ------------------------------------------------------------------


def test_a_horizon_on_one_side_of_a_wall_to_wall_fault_is_bounded_by_it():
    # The fault runs at x ~ 1100; the horizon's data all lie west of x = 900.
    model = _model(SurfaceSpec("West", data=PointCloud(_horizon_cloud(200, x=(0.0, 900.0)) + UTM)),
                   SurfaceSpec("Whole", data=PointCloud(_horizon_cloud(200, seed=3) + UTM)),
                   SurfaceSpec("F", role="fault", data=PointCloud(_fault_cloud(200) + UTM)))
    fitted, data, _ = _fit_all(model)
    sheets = [f.sheet for f in fitted]
    sides = fault_blocks(model, sheets, data)
    # "Whole" spans both sides (not 98 % on one), and a fault is bounded by nothing.
    assert list(sides) == [0]
    ((fault, sign),) = sides[0]
    assert fault == 2 and sign == np.sign(sheets[2].offset(data[0].points[:1]))[0]
    assert kept_side(data[0].points, sides[0], sheets).all()
    east = _local([[1800.0, 700.0, ANTICLINE(1800.0, 700.0)]])
    assert not kept_side(east, sides[0], sheets)[0]
    assert kept_side(east, [], sheets)[0]  # no bounding fault: everything is kept


def test_bounded_by_in_the_model_overrides_the_share_rule():
    model = _model(SurfaceSpec("Whole", data=PointCloud(_horizon_cloud(300) + UTM), bounded_by=("F",)),
                   SurfaceSpec("F", role="fault", data=PointCloud(_fault_cloud(200) + UTM)))
    fitted, data, _ = _fit_all(model)
    sheets = [f.sheet for f in fitted]
    ((fault, sign),) = fault_blocks(model, sheets, data)[0]
    side = np.sign(sheets[1].offset(data[0].points))
    assert fault == 1 and sign == (1.0 if np.mean(side > 0) >= 0.5 else -1.0)  # the side holding most of its data
    assert 0.02 < np.mean(side > 0) < 0.98  # data on both sides: only bounded_by makes it a fault block


def test_a_fault_that_dies_out_bounds_no_horizon():
    model = _model(SurfaceSpec("West", data=PointCloud(_horizon_cloud(200, x=(0.0, 900.0)) + UTM)),
                   SurfaceSpec("F", role="fault", data=PointCloud(_fault_cloud(200) + UTM), extend=False))
    fitted, data, _ = _fit_all(model)
    assert fitted[1].sheet.finite
    assert fault_blocks(model, [f.sheet for f in fitted], data) == {}
