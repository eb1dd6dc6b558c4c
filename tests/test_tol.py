"""Scale-relative tolerances: one place, valid scale, absolute values follow the model size."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from foldmesh import tol as tol_module
from foldmesh.errors import InputError
from foldmesh.tol import Tolerance


@pytest.mark.parametrize("scale", [0.0, -1.0, np.nan, np.inf])
def test_a_scale_that_is_not_a_positive_length_is_an_input_error(scale):
    with pytest.raises(InputError, match="Tolerance scale must be a positive finite length"):
        Tolerance(scale=scale)


def test_from_points_uses_the_diagonal_and_survives_a_single_point():
    assert Tolerance.from_points(np.array([[0.0, 0, 0], [3, 4, 0]])).scale == 5.0
    assert Tolerance.from_points(np.ones((4, 3))).scale == 1.0
    with pytest.raises(InputError, match=r"shape \(n, 3\)"):
        Tolerance.from_points(np.zeros((0, 3)))


def test_absolute_distances_scale_with_the_model():
    small, utm = Tolerance(scale=1.0), Tolerance(scale=1e6)
    assert utm.merge_distance == pytest.approx(1e6 * small.merge_distance)
    assert utm.min_area == pytest.approx(1e12 * small.min_area)
    assert utm.quantize(np.array([0.3]))[0] == pytest.approx(0.3, abs=utm.quantum())


def test_the_relative_factors_are_ordered_as_their_reasons_say():
    t = Tolerance(scale=1.0)
    # Lines reach past the walls, the triangulated outline further, the working meshes further still.
    assert 0 < t.line_reach < t.outline_reach < t.working_reach
    # A touch decided by the intersection kernel welds; snapping never moves geometry visibly.
    assert t.intersect < t.merge < t.snap
    # The edge-on test of a projection is a different, coarser threshold than a degenerate PLC triangle.
    assert tol_module.EDGE_ON_AREA > t.area


def test_every_field_is_documented_with_its_reason():
    doc = Tolerance.__doc__
    for f in dataclasses.fields(Tolerance):
        assert f"    {f.name} : float\n" in doc, f.name
