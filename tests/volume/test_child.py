"""The child-process runner: npz in and out, and every way a worker can fail becomes a MeshingError."""

from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest

from foldmesh.errors import MeshingError
from foldmesh.volume import child
from foldmesh.volume.child import run_worker
from foldmesh.volume.volume_mesh import VolumeMesh

WORKER = """
    import ctypes, os, sys, time
    import numpy as np
    from foldmesh.volume.child import serve

    def run(values, mode, factor):
        if mode == "phases":  # printed by the C library, as TetGen does
            libc = ctypes.CDLL(None)
            libc.printf(b"Delaunizing vertices...\\n")
            time.sleep(factor)
            libc.printf(b"  12 insertions, added 3 points\\n")
            libc.printf(b"Refining mesh...\\n")
        if mode == "silent":
            time.sleep(factor)
        if mode == "abort":
            os.abort()
        if mode == "sleep":
            time.sleep(60)
        if mode == "fail":
            raise RuntimeError("bad input")
        assert isinstance(mode, str) and isinstance(factor, float)
        return {"scaled": factor * values}

    if __name__ == "__main__":
        sys.exit(serve(run, sys.argv[1:]))
"""


@pytest.fixture
def worker(tmp_path, monkeypatch):
    (tmp_path / "fake_mesher_worker.py").write_text(textwrap.dedent(WORKER))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")])))
    return "fake_mesher_worker"


def test_arrays_and_scalars_make_the_round_trip(worker):
    values = np.arange(6.0).reshape(2, 3)
    out = run_worker(worker, {"values": values, "mode": "ok", "factor": 2.5}, mesher="Fake", hint="fix it")
    np.testing.assert_array_equal(out["scaled"], 2.5 * values)


@pytest.mark.parametrize("mode, match", [
    ("abort", r"Fake was killed by signal SIGABRT .*; fix it"),
    ("fail", r"Fake exited with code 1 \(.*RuntimeError: bad input\); fix it"),
])
def test_a_worker_that_dies_is_a_meshing_error_naming_the_mesher_and_how(worker, mode, match):
    with pytest.raises(MeshingError, match=match):
        run_worker(worker, {"values": np.zeros(1), "mode": mode, "factor": 1.0}, mesher="Fake", hint="fix it")


def test_a_worker_past_its_timeout_is_a_meshing_error(worker):
    with pytest.raises(MeshingError, match=r"Fake did not finish within 0.5 s; fix it"):
        run_worker(worker, {"values": np.zeros(1), "mode": "sleep", "factor": 1.0}, mesher="Fake", hint="fix it",
                   timeout=0.5)


def _timed_messages(worker, mode, pause):
    import time

    heard = []
    run_worker(worker, {"values": np.zeros(1), "mode": mode, "factor": pause}, mesher="Fake", hint="fix it",
               progress=lambda message: heard.append((time.monotonic(), message)))
    return heard


def test_phases_printed_by_the_child_arrive_while_it_runs(worker):
    heard = _timed_messages(worker, "phases", 1.0)
    messages = [m for _, m in heard]
    assert messages[0].startswith("Fake: delaunizing vertices (")
    assert messages[-1].startswith("Fake: refining mesh (")
    # The first phase came a second before the second one: streamed, not read when the child exited.
    assert heard[-1][0] - heard[0][0] >= 0.7


def test_a_silent_child_is_reported_as_running_every_interval(worker, monkeypatch):
    monkeypatch.setattr(child, "PROGRESS_INTERVAL", 0.25)
    messages = [m for _, m in _timed_messages(worker, "silent", 1.3)]
    assert len(messages) >= 3
    assert all(m.startswith("Fake: running (") for m in messages)


def test_volume_mesh_checks_its_shapes():
    good = dict(points=np.zeros((4, 3)), tets=[[0, 1, 2, 3]], attributes=[1.0], faces=np.zeros((0, 3)),
                face_markers=np.zeros(0), face_tets=np.zeros((0, 2)))
    mesh = VolumeMesh(**good)
    assert mesh.tets.dtype == np.int64 and mesh.face_markers.dtype == np.int64
    with pytest.raises(MeshingError, match=r"tets of shape \(1, 3\), expected \(n, 4\)"):
        VolumeMesh(**{**good, "tets": [[0, 1, 2]]})
    with pytest.raises(MeshingError, match="1 tets but 2 region attributes"):
        VolumeMesh(**{**good, "attributes": [1.0, 2.0]})
    with pytest.raises(MeshingError, match="different lengths"):
        VolumeMesh(**{**good, "face_markers": [1]})
