"""The stratigraphic column on fitted horizons: the inferred order, and the columns the data refuse."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.datatypes import PointCloud
from foldmesh.errors import ModelError
from foldmesh.model import Box, MeshOptions, Model, Stratigraphy, SurfaceSpec
from foldmesh.surface import fit_surface, resolve_column
from foldmesh.tol import Tolerance

BOX = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))


def _cloud(f, n=300, seed=0, keep=None):
    xy = np.random.default_rng(seed).random((4 * n, 2)) * [2000.0, 1500.0]
    xy = xy[keep(xy)][:n] if keep is not None else xy[:n]
    return np.column_stack([xy, f(xy)])


def _column(clouds: dict, column: Stratigraphy = Stratigraphy()):
    model = Model("m", tuple(SurfaceSpec(name, data=PointCloud(p)) for name, p in clouds.items()), domain=BOX,
                  mesh=MeshOptions(refine_length=200.0), stratigraphy=column)
    tol = Tolerance(scale=BOX.diagonal)
    data = [s.data for s in model.surfaces]
    fitted = [fit_surface(s, d, model=model, box=BOX, origin=np.zeros(3), tol=tol) for s, d in zip(model.surfaces, data)]
    return resolve_column(model, fitted, data, {}, BOX, origin=np.array([5e5, 7e6, 0.0]), tol=tol)


def _flat(z):
    return lambda xy: np.full(len(xy), z) + 5.0 * np.sin(xy[:, 0] / 300.0)


def test_the_order_is_inferred_from_the_data_youngest_first():
    column = _column({"middle": _cloud(_flat(-500.0), seed=1), "deep": _cloud(_flat(-800.0), seed=2),
                      "shallow": _cloud(_flat(-200.0), seed=3)})
    assert column.order == ("shallow", "middle", "deep") and column.inferred
    assert column.changes == () and column.sides == {}


def test_a_column_the_data_contradict_is_one_error_naming_both():
    clouds = {"shallow": _cloud(_flat(-200.0), seed=3), "deep": _cloud(_flat(-800.0), seed=2)}
    with pytest.raises(ModelError, match=r"puts 'deep' above 'shallow', but the data of 'deep' lie below "
                                         r"'shallow' over 100 % .*swap them"):
        _column(clouds, Stratigraphy(order=("deep", "shallow")))


def test_horizons_whose_data_cross_cannot_be_resolved_and_the_error_names_both_and_the_place():
    clouds = {"east_up": _cloud(lambda xy: -500.0 + 0.2 * (xy[:, 0] - 1000.0), seed=1),
              "west_up": _cloud(lambda xy: -500.0 - 0.2 * (xy[:, 0] - 1000.0), seed=2)}
    with pytest.raises(ModelError, match=r"horizons '(east|west)_up' and '(east|west)_up' cross inside the domain "
                                         r"near \[\d.*the data of both constrain the crossing") as caught:
        _column(clouds)
    x = float(str(caught.value).split("near [")[1].split(",")[0])
    # In user coordinates, the centre of the half (x < 1000 or x > 1000) where the younger lies below the older.
    assert 5e5 < x < 5e5 + 2000.0 and abs(x - 5e5 - 1000.0) > 250.0


def test_data_of_an_older_horizon_above_the_erosional_one_are_refused():
    clouds = {"E": _cloud(_flat(-400.0), seed=1), "A": _cloud(lambda xy: -500.0 + 0.2 * (xy[:, 0] - 1000.0), seed=2)}
    with pytest.raises(ModelError, match=r"horizons 'A' and 'E': \d+ data points of 'A' lie above the erosional "
                                         r"horizon 'E'"):
        _column(clouds, Stratigraphy(relations={"E": "erode"}))


def test_erosion_cuts_the_older_horizon_where_it_lies_above():
    keep = lambda xy: -500.0 + 0.2 * (xy[:, 0] - 1000.0) < _flat(-400.0)(xy)  # noqa: E731  (data below E only)
    clouds = {"E": _cloud(_flat(-400.0), seed=1),
              "A": _cloud(lambda xy: -500.0 + 0.2 * (xy[:, 0] - 1000.0), seed=2, keep=keep)}
    column = _column(clouds, Stratigraphy(relations={"E": "erode"}))
    assert column.sides == {1: [(0, -1.0)]} or column.sides == {1: [(0, 1.0)]}
    (change,) = column.changes
    assert (change["horizon"], change["against"], change["relation"]) == ("A", "E", "erode")
    # A lies above E for x > 1500: a quarter of the domain's plan.
    assert change["percent"] == pytest.approx(25.0, abs=2.0)
    assert change["extent"][0][0] == pytest.approx(5e5 + 1500.0, abs=100.0)


def test_the_smooth_positive_part_is_c1_and_never_below_the_positive_part():
    from foldmesh.surface.thickness import smooth_positive

    x = np.linspace(-3.0, 3.0, 6001)
    y = smooth_positive(x, 1.0)
    assert np.all(y >= np.maximum(x, 0.0)) and np.all(y[x <= -1.0] == 0.0) and np.all(y[x >= 1.0] == x[x >= 1.0])
    slope = np.diff(y) / np.diff(x)
    assert np.abs(np.diff(slope)).max() < 2e-3  # no jump in the slope


def test_min_thickness_moves_only_where_the_data_do_not_constrain_the_horizon():
    # Y's data stop at x = 1000; its extension dips into O beyond. With min_thickness it is moved, not cut.
    keep = lambda xy: xy[:, 0] < 1000.0  # noqa: E731
    clouds = {"Y": _cloud(lambda xy: -400.0 - 0.1 * xy[:, 0], seed=1, keep=keep),
              "O": _cloud(_flat(-520.0), seed=2)}
    column = _column(clouds, Stratigraphy(order=("Y", "O"), min_thickness=20.0))
    (change,) = column.changes
    assert change["horizon"] == "Y" and "moved up" in change["action"] and "ends against" not in change["action"]
    moved, original = column.fitted[0].sheet, _column(clouds, Stratigraphy(order=("Y", "O"))).fitted[0].sheet
    data = clouds["Y"]
    assert np.abs(moved.offset(data)).max() < 1e-6 * BOX.diagonal  # data stay on the surface
    far = np.array([[1900.0, y, 0.0] for y in np.linspace(100.0, 1400.0, 14)])
    far[:, 2] = moved.lift(moved.to_uv(far))[:, 2]
    o = column.fitted[1].sheet
    assert np.all(far[:, 2] - o.lift(o.to_uv(far))[:, 2] > 20.0 * 0.95)
    assert column.sides == {}  # no contact left: nothing ends against anything
    assert original is not moved
