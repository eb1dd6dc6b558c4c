"""Native calls in a forked child: a crash becomes the caller's error, results come back unchanged."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from foldmesh.errors import SurfaceError
from foldmesh.geometry.isolate import isolation_available, run_isolated
from foldmesh.surface.triangulate import check_pslg, triangulate

pytestmark = pytest.mark.skipif(not isolation_available(), reason="needs os.fork")


def _fail(what):
    return SurfaceError(f"native call {what}")


def _segfault():
    return ctypes.string_at(0)  # reads address 0: SIGSEGV


def test_result_comes_back_unchanged():
    values = np.random.default_rng(0).random((100, 3))
    out = run_isolated(np.cumsum, values, axis=0, fail=_fail)
    np.testing.assert_array_equal(out, np.cumsum(values, axis=0))


def test_a_segfault_in_the_child_is_an_error_of_the_caller():
    with pytest.raises(SurfaceError, match="crashed with signal SIGSEGV"):
        run_isolated(_segfault, fail=_fail)


def test_an_exception_in_the_child_is_named():
    with pytest.raises(SurfaceError, match=r"failed \(ZeroDivisionError"):
        run_isolated(lambda: 1 / 0, fail=_fail)


def _square(n=4):
    ring = np.arange(n)
    return np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float), np.column_stack([ring, np.roll(ring, -1)])


def test_coincident_vertices_are_refused_before_triangle_sees_them():
    # Triangle segfaults on a PSLG with two vertices at one place and segments on both (the box-face crash).
    points, segments = _square()
    points = np.vstack([points, [[1.0, 0.0], [0.5, 0.5]]])
    segments = np.vstack([segments, [[4, 5]]])
    with pytest.raises(SurfaceError, match=r"surface 'h' \(conform stage\): 1 place\(s\) hold two constraint "
                                           r"vertices, first near \[1.0, 0.0, 7.0\]"):
        triangulate(points, segments, length=0.5, name="h", stage="conform",
                    locate=lambda uv: np.column_stack([uv, np.full(len(uv), 7.0)]))


@pytest.mark.parametrize("bad", ["nan", "zero_segment", "missing_vertex"])
def test_other_inputs_triangle_cannot_take_are_refused(bad):
    points, segments = _square()
    if bad == "nan":
        points[2] = np.nan
    elif bad == "zero_segment":
        segments = np.vstack([segments, [[1, 1]]])
    else:
        segments = np.vstack([segments, [[1, 9]]])
    with pytest.raises(SurfaceError, match="surface 's'"):
        check_pslg(points, segments, name="s")


def test_a_valid_pslg_meshes_through_the_child_as_before():
    points, segments = _square()
    uv, triangles = triangulate(points, segments, length=0.3, name="s")
    np.testing.assert_array_equal(uv[:4], points)
    a, b, c = (uv[triangles[:, k]] for k in range(3))
    area = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.all(area > 0) and area.sum() == pytest.approx(1.0, rel=1e-12)
