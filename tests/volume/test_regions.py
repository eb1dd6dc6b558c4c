"""Compartments and materials: seeds give materials, unseeded compartments fresh ids, point location in tets."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from helpers import UTM, cube_tets, tet_signed_volumes
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.errors import ModelError
from foldmesh.model import UnitSpec
from foldmesh.volume import assign_materials, bounding_surfaces, find_regions, locate_points

LEVELS = [0.0, 0.3, 0.5, 0.75, 1.0]  # grid planes; z = 0.3 and z = 0.75 separate three compartments


@pytest.fixture(scope="module")
def layered():
    """A unit cube meshed by Kuhn tets, compartments 0 | 1 | 2 below 0.3, between, above 0.75."""
    points, tets = cube_tets((3, 3, 4), z_levels=LEVELS)
    z = points[tets].mean(axis=1)[:, 2]
    compartments = np.digitize(z, [0.3, 0.75])
    return points, tets, compartments


def _volumes(points, tets, ids):
    vols = tet_signed_volumes(points, tets)
    return {int(m): float(vols[ids == m].sum()) for m in np.unique(ids)}


def test_seeds_give_their_units_materials_with_exact_volumes(layered):
    points, tets, comps = layered
    units = [UnitSpec("lower", 4, ((0.5, 0.5, 0.1),)), UnitSpec("middle", 9, ((0.2, 0.7, 0.6),)),
             UnitSpec("upper", 1, ((0.9, 0.9, 0.9),))]
    ids, materials, warnings = assign_materials(points, tets, comps, units, neighbours={})
    assert ids.shape == (len(tets),) and warnings == []
    assert _volumes(points, tets, ids) == pytest.approx({4: 0.3, 9: 0.45, 1: 0.25}, rel=1e-12)
    assert materials == [
        {"material_id": 1, "name": "upper", "compartments": [2], "seeded": True},
        {"material_id": 4, "name": "lower", "compartments": [0], "seeded": True},
        {"material_id": 9, "name": "middle", "compartments": [1], "seeded": True},
    ]


def test_an_unseeded_compartment_gets_a_fresh_id_named_after_its_neighbours_and_a_warning(layered, caplog):
    points, tets, comps = layered
    units = [UnitSpec("lower", 4, ((0.5, 0.5, 0.1),)), UnitSpec("upper", 6, ((0.5, 0.5, 0.9),))]
    with caplog.at_level(logging.WARNING, logger="foldmesh"):
        ids, materials, warnings = assign_materials(points, tets, comps, units,
                                                    neighbours={1: ["H1", "H2", "domain_xmin"]})
    assert _volumes(points, tets, ids) == pytest.approx({4: 0.3, 6: 0.25, 7: 0.45}, rel=1e-12)
    fresh = materials[-1]
    # The name is a plain identifier (an Exodus block / Gmsh physical name); the neighbours are its description.
    assert fresh == {"material_id": 7, "name": "unit_7", "description": "bounded by H1, H2, domain_xmin",
                     "compartments": [1], "seeded": False}
    assert warnings == ["compartment 1 is reached by no unit seed; it gets material 7 "
                        "(unit_7, bounded by H1, H2, domain_xmin)"]
    assert warnings[0] in caplog.text  # logged, not printed


def test_an_automatic_name_never_takes_a_units_name(layered):
    points, tets, comps = layered
    units = [UnitSpec("lower", 4, ((0.5, 0.5, 0.1),)), UnitSpec("unit_7", 6, ((0.5, 0.5, 0.9),))]
    _, materials, _ = assign_materials(points, tets, comps, units, neighbours={})
    assert [m["name"] for m in materials] == ["lower", "unit_7", "unit_7_unseeded"]
    assert materials[-1]["description"] == "bounded by nothing marked"


def test_without_units_every_compartment_gets_its_own_id_and_no_warning(layered):
    points, tets, comps = layered
    ids, materials, warnings = assign_materials(points, tets, comps, [], neighbours={})
    assert np.array_equal(ids, comps)  # fresh ids count from 0 in compartment order
    assert [m["seeded"] for m in materials] == [False] * 3 and warnings == []


def test_one_unit_with_seeds_in_two_compartments_spans_both(layered):
    points, tets, comps = layered
    units = [UnitSpec("sand", 2, ((0.5, 0.5, 0.1), (0.5, 0.5, 0.9))), UnitSpec("clay", 3, ((0.5, 0.5, 0.6),))]
    ids, materials, _ = assign_materials(points, tets, comps, units, neighbours={})
    assert materials[0] == {"material_id": 2, "name": "sand", "compartments": [0, 2], "seeded": True}
    assert _volumes(points, tets, ids) == pytest.approx({2: 0.55, 3: 0.45}, rel=1e-12)


def test_two_units_seeded_in_one_compartment_is_an_error_naming_both(layered):
    points, tets, comps = layered
    units = [UnitSpec("a", 1, ((0.5, 0.5, 0.4),)), UnitSpec("b", 2, ((0.1, 0.9, 0.7),))]
    with pytest.raises(ModelError, match=r"units 'a' and 'b' have seeds in the same compartment.*0\.1, 0\.9, 0\.7"):
        assign_materials(points, tets, comps, units, neighbours={})


def test_a_seed_outside_the_mesh_is_an_error_naming_unit_and_seed(layered):
    points, tets, comps = layered
    with pytest.raises(ModelError, match=r"unit 'deep': seed \[0\.5, 0\.5, -2\.0\] lies outside"):
        assign_materials(points, tets, comps, [UnitSpec("deep", 1, ((0.5, 0.5, -2.0),))], neighbours={})


def test_a_unit_without_seeds_gets_no_material(layered, caplog):
    points, tets, comps = layered
    units = [UnitSpec("named", 5, ((0.5, 0.5, 0.5),)), UnitSpec("nowhere", 8)]
    with caplog.at_level(logging.WARNING, logger="foldmesh"):
        ids, materials, _ = assign_materials(points, tets, comps, units, neighbours={})
    assert 8 not in {m["material_id"] for m in materials} and not np.any(ids == 8)
    assert "'nowhere'" in caplog.text
    assert sorted(m["material_id"] for m in materials) == [5, 9, 10]  # fresh ids follow the largest declared one


def _barycentric(points, tets, found, queries):
    p = points[tets[found]]
    m = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]], axis=2)
    lam = np.linalg.solve(m, (queries - p[:, 0])[..., None])[..., 0]
    return np.column_stack([1 - lam.sum(axis=1), lam])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_located_tets_contain_their_points(seed):
    points, tets = cube_tets((3, 2, 2), lower=(-1.0, 0.0, 10.0), upper=(2.0, 1.0, 12.0))
    queries = np.random.default_rng(seed).random((30, 3)) * [3.0, 1.0, 2.0] + [-1.0, 0.0, 10.0]
    found = locate_points(points, tets, queries)
    assert np.all(found >= 0)
    assert _barycentric(points, tets, found, queries).min() >= -1e-12


def test_points_on_faces_edges_and_vertices_are_found_and_outside_points_are_not():
    points, tets = cube_tets((2, 2, 2))
    on_mesh = np.vstack([points, [[0.5, 0.25, 0.25], [0.25, 0.25, 0.25], [1.0, 0.5, 0.5]]])
    found = locate_points(points, tets, on_mesh)
    assert np.all(found >= 0)
    assert _barycentric(points, tets, found, on_mesh).min() >= -1e-12
    outside = np.array([[1.5, 0.5, 0.5], [0.5, 0.5, -1e-6], [-1.0, -1.0, -1.0]])
    assert locate_points(points, tets, outside).tolist() == [-1, -1, -1]


def test_location_is_the_same_in_utm_coordinates():
    points, tets = cube_tets((3, 3, 3), upper=(3000.0, 2000.0, 1000.0))
    queries = np.random.default_rng(0).random((50, 3)) * [3000.0, 2000.0, 1000.0]
    here = locate_points(points, tets, queries)
    there = locate_points(points + np.asarray(UTM), tets, queries + np.asarray(UTM))
    assert np.array_equal(here, there) and np.all(here >= 0)


def test_flat_tets_are_skipped():
    points, tets = cube_tets((1, 1, 1))
    flat = np.vstack([tets, [[0, 1, 2, 3]]])  # four corners of the bottom face: zero volume
    found = locate_points(points, flat, np.array([[0.5, 0.5, 0.0], [0.2, 0.3, 0.4]]))
    assert np.all((found >= 0) & (found < len(tets)))


def _faces_on_plane(points, tets, z):
    """Tet faces (k, 3) lying on the plane z = const, with the tets on both sides (k, 2) (-1: none)."""
    faces = np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]])
    owner = np.tile(np.arange(len(tets)), 4)
    on = np.all(points[faces, 2] == z, axis=1)
    keys, inverse = np.unique(np.sort(faces[on], axis=1), axis=0, return_inverse=True)
    face_tets = np.full((len(keys), 2), -1)
    for k, t in zip(inverse.ravel(), owner[on]):
        face_tets[k, 0 if face_tets[k, 0] < 0 else 1] = t
    return keys, face_tets


def _volume_mesh(layered):
    from foldmesh.volume.volume_mesh import VolumeMesh

    points, tets, comps = layered
    # Markers: 1 the horizon at 0.3, 2 the one at 0.75, 3 the bottom wall; the top wall's faces carry 0 (no facet).
    planes = [_faces_on_plane(points, tets, z) for z in (0.3, 0.75, 0.0, 1.0)]
    faces = np.vstack([f for f, _ in planes])
    face_tets = np.vstack([t for _, t in planes])
    markers = np.concatenate([np.full(len(f), m) for (f, _), m in zip(planes, (1, 2, 3, 0))])
    return VolumeMesh(points, tets, comps.astype(float) + 10.0, faces, markers, face_tets)


def test_bounding_surfaces_names_the_marked_faces_around_each_compartment(layered):
    points, tets, comps = layered
    mesh = _volume_mesh(layered)
    marked = mesh.face_markers > 0
    names = {1: "H1", 2: "H2", 3: "domain_zmin"}
    found = bounding_surfaces(comps, mesh.face_markers[marked], mesh.face_tets[marked], names)
    assert found == {0: ["H1", "domain_zmin"], 1: ["H1", "H2"], 2: ["H2"]}
    # Both sides of an interface see it; an unnamed marker is named by its number.
    assert bounding_surfaces(comps, mesh.face_markers[marked], mesh.face_tets[marked], {}) == {
        0: ["1", "3"], 1: ["1", "2"], 2: ["2"]}


def test_find_regions_assigns_materials_and_keeps_only_marked_faces(layered):
    mesh = _volume_mesh(layered)
    units = [UnitSpec("lower", 3, ((0.5, 0.5, 0.1),)), UnitSpec("upper", 5, ((0.5, 0.5, 0.9),))]
    regions = find_regions(mesh, units, {1: "H1", 2: "H2", 3: "domain_zmin"})
    assert np.array_equal(regions.compartments, layered[2] + 10)
    assert np.all(regions.facet_markers > 0) and len(regions.faces) == np.count_nonzero(mesh.face_markers)
    assert np.array_equal(regions.face_tets, mesh.face_tets[mesh.face_markers > 0])
    assert _volumes(mesh.points, mesh.tets, regions.material_ids) == pytest.approx({3: 0.3, 5: 0.25, 6: 0.45})
    assert regions.materials[-1]["name"] == "unit_6"
    assert regions.materials[-1]["description"] == "bounded by H1, H2"
    assert regions.warnings == ["compartment 11 is reached by no unit seed; it gets material 6 "
                                "(unit_6, bounded by H1, H2)"]
