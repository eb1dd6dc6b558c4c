"""Real faults that meet: intersection polylines of SCEC Community Fault Model surfaces (UTM metres)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from foldmesh.io import read
from foldmesh.geometry.intersect import chain_segments, intersect_meshes
from helpers import distance_to_triangles

SCEC = Path(__file__).resolve().parents[2] / "data" / "scec_cfm"


def fault(key: str):
    (path,) = SCEC.glob(f"*{key}*.ts")
    return read(path)


@pytest.mark.parametrize(("first", "second", "min_length"), [
    ("WHIT", "COYT", 10e3),  # Whittier x Puente Hills thrust (Coyote Hills segment)
    ("Compton", "Newport", 30e3),  # Compton x Newport-Inglewood
])
def test_fault_pairs_meet_along_lines_on_both_surfaces(first, second, min_length):
    a, b = fault(first), fault(second)
    both = np.vstack([a.vertices, b.vertices])
    diagonal = float(np.linalg.norm(np.ptp(both, axis=0)))
    segments, pairs = intersect_meshes(a.vertices, a.faces, b.vertices, b.faces, tol=1e-10 * diagonal)
    lines = chain_segments(segments, tol=1e-9 * diagonal)
    assert len(lines) > 0
    points = np.vstack([p for p, _ in lines])
    length = sum(float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p, _ in lines)
    assert length > min_length
    # Every node lies on both faults (exact point-triangle distance, relative to the pair's size).
    for surface in (a, b):
        assert distance_to_triangles(points, surface.vertices, surface.faces).max() <= 1e-9 * diagonal
    # And on the very triangles the kernel paired (its own bookkeeping agrees).
    for k, surface in enumerate((a, b)):
        tris = surface.faces[pairs[:, k]]
        ends = segments.reshape(-1, 3)
        per_pair = np.array([distance_to_triangles(ends[2 * i: 2 * i + 2], surface.vertices, tris[i:i + 1]).max()
                             for i in range(0, len(pairs), max(len(pairs) // 10, 1))])
        assert per_pair.max() <= 1e-9 * diagonal
    # The lines are inside both faults' extents (UTM zone 11N, at depth).
    assert np.all(points[:, 2] < 500) and np.all((points[:, 0] > 3e5) & (points[:, 1] > 3.7e6))


def test_faults_that_do_not_meet_give_no_line():
    a, b = fault("WHIT"), fault("Compton")  # about 30 km apart
    diagonal = float(np.linalg.norm(np.ptp(np.vstack([a.vertices, b.vertices]), axis=0)))
    segments, _ = intersect_meshes(a.vertices, a.faces, b.vertices, b.faces, tol=1e-10 * diagonal)
    assert len(segments) == 0
