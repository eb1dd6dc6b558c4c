"""Mapped sheets: exact parameter coordinates on the working mesh, and triangulated folds that never join limbs."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import distance_to_triangles

from foldmesh import boundary, surface
from foldmesh.datasets.folds import isoclinal_fold, recumbent_fold, upright_fold
from foldmesh.surface.routing import folded_sheet
from foldmesh.geometry.proximity import closest_points

SPACING = 40.0
LENGTH = 80.0


def _sheet(fold, *, noise=0.0, seed=0):
    points = fold.sample(int(fold.area / SPACING**2), noise=noise, seed=seed)
    return folded_sheet(points, name=fold.name, length=LENGTH)


@pytest.fixture(scope="module")
def recumbent():
    fold = recumbent_fold(limb=900.0, hinge=600.0, y_range=(0.0, 900.0))
    return fold, _sheet(fold, noise=2.0)


def test_points_on_the_working_mesh_map_to_their_exact_parameter_coordinates(recumbent):
    _, sheet = recumbent
    vertices, triangles = sheet.working_mesh(None, 0.5 * LENGTH)
    grid_uv = sheet._cache["last"][0]
    rng = np.random.default_rng(0)
    pick = rng.integers(0, len(triangles), 2000)
    bary = rng.dirichlet([1, 1, 1], len(pick))
    bary[:200, 2] = 0.0  # on edges ...
    bary[:200] /= bary[:200].sum(axis=1, keepdims=True)
    bary[200:300] = [1.0, 0.0, 0.0]  # ... and at vertices
    points = np.einsum("nk,nkd->nd", bary, vertices[triangles[pick]])
    expected = np.einsum("nk,nkd->nd", bary, grid_uv[triangles[pick]])
    extent = float(np.ptp(grid_uv, axis=0).max())
    assert np.abs(sheet.to_uv(points) - expected).max() < 1e-9 * extent
    # Vertices lift back onto themselves.
    assert np.abs(sheet.lift(sheet.to_uv(vertices)) - vertices).max() < 1e-6 * extent


def test_closest_points_agree_with_brute_force(recumbent):
    _, sheet = recumbent
    vertices, triangles = sheet.working_mesh(None, 0.5 * LENGTH)
    rng = np.random.default_rng(1)
    near = vertices[rng.integers(0, len(vertices), 300)] + rng.normal(0, 15.0, (300, 3))
    tri, bary, dist = closest_points(near, vertices, triangles)
    assert dist == pytest.approx(distance_to_triangles(near, vertices, triangles), abs=1e-6)
    assert np.all(bary >= -1e-12) and np.allclose(bary.sum(axis=1), 1.0)
    foot = np.einsum("nk,nkd->nd", bary, vertices[triangles[tri]])
    assert np.linalg.norm(foot - near, axis=1) == pytest.approx(dist, abs=1e-6)


def test_offset_tells_the_two_sides_of_a_folded_sheet_apart(recumbent):
    fold, sheet = recumbent
    rng = np.random.default_rng(2)
    s = rng.uniform(100, fold.length - 100, 400)
    y = rng.uniform(100, 800, 400)
    on = fold.at(s, y)
    normal = fold.normal_at(s)
    above, below = sheet.offset(on + 10.0 * normal), sheet.offset(on - 10.0 * normal)
    # One consistent side over both limbs and the hinge.
    assert np.all(np.sign(above) == np.sign(above[0])) and np.all(np.sign(below) == -np.sign(above[0]))
    # The sheet interpolates data with 2 m of noise.
    assert np.median(np.abs(above)) == pytest.approx(10.0, abs=1.0)
    assert np.abs(np.abs(above) - 10.0).max() < 8.0


def test_the_outline_contains_the_working_mesh_and_the_region(recumbent):
    _, sheet = recumbent
    outline = sheet.outline(None, LENGTH)
    assert boundary.loop_area(outline) > 0
    assert boundary.points_in_loop(sheet.region, outline).all()
    sheet.working_mesh(None, 0.5 * LENGTH)
    assert boundary.points_in_loop(sheet._cache["last"][0], outline).all()
    assert not sheet.finite and sheet.loops == () and sheet.unfold == "isomap" and sheet.height.method == "tps"


def _triangulate_region(sheet):
    ring, _ = boundary.resample_loop(sheet.region, LENGTH)
    index = np.arange(len(ring))
    uv, triangles = surface.triangulate(ring, np.column_stack([index, np.roll(index, -1)]), length=LENGTH)
    return sheet.lift(uv), triangles, ring


@pytest.mark.parametrize("make, noise", [(upright_fold, 2.0), (recumbent_fold, 3.0),
                                         (lambda: isoclinal_fold(separation=120.0), 0.0)],
                         ids=["upright", "recumbent", "isoclinal-3-spacings"])
def test_a_triangulated_fold_joins_no_limbs_and_keeps_its_area(make, noise):
    fold = make()
    sheet = _sheet(fold, noise=noise, seed=7)
    vertices, triangles, ring = _triangulate_region(sheet)
    intrinsic = fold.intrinsic(vertices)
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    along = np.linalg.norm(intrinsic[edges[:, 0]] - intrinsic[edges[:, 1]], axis=1)
    # Every triangle's vertices lie within one target length of each other along the surface (Triangle's
    # quality bound allows edges a little longer than the area's equilateral side): none spans two limbs.
    assert np.percentile(along, 99) < 1.3 * LENGTH
    assert along.max() < 1.6 * LENGTH
    # The lifted surface lies on the fold (within the noise).
    normal_offset = np.einsum("nd,nd->n", vertices - fold.at(*intrinsic.T), fold.normal_at(intrinsic[:, 0]))
    assert np.percentile(np.abs(normal_offset), 95) < 3 * noise + 2.0
    # Its area matches the analytic area of the region it covers (the loop in the fold's own coordinates).
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    loop = fold.intrinsic(sheet.lift(ring))
    exact = 0.5 * abs(np.dot(loop[:, 0], np.roll(loop[:, 1], -1)) - np.dot(loop[:, 1], np.roll(loop[:, 0], -1)))
    assert area == pytest.approx(exact, rel=0.02)
    # And the region covers the sheet: within two spacings of its full analytic area.
    perimeter = 2 * (fold.length + np.ptp(fold.y_range))
    assert exact == pytest.approx(fold.area, abs=2 * SPACING * perimeter)
