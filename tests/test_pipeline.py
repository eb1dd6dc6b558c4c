"""End-to-end facts of meshed models: volumes, areas, markers, materials, scale independence."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import tet_face_keys

from foldmesh.geometry.quality import tet_volumes

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline


def test_every_tet_has_positive_volume_and_the_box_is_filled(demo):
    model, truth, result = demo
    vols = tet_volumes(result.points, result.tets)
    assert vols.min() > 0
    assert vols.sum() == pytest.approx(model.domain.volume, rel=1e-9)


def test_unit_volumes_match_the_analytic_horizons(demo):
    _, truth, result = demo
    volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
    assert set(volumes) == set(truth.unit_volumes)
    for name, exact in truth.unit_volumes.items():
        assert volumes[name] == pytest.approx(exact, rel=5e-3), name


def test_every_unit_spans_both_sides_of_the_fault(demo):
    _, _, result = demo
    assert result.summary["counts"]["compartments"] == 8
    for material in result.summary["materials"]:
        assert len(material["compartments"]) == 2, material


def test_every_tet_has_a_declared_material(demo):
    model, _, result = demo
    declared = {u.material_id for u in model.units}
    assert set(np.unique(result.material_ids).tolist()) == declared
    assert result.summary["warnings"] == []


def test_every_surface_is_recovered_from_its_markers_with_its_area(demo):
    _, truth, result = demo
    by_name = {s["name"]: s for s in result.summary["surfaces"]}
    assert set(by_name) == set(truth.surface_areas)
    for name, exact in truth.surface_areas.items():
        marker = by_name[name]["marker"]
        faces = result.faces[result.facet_markers == marker]
        a, b, c = (result.points[faces[:, k]] for k in range(3))
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
        tolerance = 1e-9 if name.startswith("domain_") else 1e-2
        assert area == pytest.approx(exact, rel=tolerance), name


def test_every_marked_triangle_is_a_face_of_its_tets(demo):
    _, _, result = demo
    keys = {tuple(k) for k in tet_face_keys(result.tets).tolist()}
    faces = np.sort(result.faces, axis=1)
    assert all(tuple(f) in keys for f in faces.tolist())
    for side in (0, 1):
        has = result.face_tets[:, side] >= 0
        tets = np.sort(result.tets[result.face_tets[has, side]], axis=1)
        contained = [set(f) <= set(t) for f, t in zip(faces[has].tolist(), tets.tolist())]
        assert all(contained)


def test_interfaces_have_tets_on_both_sides_and_walls_on_one(demo):
    _, _, result = demo
    names = result.surface_names
    both = np.all(result.face_tets >= 0, axis=1)
    for marker, name in names.items():
        sel = result.facet_markers == marker
        if name.startswith("domain_"):
            assert not both[sel].any(), name
        else:
            assert both[sel].all(), name
            # The two sides of a horizon belong to different units.
            mats = result.material_ids[result.face_tets[sel]]
            if name.startswith("H"):
                assert np.all(mats[:, 0] != mats[:, 1]), name


def test_utm_coordinates_give_the_same_mesh(demo, demo_utm):
    _, _, result = demo
    _, shifted = demo_utm
    assert shifted.summary["counts"] == result.summary["counts"]
    for a, b in zip(result.summary["materials"], shifted.summary["materials"]):
        assert b["volume"] == pytest.approx(a["volume"], rel=1e-9)
    assert tet_volumes(shifted.points, shifted.tets).min() > 0


def test_single_horizon_volumes(single_horizon):
    model, truth, result = single_horizon
    volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
    for name, exact in truth.unit_volumes.items():
        assert volumes[name] == pytest.approx(exact, rel=5e-3)
    assert result.summary["counts"]["compartments"] == 2


def test_optimised_demo_meets_the_dihedral_and_radius_edge_goals(demo):
    """MMG + the local repair: no tet below 10 degrees, none above radius-edge 2; summary.json says so."""
    from foldmesh.geometry.quality import dihedral_angles, radius_edge_ratio

    _, _, result = demo
    dihedral = dihedral_angles(result.points, result.tets).min(axis=1)
    ratio = radius_edge_ratio(result.points, result.tets)
    assert dihedral.min() >= 10.0 and ratio.max() <= 2.0
    summary = result.summary
    assert summary["optimization"] == {"requested": "mmg", "applied": "mmg"}
    # TetGen's own time survives the optimisation (benchmarks/bench_scale.py compares against it).
    assert 0 < summary["mesher_s"] < summary["timings_s"]["volume"]
    bounds = summary["quality"]["bounds_met"]
    assert bounds["min_dihedral_deg"] == {"bound": 10.0, "worst": pytest.approx(dihedral.min()), "beyond": 0,
                                          "met": True}
    # The radius-edge bound is [mesh] radius_edge_bound, by default max(2, max_radius_edge): met (TetGen's target
    # of 1.2 is not, next to the preserved surfaces, but it is TetGen's switch, not a bound on the final mesh).
    assert summary["model"]["mesh"]["max_radius_edge"] == 1.2 and summary["model"]["mesh"]["radius_edge_bound"] == 2.0
    assert bounds["max_radius_edge"] == {"bound": 2.0, "worst": pytest.approx(ratio.max()), "beyond": 0, "met": True}
    assert bounds["all_met"] is True


def test_utm_coordinates_give_identical_tets(demo, demo_utm):
    _, _, result = demo
    _, shifted = demo_utm
    np.testing.assert_array_equal(shifted.tets, result.tets)
    np.testing.assert_array_equal(shifted.faces, result.faces)


@pytest.mark.parametrize("which", ["local", "utm"])
def test_every_node_on_a_wall_lies_exactly_on_its_plane(demo, demo_utm, which):
    """Walls are exactly planar: a simulator finds their nodes by ``x == xmin`` (no 1e-13 m off either side)."""
    model, result = (demo[0], demo[2]) if which == "local" else demo_utm
    lower, upper = np.asarray(model.domain.lower), np.asarray(model.domain.upper)
    near = (np.abs(result.points - lower) < 1e-6 * model.domain.diagonal) | (
        np.abs(result.points - upper) < 1e-6 * model.domain.diagonal)
    exact = (result.points == lower) | (result.points == upper)
    assert near.sum() > 1000 and np.array_equal(near, exact)
    # Every triangle of a domain face has its three nodes on that face's plane.
    for marker, name in result.surface_names.items():
        if name.startswith("domain_"):
            axis, value = "xyz".index(name[-4]), (lower if name.endswith("min") else upper)["xyz".index(name[-4])]
            nodes = result.faces[result.facet_markers == marker]
            assert np.all(result.points[nodes, axis] == value), name
