"""Folded surfaces through the whole pipeline: routing, a recumbent fold meshed in a box, clear errors."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from helpers import UTM

from foldmesh.datasets import demo_model
from foldmesh.datasets.folds import isoclinal_fold, recumbent_fold_model, upright_fold
from foldmesh.errors import SurfaceError, UnfoldError
from foldmesh.model import Box
from foldmesh.pipeline import mesh
from foldmesh.geometry.quality import tet_volumes
from foldmesh.surface.routing import choose, folded_sheet
from foldmesh.tol import Tolerance

LENGTH = 100.0


@pytest.fixture(scope="module")
def recumbent():
    """The recumbent fold (noisy) as the only horizon of a 2 x 1.5 x 1 km box, meshed."""
    model, truth = recumbent_fold_model(refine_length=LENGTH, noise=2.0, seed=1)
    return model, truth, mesh(model)


def _volumes(result):
    return {m["name"]: m["volume"] for m in result.summary["materials"]}


@pytest.mark.slow
def test_the_recumbent_fold_separates_two_units_with_their_analytic_volumes(recumbent):
    model, truth, result = recumbent
    vols = tet_volumes(result.points, result.tets)
    assert vols.min() > 0 and vols.sum() == pytest.approx(model.domain.volume, rel=1e-9)
    assert result.summary["counts"]["compartments"] == 2
    assert result.summary["warnings"] == []
    assert set(np.unique(result.material_ids).tolist()) == {1, 2}
    for name, exact in truth.unit_volumes.items():
        assert _volumes(result)[name] == pytest.approx(exact, rel=0.01), name


@pytest.mark.slow
def test_the_fold_is_meshed_with_its_area_and_without_triangles_across_its_limbs(recumbent):
    _, truth, result = recumbent
    fold = truth.fold
    faces = result.faces[result.facet_markers == 1]
    p = result.points
    a, b, c = (p[faces[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    assert area == pytest.approx(truth.surface_areas[fold.name], rel=0.02)
    intrinsic = fold.intrinsic(p[np.unique(faces)])
    lookup = np.full(len(p), -1)
    lookup[np.unique(faces)] = np.arange(len(intrinsic))
    edges = lookup[np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])]
    along = np.linalg.norm(intrinsic[edges[:, 0]] - intrinsic[edges[:, 1]], axis=1)
    assert along.max() < 1.6 * LENGTH  # one target length, within Triangle's quality bound
    # Every vertex lies on the fold (the data have 2 m of noise).
    on = fold.at(intrinsic[:, 0], intrinsic[:, 1])
    offset = np.einsum("nd,nd->n", p[np.unique(faces)] - on, fold.normal_at(intrinsic[:, 0]))
    assert np.abs(offset).max() < 15.0
    # The core is closed by the wall: every tet of the core lies between the limbs.
    core = result.tets[result.material_ids == 1]
    centroids = p[core].mean(axis=1)
    st_ = fold.intrinsic(centroids)
    assert np.all(st_[:, 0] > 0)  # beside the sheet, never beyond its ends


@pytest.mark.slow
def test_the_projection_is_found_to_fold_over_and_rerouted_and_the_summary_says_why(recumbent, tmp_path):
    _, _, result = recumbent
    entry = result.summary["surfaces"][0]
    assert entry["unfold"] == "isomap" and entry["boundary"] == "angular_gap"
    routing = entry["routing"]
    assert routing["planarity_ratio"] < 0.5  # the ratio alone would say "planar" ...
    assert routing["projection"]["injective"] is False  # ... but the projection folds over
    assert routing["projection"]["flipped_fraction"] > 0.3
    assert "folds over" in routing["reason"]
    assert routing["isomap"]["injective"] is True and routing["isomap"]["flipped_fraction"] == 0.0
    assert routing["isomap"]["working_mesh_self_intersections"] == 0
    result.write(tmp_path)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["surfaces"][0]["routing"]["unfold"] == "isomap"


@pytest.mark.slow
def test_the_recumbent_fold_meshes_identically_at_utm_coordinates(recumbent):
    model, _, result = recumbent
    shifted = mesh(model.shifted(UTM))
    assert shifted.summary["counts"] == result.summary["counts"]
    for name, volume in _volumes(result).items():
        assert _volumes(shifted)[name] == pytest.approx(volume, rel=1e-9)


@pytest.mark.slow
def test_asking_for_pca_on_a_recumbent_fold_is_refused():
    model, _ = recumbent_fold_model(refine_length=LENGTH, unfold="pca")
    with pytest.raises(UnfoldError, match="surface 'recumbent'.*projection onto the best-fit plane folds over"):
        mesh(model)


@pytest.mark.slow
def test_a_fold_whose_data_end_inside_the_domain_names_the_wall():
    model, _ = recumbent_fold_model(refine_length=LENGTH)
    # The limbs end 150 past x = 0; continued up to 10 refine lengths (1000), they cannot reach x = -1400.
    wide = replace(model, domain=Box((-1400.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0)))
    with pytest.raises(SurfaceError, match="surface 'recumbent': its data end inside the domain.*domain_xmin.*"
                                           "extended at most 10 refine lengths"):
        mesh(wide)


def test_routing_keeps_planar_horizons_on_pca_and_sends_steep_folds_to_isomap():
    model, _ = demo_model()
    tol = Tolerance(scale=model.domain.diagonal)
    for spec in model.surfaces:
        decision = choose(np.asarray(spec.data.points), name=spec.name, tol=tol)
        assert decision["unfold"] == "pca" and decision["boundary"] == "alpha", spec.name
        assert decision["projection"]["injective"]
    upright = upright_fold().sample(2000, seed=0)
    decision = choose(upright, name="upright", tol=tol)
    assert decision["unfold"] == "isomap" and decision["boundary"] == "angular_gap"
    assert "s3/s2" in decision["reason"] and decision["planarity_ratio"] >= 0.5
    explicit = choose(upright, unfold_method="isomap", boundary_method="alpha", name="upright", tol=tol)
    assert explicit["unfold"] == "isomap" and explicit["boundary"] == "alpha" and explicit["projection"] is None


def test_isomap_and_angular_gap_are_accepted_in_the_model():
    model, _ = recumbent_fold_model(unfold="isomap", boundary="angular_gap")
    assert (model.surfaces[0].unfold, model.surfaces[0].boundary) == ("isomap", "angular_gap")  # not refused


def test_a_tight_isoclinal_fold_meshes_or_fails_with_a_clear_unfold_error():
    """Limbs three spacings apart unfold (see tests/surface/test_mapped.py); one spacing apart cannot."""
    fold = isoclinal_fold(separation=40.0, limb=600.0, y_range=(0.0, 700.0))
    points = fold.sample(int(fold.area / 40.0**2), seed=0)
    with pytest.raises(UnfoldError, match=r"surface 'isoclinal'.*(not one-to-one|falls apart).*limbs"):
        folded_sheet(points, name="isoclinal", length=80.0)


@pytest.mark.slow
def test_a_fold_ending_just_short_of_a_wall_is_extended_smoothly_to_it():
    """Data stop 150 before the wall: the sheet is continued (at most three lengths) and the extension reported."""
    from foldmesh.datasets.folds import _clip_profile

    model, truth = recumbent_fold_model(refine_length=LENGTH)
    box = Box((-300.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
    result = mesh(replace(model, domain=box))
    entry = result.summary["surfaces"][0]
    assert entry["extension"]["extended"] and 0.02 < entry["extension"]["fraction"] < 0.15
    assert LENGTH <= entry["routing"]["extension"] <= 3 * LENGTH
    # Analytic core: the limbs continued straight along their end tangents to the wall.
    fold = truth.fold
    xz, s = fold.xz, fold.s
    ends = [xz[0] - 500 * (xz[1] - xz[0]) / np.linalg.norm(xz[1] - xz[0]),
            xz[-1] + 500 * (xz[-1] - xz[-2]) / np.linalg.norm(xz[-1] - xz[-2])]
    longer = np.vstack([ends[0], xz, ends[1]])
    profile, _ = _clip_profile(longer, np.concatenate([[s[0] - 500], s, [s[-1] + 500]]), box.lower[0])
    x, z = profile[:, 0], profile[:, 1]
    core = 0.5 * abs(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1))) * box.extent[1]
    assert _volumes(result)["Core"] == pytest.approx(core, rel=0.01)
    assert result.summary["counts"]["compartments"] == 2
