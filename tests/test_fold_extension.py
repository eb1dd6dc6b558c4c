"""A recumbent fold whose data stop far short of two walls is continued along its axis to reach them."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.datasets.folds import Fold, recumbent_fold_model
from foldmesh.datatypes import PointCloud
from foldmesh.errors import SurfaceError
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec
from foldmesh.surface import fit_surface
from foldmesh.tol import Tolerance

LENGTH = 100.0
GAP = 6 * LENGTH


@pytest.mark.slow
def test_a_fold_stopping_six_lengths_short_of_two_walls_reaches_them():
    model, truth = recumbent_fold_model(box=Box((0.0, 0.0, -1000.0), (2000.0, 2400.0, 0.0)),
                                        refine_length=LENGTH, y_gap=GAP)
    from foldmesh.pipeline import mesh

    result = mesh(model)
    entry = result.summary["surfaces"][0]
    extension = entry["extension"]
    assert extension["extended"] and extension["max_distance_to_data"] >= GAP
    # Half of the sheet in the box lies beyond the data: 2 x 600 of its 2400 along the axis.
    assert extension["fraction"] == pytest.approx(2 * GAP / 2400.0, abs=0.05)
    volumes = {m["name"]: m["volume"] for m in result.summary["materials"]}
    for name, exact in truth.unit_volumes.items():
        assert volumes[name] == pytest.approx(exact, rel=0.01), name
    # No oscillation: the continued sheet stays on the analytic fold continued along its axis.
    faces = result.faces[result.facet_markers == 1]
    points = result.points[np.unique(faces)]
    intrinsic = truth.fold.intrinsic(points)
    error = np.linalg.norm(points - truth.fold.at(intrinsic[:, 0], intrinsic[:, 1]), axis=1)
    assert error.max() <= 0.01 * GAP
    # It reaches both y walls along its whole width.
    for wall in (0.0, 2400.0):
        on = np.abs(points[:, 1] - wall) <= 1e-9 * model.domain.diagonal
        assert np.ptp(points[on, 0]) > 1500


def test_an_extension_that_folds_back_onto_the_sheet_is_refused_with_the_place():
    """Limbs that converge beyond the data would cross if continued to the far wall."""
    # Turning by more than pi, the upper limb heads back down towards the lower one.
    fold = Fold("closing", (850.0, -800.0), 0.0, (700.0, 700.0), np.pi + 0.25, 700.0, (-200.0, 1700.0))
    box = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
    points = fold.sample(4000, seed=2)
    spec = SurfaceSpec("closing", data=PointCloud(points))
    model = Model("m", (spec,), domain=box, mesh=MeshOptions(refine_length=LENGTH))
    with pytest.raises(SurfaceError, match=r"surface 'closing': extended .* its continuation folds back onto the "
                                           r"sheet itself near \[") as info:
        fit_surface(spec, spec.data, model=model, box=box, origin=np.zeros(3), tol=Tolerance(scale=box.diagonal))
    where = np.array([float(v) for v in str(info.value).split("near [")[1].split("]")[0].split(",")])
    # The place is beyond the data (x < 835), inside the box, where the continued limbs meet.
    assert 0.0 < where[0] < 835.0 and 0.0 <= where[1] <= 1500.0 and -850.0 < where[2] < -650.0
