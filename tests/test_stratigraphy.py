"""The stratigraphic column end to end, on generated horizons with analytic unit volumes.

A data hole whose exact splines cross, an angular unconformity and an onlap:
each meshes, its units have the analytic volumes, no unit is present where it
is eroded or pinches out, the data stay on their surfaces, and the model
shifted to UTM coordinates gives the identical mesh.
"""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.datasets import gap_model, onlap_model, unconformity_model
from foldmesh.errors import IntersectionError
from foldmesh.model import Stratigraphy
from foldmesh.pipeline import mesh
from helpers import UTM

pytestmark = pytest.mark.slow

#: Unit volumes must match the analytic ones to this relative error (the issue's bar).
VOLUME_TOL = 5e-3


def _volumes(result) -> dict:
    return {m["name"]: m["volume"] for m in result.summary["materials"]}


@pytest.fixture(scope="module")
def gap():
    model, truth = gap_model()
    return model, truth, mesh(model)


def test_a_data_hole_whose_fits_cross_meshes_by_default_with_the_analytic_volumes(gap):
    model, truth, result = gap
    assert _volumes(result) == pytest.approx(truth.volumes, rel=VOLUME_TOL)
    (change,) = result.summary["stratigraphy"]["changes"]
    assert (change["horizon"], change["against"], change["relation"]) == ("Y", "O", "conformable")
    # The crossing lies in the hole (centre 2000, 2000, radius 500), in user coordinates.
    assert np.hypot(change["where"][0] - 2000.0, change["where"][1] - 2000.0) < 500.0
    assert 0 < change["area"] < np.pi * 500.0**2 and change["percent"] == pytest.approx(
        100 * change["area"] / 16e6, rel=0.05)
    (warning,) = [w for w in result.summary["warnings"] if "would cross" in w]
    assert "'Y' and 'O'" in warning and "m²" in warning and 'on_crossing = "error"' in warning
    assert result.summary["stratigraphy"]["order"] == ["Y", "O"]
    assert result.summary["stratigraphy"]["order_inferred"] is True


def test_the_data_stay_on_their_surfaces_and_the_misfit_is_reported(gap):
    model, truth, result = gap
    for entry in result.summary["surfaces"][:2]:
        misfit = entry["misfit"]
        assert misfit["inside"] == misfit["points"] == 1500
        # Exact splines through the data: the mesh misfit is the piecewise-linear error at the refine length.
        assert misfit["rms"] < 1.0 and misfit["max"] < 6.0
        assert entry["fit_misfit"]["max"] < 1e-6 * model.domain.diagonal
        assert entry["smoothing"] == {"requested": 0.0, "used": 0.0}


def test_the_pinched_out_unit_has_no_tets_where_the_horizons_touch(gap):
    _, truth, result = gap
    middle = [m["material_id"] for m in result.materials if m["name"] == "middle"][0]
    centroids = result.points[result.tets[result.material_ids == middle]].mean(axis=1)
    r = np.hypot(centroids[:, 0] - 2000.0, centroids[:, 1] - 2000.0)
    assert r.min() > 100.0  # the fits meet at r ~ 140 m; the true pinch-out is at r = 300 m


def test_on_crossing_error_keeps_the_refusal():
    model, _ = gap_model(stratigraphy=Stratigraphy(on_crossing="error"))
    with pytest.raises(IntersectionError, match="horizons 'Y' and 'O' cross inside the domain"):
        mesh(model)


def test_the_gap_model_at_utm_coordinates_gives_the_identical_mesh(gap):
    _, _, result = gap
    shifted, _ = gap_model(offset=UTM)
    moved = mesh(shifted)
    np.testing.assert_array_equal(moved.tets, result.tets)
    np.testing.assert_array_equal(moved.material_ids, result.material_ids)
    np.testing.assert_allclose(moved.points - np.asarray(UTM), result.points, atol=1e-6 * shifted.domain.diagonal)
    assert moved.summary["stratigraphy"]["changes"][0]["where"] == pytest.approx(
        np.add(result.summary["stratigraphy"]["changes"][0]["where"], UTM), abs=0.02)


@pytest.fixture(scope="module")
def unconformity():
    model, truth = unconformity_model()
    return model, truth, mesh(model)


