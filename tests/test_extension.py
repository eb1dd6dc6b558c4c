"""Surfaces whose data stop short of the walls are extended smoothly; duplicates are merged."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from foldmesh.datasets import Horizon, layered_model
from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec
from foldmesh.pipeline import mesh
from foldmesh.plc import edge_incidence
from foldmesh.geometry.quality import tet_volumes

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline

BOX = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))


def _tilted_model(coverage: float, *, duplicates: int = 0, seed: int = 0):
    """One planar, tilted horizon z = -500 + 0.1 (x - 1000) + 0.05 (y - 750), data on a centred patch."""
    rng = np.random.default_rng(seed)
    xy = np.array([1000.0, 750.0]) + (rng.random((600, 2)) - 0.5) * [2000 * coverage, 1500 * coverage]
    z = -500 + 0.1 * (xy[:, 0] - 1000) + 0.05 * (xy[:, 1] - 750)
    pts = np.column_stack([xy, z])
    if duplicates:
        copies = pts[:duplicates] + [0, 0, 0.5]  # same x, y, another z
        pts = np.vstack([pts, copies, pts[:duplicates]])
    model = Model("tilted", (SurfaceSpec("top", data=PointCloud(pts)),), domain=BOX,
                  mesh=MeshOptions(refine_length=150.0),
                  units=(UnitSpec("below", 0, ((1000, 750, -900),)), UnitSpec("above", 1, ((1000, 750, -100),))))
    below = 3e6 * 500.0  # the mean height of the plane over the box is -500
    return model, {"below": below, "above": 3e6 * 1000 - below}


def _volumes(result):
    return {m["name"]: m["volume"] for m in result.summary["materials"]}


def test_a_plane_known_on_a_third_of_the_box_is_extended_exactly():
    model, exact = _tilted_model(0.35)
    result = mesh(model)
    top = result.summary["surfaces"][0]
    assert top["extension"]["extended"]
    assert 0.8 < top["extension"]["fraction"] < 0.9  # 1 - 0.35**2 of the area lies beyond the data
    assert top["extension"]["max_distance_to_data"] > 500
    for name, volume in _volumes(result).items():
        assert volume == pytest.approx(exact[name], rel=1e-3)


def test_extension_is_smooth_without_overshoot():
    """The extended anticline stays between its own extreme values and has no spikes."""
    h = Horizon("H", -500.0, 80.0, 0.0, 1000.0, 1000.0, 1500.0)
    model, truth = layered_model(horizons=(h,), fault=None, coverage=0.7, refine_length=120.0,
                                 points_per_surface=1200, noise=0.0)
    result = mesh(model)
    faces = result.faces[result.facet_markers == 1]
    z = result.points[np.unique(faces), 2]
    assert z.max() <= -500 + 80 + 1.0
    assert z.min() >= -500 - 80 - 150  # beyond the data the limbs continue, but not wildly
    # Smooth: neighbouring vertices differ in height by much less than an edge length.
    edges, _, _ = edge_incidence(faces)
    p = result.points
    dz = np.abs(p[edges[:, 0], 2] - p[edges[:, 1], 2])
    dl = np.linalg.norm(p[edges[:, 0], :2] - p[edges[:, 1], :2], axis=1)
    assert np.max(dz / dl) < 0.6


def test_duplicates_are_merged_and_reported():
    model, exact = _tilted_model(1.0, duplicates=50)
    result = mesh(model)
    # 100 planted duplicates; random points closer than 5 % of the spacing merge too.
    assert 100 <= result.summary["surfaces"][0]["duplicates_merged"] <= 105
    for name, volume in _volumes(result).items():
        assert volume == pytest.approx(exact[name], rel=1e-3)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.floats(-0.75, -0.6), st.floats(-0.4, -0.25), st.floats(0.0, 0.1), st.floats(0.0, 0.08),
    st.booleans(), st.integers(0, 2**16),
)
# Found by hypothesis: the triple point of B, the fault and the ymin wall lay 7e-7 outside the wall (found in B's
# parameter plane); the mesh reached outside the box (volume 3 + 1.9e-8).  Nodes of wall lines move onto the wall.
@example(-0.75, -0.34803133950956266, 0.0, 0.06209354442403777, True, 65535)
def test_random_layered_models_give_valid_closed_meshes(base1, base2, amp1, amp2, faulted, seed):
    box = Box((0.0, 0.0, -1.0), (2.0, 1.5, 0.0))  # a unit-size model: tolerances are relative
    horizons = (Horizon("A", base1, amp1, 0.02, 1.0, 1.0, 1.5), Horizon("B", base2, amp2, 0.02, 1.0, 1.0, 1.5))
    model, truth = layered_model(box=box, horizons=horizons, fault=faulted, refine_length=0.2,
                                 points_per_surface=500, noise=0.002, seed=seed)
    result = mesh(model)
    vols = tet_volumes(result.points, result.tets)
    assert vols.min() > 0
    assert vols.sum() == pytest.approx(box.volume, rel=1e-9)
    assert np.all((result.points >= box.lower) & (result.points <= box.upper))  # nothing outside a wall
    # Closed: every PLC edge is shared by at least two triangles.
    _, counts, _ = edge_incidence(result.plc.triangles)
    assert counts.min() >= 2
    assert result.summary["counts"]["compartments"] == (6 if faulted else 3)
    assert set(np.unique(result.facet_markers).tolist()) == set(result.surface_names)
    for name, exact in truth.unit_volumes.items():
        assert _volumes(result)[name] == pytest.approx(exact, rel=2e-2)
