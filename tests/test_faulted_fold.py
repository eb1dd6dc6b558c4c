"""A recumbent fold cut across by a planar fault and offset 100 m: one fold patch per fault block."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.datasets.folds import faulted_fold_model
from foldmesh.pipeline import mesh

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline

OFFSET = 100.0


def _check(model, truth, result, *, chord: float = 0.03):
    volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
    assert set(volumes) == set(truth.unit_volumes)
    for name, exact in truth.unit_volumes.items():
        assert volumes[name] == pytest.approx(exact, rel=0.01), name
    assert result.summary["total_volume"] == pytest.approx(model.domain.volume, rel=1e-9)
    surfaces = {e["name"]: e for e in result.summary["surfaces"]}
    fault_y = 750.0
    for block, side in (("west", -1.0), ("east", 1.0)):
        entry = surfaces[f"fold_{block}"]
        assert entry["bounded_by"] == ["fault"] and entry["unfold"] == "isomap"
        # Continued across the 50 m gap to the fault, clipped there: every triangle on its own side.
        assert entry["extension"]["extended"] and 50.0 <= entry["extension"]["max_distance_to_data"] < 200.0
        marker = next(m for m, n in result.surface_names.items() if n == f"fold_{block}")
        faces = result.faces[result.facet_markers == marker]
        centroids = result.points[faces].mean(axis=1)
        assert np.all(side * (centroids[:, 1] - fault_y) > 0)
        points = result.points[np.unique(faces)]
        assert np.abs(points[:, 1] - fault_y).min() <= 1e-9 * model.domain.diagonal  # it reaches the fault
        # On the analytic fold of its block (100 m lower east of the fault): its line nodes lie on the working
        # mesh (a grid of half refine lengths), whose chords leave the hinge by up to (L/2)^2 / 8R ~ 2.
        dz = 0.0 if block == "west" else -OFFSET
        shifted = points - [0.0, 0.0, dz]
        intrinsic = truth.fold.intrinsic(shifted)
        error = np.linalg.norm(shifted - truth.fold.at(intrinsic[:, 0], intrinsic[:, 1]), axis=1)
        assert error.max() <= chord * model.mesh.refine_length


@pytest.mark.parametrize("bounded", [True, False], ids=["bounded_by", "detected"])
def test_a_faulted_cloud_fold_meshes_per_block(bounded):
    model, truth = faulted_fold_model(offset=OFFSET, bounded=bounded)
    _check(model, truth, mesh(model))


def test_a_faulted_triangulated_fold_meshes_per_block():
    model, truth = faulted_fold_model(offset=OFFSET, triangulated=True, bounded=False)
    result = mesh(model)
    # Its input triangles (40 on a side) are chords of the fold too.
    _check(model, truth, result, chord=0.05)
    west = next(e for e in result.summary["surfaces"] if e["name"] == "fold_west")
    assert (west["boundary"], west["interpolation"]) == ("mesh", "mesh")  # its own triangles inside its data
