"""A recumbent fold that ends inside the box (a fold nappe): its own boundary is a free edge of the PLC."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from foldmesh.boundary import mesh_loops
from foldmesh.datasets.folds import finite_fold_model
from foldmesh.model import Box
from foldmesh.pipeline import mesh
from foldmesh.plc import edge_incidence
from foldmesh.surface.routing import finite_folded_sheet, unfold_cloud
from helpers import UTM

LENGTH = 100.0


def _inset(fold, intrinsic: np.ndarray) -> np.ndarray:
    """Signed distance (m,) of intrinsic points (s, y) inside the sheet's rectangle (negative outside)."""
    s, y = intrinsic[:, 0], intrinsic[:, 1]
    return np.minimum.reduce([s, fold.length - s, y - fold.y_range[0], fold.y_range[1] - y])


@pytest.fixture(scope="module")
def nappe():
    return finite_fold_model(refine_length=LENGTH)


def test_a_finite_mapped_sheet_ends_at_its_region_loop(nappe):
    """The lifted loop is exactly the working mesh's boundary, so lines that leave the sheet end on it."""
    model, truth = nappe
    fit = unfold_cloud(model.surfaces[0].data.points, name="nappe")
    sheet = finite_folded_sheet("nappe", 1, "horizon", LENGTH, fit)
    assert sheet.finite and sheet.extension == 0.0
    vertices, triangles = sheet.working_mesh(None, 0.5 * LENGTH)
    loops = mesh_loops(vertices, triangles)
    assert len(loops) == 1
    (ring,) = sheet.rings(0.5 * LENGTH)
    np.testing.assert_array_equal(np.sort(vertices[loops[0]], axis=0), np.sort(ring, axis=0))
    # Every vertex is inside the data: the sheet is not extended, and it is on the analytic fold.
    intrinsic = truth.fold.intrinsic(vertices)
    assert _inset(truth.fold, intrinsic).min() >= -1.5 * truth.spacing
    exact = truth.fold.at(intrinsic[:, 0], intrinsic[:, 1])
    assert np.linalg.norm(vertices - exact, axis=1).max() <= 1e-3 * LENGTH


def _check_nappe(result, truth, origin=np.zeros(3)):
    fold, spacing = truth.fold, truth.spacing
    entry = result.summary["surfaces"][0]
    assert entry["finite"] and entry["unfold"] == "isomap" and not entry["extension"]["extended"]
    # One unit: the sheet separates nothing.
    assert [m["name"] for m in result.summary["materials"]] == ["Rock"]
    assert result.summary["total_volume"] == pytest.approx(truth.box.volume, rel=1e-9)
    mine = result.facet_markers == 1
    faces, points = result.faces[mine], result.points - origin
    # Two-sided internal facet: a tetrahedron on both sides of every fold triangle.
    assert np.all(result.face_tets[mine] >= 0)
    used = np.unique(faces)
    intrinsic = fold.intrinsic(points[used])
    exact = fold.at(intrinsic[:, 0], intrinsic[:, 1])
    assert np.linalg.norm(points[used] - exact, axis=1).max() <= 1e-3 * LENGTH
    # No triangle joins the limbs: each spans less than two refine lengths of arc (the limbs are ~1000 apart in s).
    s = np.zeros(len(points))
    s[used] = intrinsic[:, 0]
    assert np.ptp(s[faces], axis=1).max() < 2 * LENGTH
    # The loop runs through the outermost points, up to a point spacing inside the true edge.
    perimeter = 2 * (fold.length + fold.y_range[1] - fold.y_range[0])
    assert fold.area - 1.5 * spacing * perimeter <= entry["area"] <= fold.area
    # Its free edge: one loop, within 1.5 point spacings of the true data boundary, and following all of it.
    loops = mesh_loops(points, faces)
    assert len(loops) == 1
    edge = fold.intrinsic(points[loops[0]])
    assert np.abs(_inset(fold, edge)).max() <= 1.5 * spacing
    true_edge = fold.intrinsic(fold.boundary(0.5 * LENGTH))
    from scipy.spatial import cKDTree
    assert cKDTree(edge).query(true_edge)[0].max() <= 1.5 * spacing + 0.5 * LENGTH
    # Free edges of the PLC are exactly that loop's edges; nothing else is open.
    edges, counts, tri_edges = edge_incidence(result.plc.triangles)
    free = np.isin(tri_edges, np.flatnonzero(counts == 1)).any(axis=1)
    assert set(np.unique(result.plc.markers[free]).tolist()) == {1}


@pytest.mark.slow
def test_a_fold_nappe_meshes_as_one_unit_with_the_fold_as_an_internal_facet(nappe):
    model, truth = nappe
    _check_nappe(mesh(model), truth)


