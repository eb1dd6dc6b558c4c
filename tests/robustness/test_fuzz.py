"""Fuzzing: garbled files of every reader in process (hypothesis), and a CI sample of the campaign in child
processes (``benchmarks/fuzz.py`` runs the full one: ``./run.sh fuzz``)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import PointCloud, TriSurface
from foldmesh.errors import InputError
from foldmesh.io import read

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import fuzz  # noqa: E402

KINDS = [".xyz", ".csv", ".txt", ".ply", ".obj", ".stl", ".vtp", ".vtk", ".ts"]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(KINDS), seed=st.integers(0, 2**31 - 1))
def test_a_garbled_file_reads_as_valid_data_or_is_one_input_error(tmp_path, kind, seed):
    rng = np.random.default_rng(seed)
    path = tmp_path / f"s{seed}{kind}"
    fuzz.write_surface_file(path, rng, kind)
    path.write_bytes(fuzz.corrupt(path.read_bytes(), rng))
    try:
        data = read(path)
    except InputError:
        return
    points = data.points if isinstance(data, PointCloud) else data.vertices
    assert isinstance(data, (PointCloud, TriSurface)) and len(points) >= 3
    assert np.all(np.isfinite(points))
    if isinstance(data, TriSurface):
        assert data.faces.min() >= 0 and data.faces.max() < len(points)


@pytest.mark.slow
def test_a_sample_of_the_campaign_has_no_crash_hang_traceback_or_leftover(tmp_path):
    cases = fuzz.generate(60, seed=7)
    by_family: dict[str, list] = {}
    for case in cases:
        by_family.setdefault(case.family, []).append(case)
    sample = [c for family in by_family.values() for c in family[:2]]
    results = fuzz.campaign(sample, jobs=2, root=tmp_path)
    failures = [r for r in results if r["outcome"] in fuzz.FAILURES]
    assert not failures, fuzz.table(results) + "\n" + "\n".join(map(str, failures))
    assert {r["outcome"] for r in results} >= {"mesh", "error"}
