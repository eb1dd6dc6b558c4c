"""Sheets: height fields over a plane frame, the six box faces, outlines, rings and working meshes."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import UTM, plane_cloud, signed_areas
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from foldmesh.boundary import points_in_loop
from foldmesh.surface import BOX_FACE_NAMES, Sheet, box_face_sheets, fit_height
from foldmesh.unfold import pca_frame

LOWER, UPPER = np.array([0.0, 0.0, -1000.0]), np.array([2000.0, 1500.0, 0.0])


def _corners(lower=LOWER, upper=UPPER):
    return np.array([[x, y, z] for x in (lower[0], upper[0]) for y in (lower[1], upper[1])
                     for z in (lower[2], upper[2])])


def _curved_sheet(*, loops=(), seed=0):
    """A horizon: an anticline over a tilted plane, fitted by TPS in its PCA frame."""
    points = plane_cloud(500, seed=seed)
    points[:, 2] += 40 * np.exp(-((points[:, 0] - 500) ** 2 + (points[:, 1] - 500) ** 2) / 2e5)
    frame, _ = pca_frame(points)
    local = frame.to_local(points)
    return Sheet("H", 1, "horizon", frame, fit_height(local[:, :2], local[:, 2]), 100.0, loops), points


def _loop_area(uv):
    x, y = uv[:, 0], uv[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (20, 2), elements=st.floats(-3000, 3000)))
def test_lift_and_to_uv_are_inverse_and_lifted_points_lie_on_the_sheet(uv):
    sheet, _ = _curved_sheet()
    xyz = sheet.lift(uv)
    assert np.abs(sheet.to_uv(xyz) - uv).max() <= 1e-9 * 3000
    assert np.abs(sheet.offset(xyz)).max() <= 1e-9 * 3000


def test_the_sheet_passes_through_its_data_and_offset_is_the_height_along_the_normal():
    sheet, points = _curved_sheet()
    assert np.abs(sheet.offset(points)).max() < 1e-8
    normal = sheet.frame.axes[2]
    assert normal[2] > 0  # horizons point up
    for d in (-25.0, 3.0, 80.0):
        assert sheet.offset(points + d * normal) == pytest.approx(np.full(len(points), d), abs=1e-8)
    assert sheet.distance_to_data(sheet.to_uv(points)).max() < 1e-9
    assert not sheet.finite and sheet.unfold == "pca"


def test_a_planar_sheet_lifts_onto_its_plane():
    sheets = box_face_sheets(LOWER, UPPER, first_marker=7, length=100.0)
    top = sheets[BOX_FACE_NAMES.index("domain_zmax")]
    uv = np.random.default_rng(0).random((50, 2)) * 1000
    assert top.height is None
    assert np.array_equal(top.lift(uv)[:, 2], np.zeros(50))
    assert np.array_equal(top.distance_to_data(uv), np.zeros(50))
    assert np.abs(top.to_uv(top.lift(uv)) - uv).max() < 1e-12


def test_box_faces_have_names_markers_and_outward_normals():
    sheets = box_face_sheets(LOWER, UPPER, first_marker=4, length=50.0)
    assert [s.name for s in sheets] == list(BOX_FACE_NAMES)
    assert [s.marker for s in sheets] == [4, 5, 6, 7, 8, 9]
    assert {s.role for s in sheets} == {"boundary"} and {s.length for s in sheets} == {50.0}
    centre = 0.5 * (LOWER + UPPER)
    for k, sheet in enumerate(sheets):
        axis, side = divmod(k, 2)
        axes = sheet.frame.axes
        assert axes @ axes.T == pytest.approx(np.eye(3), abs=1e-15)
        assert np.linalg.det(axes) == pytest.approx(1.0)  # right-handed
        outward = np.zeros(3)
        outward[axis] = 1.0 if side else -1.0
        assert np.array_equal(axes[2], outward)
        # The face's plane: every lifted point has the wall's coordinate on that axis.
        wall = UPPER[axis] if side else LOWER[axis]
        lifted = sheet.lift(np.random.default_rng(k).random((20, 2)) * 3000 - 1500)
        assert np.array_equal(lifted[:, axis], np.full(20, wall))
        assert sheet.lift(np.zeros((1, 2)))[0] == pytest.approx(np.where(np.arange(3) == axis, wall, centre))


@pytest.mark.parametrize("k", range(6))
def test_outline_of_a_box_face_is_its_rectangle_counter_clockwise_at_the_length(k):
    sheet = box_face_sheets(LOWER, UPPER, first_marker=1, length=100.0)[k]
    length = 130.0
    outline = sheet.outline(_corners(), length)
    axis = k // 2
    others = [a for a in range(3) if a != axis]
    face_area = float(np.prod((UPPER - LOWER)[others]))
    assert _loop_area(outline) == pytest.approx(face_area, rel=1e-12)  # counter-clockwise, the whole face
    steps = np.linalg.norm(outline - np.roll(outline, -1, axis=0), axis=1)
    assert steps.max() <= length * (1 + 1e-12)
    # The four corners of the face are outline vertices.
    corners_uv = sheet.to_uv(_corners())
    for corner in np.unique(np.round(corners_uv, 6), axis=0):
        assert np.linalg.norm(outline - corner, axis=1).min() < 1e-9


def test_outline_of_a_curved_sheet_contains_the_projected_corners():
    sheet, _ = _curved_sheet()
    outline = sheet.outline(_corners(), 100.0)
    corners_uv = sheet.to_uv(_corners())
    shrunk = corners_uv.mean(axis=0) + 0.999 * (corners_uv - corners_uv.mean(axis=0))
    assert points_in_loop(shrunk, outline).all()
    assert _loop_area(outline) > 0


def test_rings_of_a_finite_sheet_lie_on_it_and_keep_the_loop_vertices():
    probe, _ = _curved_sheet()
    square_uv = np.array([[100.0, 100.0], [700.0, 100.0], [700.0, 500.0], [100.0, 500.0]])
    loop = probe.lift(square_uv)
    sheet, _ = _curved_sheet(loops=(loop,))
    assert sheet.finite
    (ring,) = sheet.rings(50.0)
    assert np.abs(sheet.offset(ring)).max() < 1e-8
    ring_uv = sheet.to_uv(ring)
    for corner in square_uv:
        assert np.linalg.norm(ring_uv - corner, axis=1).min() < 1e-9
    assert np.linalg.norm(ring_uv - np.roll(ring_uv, -1, axis=0), axis=1).max() <= 50.0 * (1 + 1e-12)
    assert len(ring) == 2 * 12 + 2 * 8  # 600 / 50 = 12 per long side, 400 / 50 = 8 per short side


def test_working_meshes_planar_two_triangles_curved_a_grid_finite_its_loop():
    face = box_face_sheets(LOWER, UPPER, first_marker=1, length=100.0)[0]
    vertices, triangles = face.working_mesh(_corners(), 50.0)
    assert len(triangles) == 2 and np.array_equal(vertices[:, 0], np.zeros(4))

    sheet, _ = _curved_sheet()
    vertices, triangles = sheet.working_mesh(_corners(), 200.0)
    uv = sheet.to_uv(vertices)
    corners_uv = sheet.to_uv(_corners())
    assert uv.min(axis=0) == pytest.approx(corners_uv.min(axis=0)) and uv.max(axis=0) == pytest.approx(
        corners_uv.max(axis=0))
    assert np.abs(sheet.offset(vertices)).max() < 1e-8
    assert signed_areas(uv, triangles).min() > 0

    square_uv = np.array([[100.0, 100.0], [700.0, 100.0], [700.0, 500.0], [100.0, 500.0]])
    finite, _ = _curved_sheet(loops=(sheet.lift(square_uv),))
    vertices, triangles = finite.working_mesh(None, 100.0)
    uv = finite.to_uv(vertices)
    assert signed_areas(uv, triangles).sum() == pytest.approx(600.0 * 400.0, rel=1e-9)
    assert np.abs(finite.offset(vertices)).max() < 1e-8


def test_a_working_mesh_is_made_once_per_region_and_spacing_and_shared_read_only():
    sheet, _ = _curved_sheet()
    vertices, triangles = sheet.working_mesh(_corners(), 200.0)
    again = sheet.working_mesh(_corners().copy(), 200.0)
    assert again[0] is vertices and again[1] is triangles  # the same region and spacing: not lifted again
    with pytest.raises(ValueError):
        vertices[0, 0] = 1.0  # shared by the column and the intersection stages: nobody may change it
    finer = sheet.working_mesh(_corners(), 100.0)
    wider = sheet.working_mesh(_corners(LOWER - 500.0, UPPER + 500.0), 200.0)
    assert len(finer[0]) > len(vertices) and len(wider[0]) > len(vertices)
    # A replaced sheet (another height field) has its own meshes.
    from dataclasses import replace

    flat = replace(sheet, height=None)
    assert len(flat.working_mesh(_corners(), 200.0)[1]) == 2


def test_the_column_and_intersection_stages_lift_each_working_mesh_once(monkeypatch):
    """The column stage measures crossings on the working meshes build_network then intersects: each sheet's
    mesh is made once in a run (the demo: three horizons in an inferred column, a fault, six walls)."""
    from foldmesh.datasets import demo_model
    from foldmesh.pipeline import mesh

    made = []
    original = Sheet._working_mesh

    def counted(self, corners, spacing):
        made.append((self.name, spacing, None if corners is None else np.asarray(corners).tobytes()))
        return original(self, corners, spacing)

    monkeypatch.setattr(Sheet, "_working_mesh", counted)
    model, _ = demo_model(refine_length=200.0, points_per_surface=2500)  # above GLOBAL_LIMIT: local splines
    result = mesh(model, isolate=False)
    assert result.summary["stratigraphy"]["order_inferred"]
    assert len(made) == len({(name, spacing) for name, spacing, _ in made})  # one region, one lift per sheet
    assert {name for name, _, _ in made} >= {"H1", "H2", "H3", "F1"}


def test_a_sheet_in_utm_coordinates_behaves_as_the_local_one():
    sheet, points = _curved_sheet()
    shifted_points = points + np.asarray(UTM)
    frame, _ = pca_frame(shifted_points)
    local = frame.to_local(shifted_points)
    shifted = Sheet("H", 1, "horizon", frame, fit_height(local[:, :2], local[:, 2]), 100.0)
    uv = np.random.default_rng(0).random((100, 2)) * 1000 - 500
    assert np.abs(shifted.lift(uv) - np.asarray(UTM) - sheet.lift(uv)).max() < 1e-6
