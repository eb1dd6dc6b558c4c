"""mesh_volume with TetGen on a small PLC: a box split by a plane, its facets triangulated on a 150 m grid."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import cube_tets, tet_face_keys, tet_signed_volumes

from foldmesh.datatypes import PLC
from foldmesh.geometry.sizing import max_tet_volume
from foldmesh.model import MeshOptions
from foldmesh.plc.checks import triangle_areas
from foldmesh.tol import Tolerance
from foldmesh.volume import MESHER_NAMES, mesh_volume

LOWER, UPPER, SPLIT = np.array([0.0, 0.0, -600.0]), np.array([900.0, 600.0, 0.0]), -300.0
TOL = Tolerance(scale=float(np.linalg.norm(UPPER - LOWER)))
PLANE = 1  # the split plane's marker; the walls are 2..7 (xmin, xmax, ymin, ymax, zmin, zmax)


def split_box():
    """The box's hull and the plane z = SPLIT as a PLC: the faces of a Kuhn tet grid of 150 m cells on them."""
    points, tets = cube_tets((6, 4, 4), LOWER, UPPER, z_levels=np.linspace(LOWER[2], UPPER[2], 5))
    faces, counts = np.unique(tet_face_keys(tets), axis=0, return_counts=True)
    on_plane = np.all(points[faces][:, :, 2] == SPLIT, axis=1)
    hull, plane = faces[counts == 1], faces[(counts == 2) & on_plane]
    markers = np.zeros(len(hull), dtype=np.int64)
    corners = points[hull]
    for k in range(6):
        axis, side = divmod(k, 2)
        wall = UPPER[axis] if side else LOWER[axis]
        markers[(markers == 0) & np.all(corners[:, :, axis] == wall, axis=1)] = 2 + k
    used = np.unique(np.vstack([hull, plane]))
    index = np.full(len(points), -1)
    index[used] = np.arange(len(used))
    return PLC(points[used], index[np.vstack([hull, plane])], np.concatenate([markers, np.full(len(plane), PLANE)]))


@pytest.fixture(scope="module")
def plc():
    return split_box()


@pytest.fixture(scope="module")
def meshed(plc):
    return mesh_volume(plc, MeshOptions(refine_length=150.0), isolate=False, tol=TOL)


def test_the_plc_is_what_it_should_be(plc):
    assert np.bincount(plc.markers).tolist() == [0, 48, 32, 32, 48, 48, 48, 48]
    assert triangle_areas(plc.vertices, plc.triangles[plc.markers == PLANE]).sum() == pytest.approx(900 * 600)


def test_tets_are_positive_and_fill_the_box_in_two_compartments(meshed):
    volumes = tet_signed_volumes(meshed.points, meshed.tets)
    assert volumes.min() > 0
    assert volumes.sum() == pytest.approx(900 * 600 * 600, rel=1e-12)
    compartments = np.round(meshed.attributes).astype(int)
    per = sorted(volumes[compartments == c].sum() for c in np.unique(compartments))
    assert per == pytest.approx([900 * 600 * 300] * 2, rel=1e-12)


def test_the_input_vertices_come_first_at_their_exact_coordinates(meshed, plc):
    assert np.array_equal(meshed.points[:len(plc.vertices)], plc.vertices)


def test_with_preserved_surfaces_the_marked_faces_are_the_input_triangles(meshed, plc):
    for marker in range(1, 8):
        given = {tuple(sorted(map(tuple, plc.vertices[t].tolist()))) for t in plc.triangles[plc.markers == marker]}
        faces = meshed.faces[meshed.face_markers == marker]
        found = {tuple(sorted(map(tuple, meshed.points[f].tolist()))) for f in faces}
        assert found == given, marker
    # The plane's faces have a tet on each side, in different compartments; the walls' only one.
    compartments = np.round(meshed.attributes).astype(int)
    inner = meshed.face_tets[meshed.face_markers == PLANE]
    assert np.all(inner >= 0) and np.all(compartments[inner[:, 0]] != compartments[inner[:, 1]])
    walls = meshed.face_tets[meshed.face_markers > PLANE]
    assert np.all((walls >= 0).sum(axis=1) == 1)


def test_without_preserved_surfaces_facets_may_be_split_but_keep_their_area(plc):
    out = mesh_volume(plc, MeshOptions(refine_length=100.0, preserve_surfaces=False), isolate=False, tol=TOL)
    assert np.count_nonzero(out.face_markers > 0) > len(plc.triangles)  # Steiner points on the facets
    for marker in range(1, 8):
        area = triangle_areas(out.points, out.faces[out.face_markers == marker]).sum()
        assert area == pytest.approx(triangle_areas(plc.vertices, plc.triangles[plc.markers == marker]).sum(),
                                     rel=1e-12)


@pytest.mark.parametrize("preserve", [True, False])
def test_a_smaller_volume_bound_gives_more_and_smaller_tets(plc, preserve):
    sizes = []
    for bound in (2e6, 5e5, 2e5):
        out = mesh_volume(plc, MeshOptions(refine_length=150.0, max_volume=bound, preserve_surfaces=preserve),
                          isolate=False, tol=TOL)
        volumes = tet_signed_volumes(out.points, out.tets)
        sizes.append((len(out.tets), float(np.median(volumes))))
        assert np.median(volumes) <= bound  # most tets obey the bound (see the xfail below for the largest)
    counts, medians = zip(*sizes)
    assert counts[0] < counts[1] < counts[2] and medians[0] > medians[1] > medians[2]


def test_the_default_bound_is_the_regular_tet_of_the_refine_length(plc):
    default = mesh_volume(plc, MeshOptions(refine_length=150.0), isolate=False, tol=TOL)
    explicit = mesh_volume(plc, MeshOptions(refine_length=150.0, max_volume=max_tet_volume(150.0)), isolate=False,
                           tol=TOL)
    assert np.array_equal(default.tets, explicit.tets) and np.array_equal(default.points, explicit.points)


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "MeshOptions.max_volume is documented as the largest tetrahedron volume, but TetGen's -a bound is not met: on "
    "this PLC the largest tet is 1.55x the default bound (regular tet of refine_length 150; 176 of 1066 tets above "
    "it) with preserve_surfaces (-Y, the default), 2.9x for max_volume = 2e5, and 1.42x without -Y; the five demos' "
    "meshes exceed their default bound by 1.36-1.61x. No check after meshing reports it."))
@pytest.mark.parametrize("options", [MeshOptions(refine_length=150.0), MeshOptions(refine_length=150.0, max_volume=2e5),
                                     MeshOptions(refine_length=150.0, preserve_surfaces=False)],
                         ids=["default", "max_volume", "no_preserve"])
def test_max_volume_bounds_every_tet(plc, options):
    out = mesh_volume(plc, options, isolate=False, tol=TOL)
    bound = options.max_volume or max_tet_volume(options.refine_length)
    assert tet_signed_volumes(out.points, out.tets).max() <= bound * (1 + 1e-9)


def test_mesher_names():
    assert MESHER_NAMES == {"tetgen": "TetGen", "tetwild": "TetWild"}
