"""Bad model values and degenerate data: each is one ModelError naming the key (hypothesis over values)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import PointCloud
from foldmesh.errors import ModelError
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec, WellSpec, model_from_dict

BOX = {"box": [0, 0, -1000, 2000, 1500, 0]}
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(allow_nan=True),
                   st.text(max_size=5), st.lists(st.integers(), max_size=4), st.dictionaries(st.text(max_size=3),
                                                                                             st.integers(), max_size=2))


def _document(table, key, value):
    doc = {"model": {"name": "m"}, "domain": dict(BOX), "mesh": {"refine_length": 200.0},
           "unit": [{"name": "u", "material_id": 1, "seed": [1000, 750, -900]}]}
    doc.setdefault(table, {})
    if isinstance(doc[table], list):
        doc[table][0][key] = value
    else:
        doc[table][key] = value
    return doc


@settings(max_examples=150, deadline=None)
@given(st.sampled_from([("mesh", "refine_length"), ("mesh", "min_angle"), ("mesh", "max_radius_edge"),
                        ("mesh", "max_volume"), ("mesh", "max_elements"), ("mesh", "mesher"),
                        ("mesh", "preserve_surfaces"), ("unit", "material_id"), ("unit", "name"),
                        ("unit", "seed"), ("model", "name"), ("domain", "box")]), VALUES)
def test_any_value_is_accepted_or_one_model_error(key, value):
    # Without a surface the model is refused anyway; what matters is that the value never raises anything else.
    try:
        model_from_dict(_document(*key, value))
    except ModelError:
        return


@pytest.mark.parametrize("field, value, match", [
    ("smoothing", -1, "smoothing = -1: must be a finite number >= 0"),
    ("name", "", "name = '': must be a non-empty string"),
    ("name", "   ", "must be a non-empty string"),
    ("refine_length", float("inf"), "must be a positive length"),
])
def test_bad_surface_values(field, value, match):
    cloud = PointCloud(np.random.default_rng(0).random((10, 3)), "h")
    with pytest.raises(ModelError, match=match):
        SurfaceSpec(**{"name": "h", "data": cloud, field: value})


@pytest.mark.parametrize("options, match", [
    ({"max_radius_edge": float("nan")}, "max_radius_edge = nan: must be at least"),
    ({"refine_length": float("inf")}, "refine_length = inf"),
    ({"max_elements": 0}, "max_elements = 0: must be a positive whole number"),
    ({"max_elements": 2.5}, "max_elements = 2.5"),
    ({"max_volume": np.float64(-1.0)}, r"max_volume = -1.0: must be a positive volume"),
])
def test_bad_mesh_options(options, match):
    with pytest.raises(ModelError, match=match):
        MeshOptions(**options)


def test_material_id_beyond_int32_is_refused():
    with pytest.raises(ModelError, match=r"material_id = 2147483648: must be an integer in 0..2147483647"):
        UnitSpec("u", 2**31)


def _cloud(points):
    return PointCloud(np.asarray(points, dtype=float), "h")


@pytest.mark.parametrize("points, match", [
    ([[1.0, 2.0, 3.0]] * 10, "only 1 distinct point"),
    ([[1.0, 2.0, 3.0]] * 5 + [[4.0, 5.0, 6.0]] * 5, "only 2 distinct point"),
    (np.outer(np.linspace(0, 1, 50), [2000.0, 1500.0, 10.0]), "lie on one straight line"),
])
def test_degenerate_data_is_refused(points, match):
    with pytest.raises(ModelError, match=match):
        SurfaceSpec("h", data=_cloud(points))


@pytest.mark.parametrize("where", ["mesh", "surface", "well"])
def test_refine_lengths_longer_than_the_domain_are_refused(where):
    cloud = _cloud(np.random.default_rng(0).random((20, 3)) * [2000, 1500, 10])
    surface = SurfaceSpec("h", data=cloud, refine_length=5000.0 if where == "surface" else None)
    wells = (WellSpec("w", data=[[0, 0, 0], [0, 0, -1]], refine_length=1e9),) if where == "well" else ()
    mesh = MeshOptions(refine_length=1e4 if where == "mesh" else 100.0)
    model = Model("m", (surface,), Box((0, 0, -1000), (2000, 1500, 0)), mesh, wells=wells)  # may be inspected
    with pytest.raises(ModelError, match=r"is longer than the domain box \(its longest side is 2000\)"):
        model.require_domain()  # but not meshed: mesh() starts with this