@pytest.mark.slow
def test_a_fold_nappe_at_utm_coordinates():
    model, truth = finite_fold_model(refine_length=LENGTH, seed=3)
    shift = np.asarray(UTM)
    spec = model.surfaces[0]
    spec = replace(spec, data=replace(spec.data, points=spec.data.points + shift))
    box = Box(tuple(np.add(model.domain.lower, shift)), tuple(np.add(model.domain.upper, shift)))
    units = tuple(replace(u, seeds=tuple(tuple(np.add(p, shift)) for p in u.seeds)) for u in model.units)
    result = mesh(replace(model, surfaces=(spec,), domain=box, units=units))
    _check_nappe(result, replace(truth, box=box), origin=shift)


@pytest.mark.slow
def test_lines_ending_on_a_nappe_free_edge_share_its_nodes(nappe):
    """A wall-to-wall fault through the nappe: its lines with the sheet end on the sheet's loop, at shared nodes."""
    from foldmesh.datatypes import PointCloud
    from foldmesh.model import SurfaceSpec

    model, truth = nappe
    box = model.domain
    y_fault = 0.5 * (truth.fold.y_range[0] + truth.fold.y_range[1])
    x, z = np.mgrid[-50: box.upper[0] + 50: 40.0, -50: box.upper[2] + 50: 40.0].reshape(2, -1)
    fault = np.column_stack([x, y_fault + 0.2 * (z - 0.5 * box.upper[2]), z])
    spec = SurfaceSpec("F", role="fault", data=PointCloud(fault))
    rock = replace(model.units[0], seeds=((150.0, 150.0, 350.0), (150.0, box.upper[1] - 150.0, 350.0)))
    result = mesh(replace(model, surfaces=model.surfaces + (spec,), units=(rock,)))
    entry = result.summary["surfaces"][0]
    # The fault cuts across the sheet (both limbs and the hinge): one line, both its ends on the sheet's loop.
    assert entry["finite"] and entry["line_ends_on_boundary"] >= 2
    plc = result.plc
    fold = plc.triangles[plc.markers == 1]
    fault_tris = plc.triangles[plc.markers == 2]
    loop = mesh_loops(plc.vertices, fold)
    assert len(loop) == 1
    shared = np.intersect1d(np.unique(fault_tris), loop[0])
    assert len(shared) >= 2  # the line ends are nodes of both the loop and the fault
    # The fault is closed (it reaches the walls and is cut by the sheet along the line only); the sheet's loop is free.
    edges, counts, tri_edges = edge_incidence(plc.triangles)
    free = np.isin(tri_edges, np.flatnonzero(counts == 1)).any(axis=1)
    assert set(np.unique(plc.markers[free]).tolist()) == {1}
    assert result.summary["total_volume"] == pytest.approx(box.volume, rel=1e-9)


@pytest.mark.slow
def test_a_noisy_nappe_from_a_binary_ply_meshes_through_the_cli(tmp_path):
    """The issue's case: a noisy recumbent fold lying inside the box, ~8,000 points in a binary PLY, extend = false."""
    import json

    from foldmesh.cli import main
    from foldmesh.datasets import write_model

    model, truth = finite_fold_model(refine_length=LENGTH, noise=2.0, seed=5)
    toml = write_model(model, tmp_path / "model")
    points = model.surfaces[0].data.points
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(points)}\n"
              "property double x\nproperty double y\nproperty double z\nend_header\n").encode()
    (toml.parent / "data" / "nappe.ply").write_bytes(header + np.ascontiguousarray(points, "<f8").tobytes())
    text = toml.read_text().replace("data/nappe.xyz", "data/nappe.ply")
    assert "extend = false" in text
    toml.write_text(text)
    assert main(["mesh", str(toml), "-o", str(tmp_path / "out"), "-q"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    nappe = summary["surfaces"][0]
    assert nappe["finite"] and nappe["unfold"] == "isomap" and nappe["points"] == len(points)
    assert summary["total_volume"] == pytest.approx(truth.box.volume, rel=1e-9)


@pytest.mark.slow
def test_a_nappe_whose_limbs_pass_a_wall_is_clipped_there_and_free_elsewhere(nappe):
    model, truth = nappe
    box = Box((600.0, model.domain.lower[1], model.domain.lower[2]), model.domain.upper)  # limbs start at x = 300
    rock = replace(model.units[0], seeds=((1500.0, 100.0, 100.0),))
    result = mesh(replace(model, domain=box, units=(rock,)))
    entry = result.summary["surfaces"][0]
    # Its lines with the x-min wall cross both limbs and end on the sheet's loop: four ends.
    assert entry["finite"] and entry["line_ends_on_boundary"] == 4
    plc = result.plc
    edges, counts, tri_edges = edge_incidence(plc.triangles)
    free = edges[counts == 1]
    wall = plc.vertices[:, 0].min()  # the x-min wall, in the PLC's frame
    assert len(free) and np.all(np.abs(plc.vertices[free][..., 0] - wall).max(axis=1) > 1e-9 * box.diagonal)
    assert result.summary["total_volume"] == pytest.approx(box.volume, rel=1e-9)
