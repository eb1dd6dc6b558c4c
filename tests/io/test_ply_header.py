"""PLY headers are checked against their bodies: every lie is one InputError naming the file and the fix."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from foldmesh.errors import InputError
from foldmesh.io import ply


def _files(tmp_path):
    vertices = np.random.default_rng(0).random((100, 3)) * 1000
    mesh = trimesh.Trimesh(vertices, [[0, 1, 2], [1, 2, 3]], process=False)
    return {enc: trimesh.exchange.ply.export_ply(mesh, encoding=enc) for enc in ("binary", "ascii")}, vertices


LIES = {
    "50 more vertices (binary)": ("binary", b"element vertex 100", b"element vertex 150", "needs at least"),
    "50 more vertices (ascii)": ("ascii", b"element vertex 100", b"element vertex 150", "body holds only"),
    "negative count": ("ascii", b"element vertex 100", b"element vertex -5", "count of 0 or more"),
    "10^12 vertices": ("binary", b"element vertex 100", b"element vertex 1000000000000", "needs at least"),
    "garbage format": ("ascii", b"format ascii 1.0", b"format qwerty 1.0", "not a PLY format line"),
    "big-endian declared, little-endian body": ("binary", b"binary_little_endian", b"binary_big_endian",
                                                "another byte order"),
    "bad property type": ("ascii", b"property float x", b"property flot x", "not a valid PLY property"),
}


@pytest.mark.parametrize("lie", sorted(LIES))
def test_a_header_that_lies_is_refused(tmp_path, lie):
    files, _ = _files(tmp_path)
    encoding, old, new, match = LIES[lie]
    path = tmp_path / "s.ply"
    path.write_bytes(files[encoding].replace(old, new))
    with pytest.raises(InputError, match=match) as info:
        ply.read(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_an_honest_file_reads_exactly(tmp_path, encoding):
    files, vertices = _files(tmp_path)
    path = tmp_path / "s.ply"
    path.write_bytes(files[encoding])
    surface = ply.read(path)
    np.testing.assert_allclose(surface.vertices, vertices.astype(np.float32), rtol=0, atol=0)


@pytest.mark.parametrize("cut", [0.3, 0.6, 0.95])
def test_a_truncated_binary_body_is_refused(tmp_path, cut):
    files, _ = _files(tmp_path)
    path = tmp_path / "s.ply"
    path.write_bytes(files["binary"][: int(cut * len(files["binary"]))])
    with pytest.raises(InputError):
        ply.read(path)
