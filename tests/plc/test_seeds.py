"""Seeds against the PLC: compartment boundaries from the angular order around edges, before any meshing."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import PLC
from foldmesh.errors import ModelError
from foldmesh.model import UnitSpec
from foldmesh.plc.seeds import check_seeds, seed_sides, side_components
from foldmesh.geometry.proximity import closest_on_triangles
from foldmesh.tol import Tolerance


def _quad(a, b, c, d):
    return [[a, b, c], [a, c, d]]


def split_cube(*, z=0.5, scale=1.0, offset=(0.0, 0.0, 0.0), free_plate=False):
    """A unit cube cut by the plane ``z``: 6 walls in two halves plus the middle plate (22 triangles)."""
    levels = (0.0, z, 1.0)
    grid = np.array([[x, y, h] for h in levels for y in (0.0, 1.0) for x in (0.0, 1.0)])
    v = lambda i, j, k: 4 * k + 2 * j + i  # noqa: E731
    tris = _quad(v(0, 0, 0), v(0, 1, 0), v(1, 1, 0), v(1, 0, 0)) + _quad(v(0, 0, 2), v(1, 0, 2), v(1, 1, 2), v(0, 1, 2))
    markers = [1, 1, 2, 2]
    if not free_plate:
        tris += _quad(v(0, 0, 1), v(1, 0, 1), v(1, 1, 1), v(0, 1, 1))
        markers += [3, 3]
    for k in (0, 1):
        tris += _quad(v(0, 0, k), v(1, 0, k), v(1, 0, k + 1), v(0, 0, k + 1))
        tris += _quad(v(1, 0, k), v(1, 1, k), v(1, 1, k + 1), v(1, 0, k + 1))
        tris += _quad(v(1, 1, k), v(0, 1, k), v(0, 1, k + 1), v(1, 1, k + 1))
        tris += _quad(v(0, 1, k), v(0, 0, k), v(0, 0, k + 1), v(0, 1, k + 1))
        markers += [4] * 8
    return PLC(grid * scale + np.asarray(offset), np.array(tris), np.array(markers))


def _labels_of(plc, seeds):
    labels = side_components(plc.vertices, plc.triangles)
    _, nearest = closest_on_triangles(plc.vertices, plc.triangles, seeds)
    sides = seed_sides(plc.vertices, plc.triangles, seeds, nearest)
    return labels[sides[:, 0], sides[:, 1]]


def test_a_closed_box_has_one_inside_and_one_outside():
    labels = side_components(*(lambda p: (p.vertices, p.triangles))(split_cube(free_plate=True)))
    # Without the middle plate, every inner side is one boundary and every outer side another.
    assert len(np.unique(labels)) == 2


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.05, 0.95), st.floats(0.05, 0.95), st.floats(0.05, 0.95)), min_size=2,
                max_size=6), st.floats(0.2, 0.8), st.sampled_from([1e-3, 1.0, 1e4]))
def test_seeds_share_a_boundary_exactly_when_they_are_on_the_same_side_of_the_plate(points, z, scale):
    points = [p for p in points if abs(p[2] - z) > 0.02]
    if len(points) < 2:
        return
    plc = split_cube(z=z, scale=scale)
    seeds = np.array(points) * scale
    labels = _labels_of(plc, seeds)
    upper = seeds[:, 2] > z * scale
    same_label = labels[:, None] == labels[None, :]
    assert np.array_equal(same_label, upper[:, None] == upper[None, :])


def _units(*seeds):
    return [UnitSpec(f"u{k}", k, (tuple(s),)) for k, s in enumerate(seeds)]


def test_two_units_in_one_compartment_are_refused_in_the_users_frame():
    plc = split_cube()
    with pytest.raises(ModelError, match=r"units 'u0' and 'u1' have seeds in the same compartment \(seeds "
                                         r"\[100.2, 200.2, 300.2\] and \[100.8, 200.7, 300.3\]"):
        check_seeds(plc, _units((0.2, 0.2, 0.2), (0.8, 0.7, 0.3)), {}, tol=Tolerance(scale=1.7),
                    origin=(100.0, 200.0, 300.0))


def test_units_on_both_sides_pass_and_a_seed_on_the_plate_is_refused():
    plc = split_cube()
    check_seeds(plc, _units((0.2, 0.2, 0.2), (0.8, 0.7, 0.8)), {}, tol=Tolerance(scale=1.7), origin=(0, 0, 0))
    with pytest.raises(ModelError, match="lies on the surface 'plate'"):
        check_seeds(plc, _units((0.2, 0.2, 0.2), (0.4, 0.4, 0.5)), {3: "plate"}, tol=Tolerance(scale=1.7),
                    origin=(0, 0, 0))


def test_a_plate_with_free_edges_does_not_separate():
    # A dying fault: sides of a plate that ends inside the box join around its free edges.
    cube = split_cube()
    plate = np.array([[0.3, 0.3, 0.5], [0.7, 0.3, 0.5], [0.7, 0.7, 0.5], [0.3, 0.7, 0.5]])
    box = split_cube(free_plate=True)
    n = len(box.vertices)
    plc = PLC(np.vstack([box.vertices, plate]), np.vstack([box.triangles, [[n, n + 1, n + 2], [n, n + 2, n + 3]]]),
              np.r_[box.markers, 3, 3])
    labels = _labels_of(plc, np.array([[0.5, 0.5, 0.3], [0.5, 0.5, 0.7]]))
    assert labels[0] == labels[1]
    assert len(cube.triangles) == len(plc.triangles)