def test_an_angular_unconformity_has_the_analytic_unit_volumes(unconformity):
    _, truth, result = unconformity
    assert _volumes(result) == pytest.approx(truth.volumes, rel=VOLUME_TOL)
    changes = {(c["horizon"], c["against"]): c for c in result.summary["stratigraphy"]["changes"]}
    assert set(changes) == {("A", "E"), ("B", "E")}
    # A is eroded for x > 2667 (a third of it), B for x > 3667 (a twelfth).
    assert changes[("A", "E")]["percent"] == pytest.approx(100 / 3, abs=1.0)
    assert changes[("B", "E")]["percent"] == pytest.approx(100 / 12, abs=1.0)


def test_no_unit_is_present_where_it_is_eroded(unconformity):
    model, _, result = unconformity
    length = model.mesh.refine_length
    ids = {m["name"]: m["material_id"] for m in result.materials}
    centroids = result.points[result.tets].mean(axis=1)
    for unit, eroded_from in (("U1", 2000.0 + 100.0 / 0.15), ("U2", 2000.0 + 250.0 / 0.15)):
        inside = centroids[result.material_ids == ids[unit]]
        assert inside[:, 2].max() < -400.0  # all below the unconformity
        assert eroded_from - length < inside[:, 0].max() < eroded_from
    cover = centroids[result.material_ids == ids["cover"]]
    assert cover[:, 2].min() > -400.0


def test_the_unconformity_at_utm_coordinates_gives_the_identical_mesh(unconformity):
    _, _, result = unconformity
    shifted, _ = unconformity_model(offset=UTM)
    moved = mesh(shifted)
    np.testing.assert_array_equal(moved.tets, result.tets)
    np.testing.assert_array_equal(moved.material_ids, result.material_ids)


@pytest.mark.parametrize("relations", [{"Y": "onlap"}, {}], ids=["onlap", "conformable"])
def test_an_onlap_has_the_analytic_unit_volumes_declared_or_resolved(relations):
    model, truth = onlap_model(relations=relations)
    result = mesh(model)
    assert _volumes(result) == pytest.approx(truth.volumes, rel=VOLUME_TOL)
    (change,) = result.summary["stratigraphy"]["changes"]
    assert (change["horizon"], change["against"]) == ("Y", "O")
    assert change["relation"] == (relations.get("Y") or "conformable")
    ids = {m["name"]: m["material_id"] for m in result.materials}
    fill = result.points[result.tets[result.material_ids == ids["fill"]]].mean(axis=1)
    assert fill[:, 0].max() < 2700.0  # Y meets O between x = 2400 and 2600 (O undulates by 20 m along y)


def test_auto_smoothing_of_noise_free_data_gives_the_same_mesh_as_interpolation(gap):
    _, _, result = gap
    model, _ = gap_model(smoothing="auto")
    auto = mesh(model)
    np.testing.assert_array_equal(auto.tets, result.tets)
    np.testing.assert_allclose(auto.points, result.points, atol=1e-6 * model.domain.diagonal)
    assert [s["smoothing"] for s in auto.summary["surfaces"][:2]] == [{"requested": "auto", "used": 0.0}] * 2


def test_min_thickness_moves_the_unconstrained_horizon_off_the_other_and_leaves_the_data(gap):
    from foldmesh.geometry.proximity import closest_on_triangles

    _, truth, touching = gap
    model, _ = gap_model(stratigraphy=Stratigraphy(min_thickness=10.0))
    result = mesh(model)
    (change,) = result.summary["stratigraphy"]["changes"]
    assert change["horizon"] == "Y" and change["action"].startswith("moved up by at most")
    assert 0 < change["moved"] < 20.0
    assert _volumes(result) == pytest.approx(truth.volumes, rel=VOLUME_TOL)
    # In the hole the two meshed horizons stay at least min_thickness apart (no contact, so no pinch-out).
    y = result.points[np.unique(result.faces[result.facet_markers == 1])]
    y = y[np.hypot(y[:, 0] - 2000.0, y[:, 1] - 2000.0) < 500.0]
    centre = result.points.mean(axis=0)
    gap_m, _ = closest_on_triangles(result.points - centre, result.faces[result.facet_markers == 2], y - centre)
    assert gap_m.min() > 10.0 * 0.95
    # The data do not move: their distance to the meshed surface stays the triangulation's (Y is moved by up to
    # 12 m in the hole, the triangles near its data bend a little more; O is not moved, only retriangulated).
    moved, still = result.summary["surfaces"][:2]
    assert moved["misfit"]["max"] < 0.5 and moved["fit_misfit"]["max"] < 1e-6 * model.domain.diagonal
    assert still["misfit"]["rms"] == pytest.approx(touching.summary["surfaces"][1]["misfit"]["rms"], abs=0.1)
