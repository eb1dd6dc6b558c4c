"""The size estimate: an upper bound of the real mesh within a small factor, and a refusal above the limits."""

from __future__ import annotations

import numpy as np
import pytest

from foldmesh.datatypes import PointCloud
from foldmesh.errors import ModelError
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec
from foldmesh.volume.estimate import check_size, estimate_size


def _model(length=100.0, **mesh):
    rng = np.random.default_rng(0)
    xy = rng.random((300, 2)) * [2000, 1500]
    cloud = PointCloud(np.column_stack([xy, np.full(300, -500.0)]), "h")
    return Model("m", (SurfaceSpec("h", data=cloud),), Box((0, 0, -1000), (2000, 1500, 0)),
                 MeshOptions(refine_length=length, **mesh))


def test_counts_scale_with_the_refine_length():
    coarse, fine = (estimate_size(_model(L), [s.data for s in _model(L).surfaces]) for L in (200.0, 100.0))
    assert fine.surface_triangles / coarse.surface_triangles == pytest.approx(4.0, rel=1e-2)
    assert 4.0 < fine.tets / coarse.tets <= 8.0 + 1e-9
    assert fine.memory_bytes > coarse.memory_bytes


def test_tiny_lengths_and_volumes_are_refused_with_the_estimate_and_the_setting():
    for model in (_model(1.0), _model(100.0, max_volume=1e-3)):
        size = estimate_size(model, [s.data for s in model.surfaces])
        with pytest.raises(ModelError, match=r"more than \[mesh\] max_elements = 20000000 \(--max-elements\): "
                                             r"raise \[mesh\] refine_length"):
            check_size(size)


def test_max_elements_and_memory_limits():
    model = _model(100.0, max_elements=1000)
    size = estimate_size(model, [s.data for s in model.surfaces])
    with pytest.raises(ModelError, match="max_elements = 1000"):
        check_size(size)
    model = _model(100.0)
    size = estimate_size(model, [s.data for s in model.surfaces])
    with pytest.raises(ModelError, match="more than this machine's"):
        check_size(size, memory=size.memory_bytes - 1)
    check_size(size, memory=size.memory_bytes)


def test_the_demo_mesh_is_below_its_estimate_within_a_small_factor(demo):
    model, _, result = demo
    size = result.summary["estimate"]
    counts = result.summary["counts"]
    assert counts["tets"] <= size["tets"] <= 4 * counts["tets"]
    assert len(result.plc.triangles) <= size["surface_triangles"] <= 4 * len(result.plc.triangles)
