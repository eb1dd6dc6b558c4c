"""TetGen on small PLCs: compartments, markers, isolation of crashes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError
from foldmesh.geometry.quality import tet_volumes
from foldmesh.volume import assign_materials, locate_points, tetrahedralize
from foldmesh.model import UnitSpec


def _split_cube():
    """A unit cube split at z = 0.3 by an internal facet (marker 3); walls 1, top/bottom 2."""
    pts = np.array([[x, y, z] for z in (0.0, 0.3, 1.0) for y in (0, 1) for x in (0, 1)], float)
    idx = lambda x, y, k: 4 * k + 2 * y + x  # noqa: E731
    tris, marks = [], []
    for k, marker in ((0, 2), (1, 3), (2, 2)):
        tris += [[idx(0, 0, k), idx(1, 0, k), idx(1, 1, k)], [idx(0, 0, k), idx(1, 1, k), idx(0, 1, k)]]
        marks += [marker, marker]
    for k in (0, 1):
        for a, b in (((0, 0), (1, 0)), ((1, 0), (1, 1)), ((1, 1), (0, 1)), ((0, 1), (0, 0))):
            p, q, r, s = idx(*a, k), idx(*b, k), idx(*b, k + 1), idx(*a, k + 1)
            tris += [[p, q, r], [p, r, s]]
            marks += [1, 1]
    return PLC(pts, np.array(tris), np.array(marks))


@pytest.mark.parametrize("isolate", [True, False])
def test_split_cube_gives_two_compartments_with_exact_volumes(isolate):
    out = tetrahedralize(_split_cube(), max_volume=0.01, isolate=isolate)
    vols = tet_volumes(out.points, out.tets)
    assert vols.min() > 0 and vols.sum() == pytest.approx(1.0, rel=1e-12)
    comps = np.round(out.attributes).astype(int)
    per = sorted(vols[comps == c].sum() for c in np.unique(comps))
    assert per == pytest.approx([0.3, 0.7], rel=1e-12)
    marked = out.face_markers > 0
    faces, markers, face_tets = out.faces[marked], out.face_markers[marked], out.face_tets[marked]
    # Surfaces preserved: the input triangles come back unchanged, markers included.
    assert len(faces) == 22 and sorted(np.bincount(markers).tolist())[-3:] == [2, 4, 16]
    internal = markers == 3
    assert np.all(face_tets[internal] >= 0)
    assert np.all(comps[face_tets[internal, 0]] != comps[face_tets[internal, 1]])


@pytest.fixture(scope="module")
def coarse():
    """The split cube meshed once (in a child process) for the material and location tests."""
    return tetrahedralize(_split_cube(), max_volume=0.05)


def test_materials_from_seeds_and_fresh_ids_for_the_rest(coarse):
    out = coarse
    comps = np.round(out.attributes).astype(int)
    units = [UnitSpec("lower", 7, ((0.5, 0.5, 0.1),))]
    mats, materials, warnings = assign_materials(out.points, out.tets, comps, units,
                                                 neighbours={c: ["walls"] for c in np.unique(comps)})
    vols = tet_volumes(out.points, out.tets)
    assert vols[mats == 7].sum() == pytest.approx(0.3)
    assert vols[mats == 8].sum() == pytest.approx(0.7)
    assert len(warnings) == 1 and "material 8" in warnings[0]
    assert [m["seeded"] for m in materials] == [True, False]


def test_two_units_in_one_compartment_is_an_error(coarse):
    out = coarse
    comps = np.round(out.attributes).astype(int)
    units = [UnitSpec("a", 1, ((0.5, 0.5, 0.5),)), UnitSpec("b", 2, ((0.2, 0.2, 0.9),))]
    with pytest.raises(Exception, match="'a' and 'b' have seeds in the same compartment"):
        assign_materials(out.points, out.tets, comps, units, neighbours={})


def test_seed_outside_is_an_error(coarse):
    out = coarse
    comps = np.round(out.attributes).astype(int)
    with pytest.raises(Exception, match="outside the meshed domain"):
        assign_materials(out.points, out.tets, comps, [UnitSpec("a", 1, ((2.0, 0.5, 0.5),))], neighbours={})


def test_locate_points_finds_the_containing_tet(coarse):
    out = coarse
    rng = np.random.default_rng(0)
    queries = rng.random((20, 3))
    found = locate_points(out.points, out.tets, queries)
    assert np.all(found >= 0)
    p = out.points[out.tets[found]]
    # The query lies in the convex hull of its tet's corners: barycentric coordinates >= 0.
    m = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]], axis=2)
    lam = np.linalg.solve(m, (queries - p[:, 0])[..., None])[..., 0]
    assert np.all(lam >= -1e-9) and np.all(lam.sum(axis=1) <= 1 + 1e-9)
    assert locate_points(out.points, out.tets, np.array([[3.0, 3.0, 3.0]]))[0] == -1


def test_a_crash_in_tetgen_becomes_a_meshing_error():
    a, b = trimesh.creation.box(extents=(1, 1, 1)), trimesh.creation.box(extents=(1, 1, 1))
    b.apply_translation((0.5, 0.3, 0.2))
    plc = PLC(np.vstack([a.vertices, b.vertices]), np.vstack([a.faces, b.faces + 8]), np.repeat([1, 2], 12))
    with pytest.raises(MeshingError, match="TetGen"):
        tetrahedralize(plc)
