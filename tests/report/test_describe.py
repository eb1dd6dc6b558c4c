"""``foldmesh info FILE`` and the data behind it (foldmesh.report.describe)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from foldmesh.cli import main
from foldmesh.report.describe import describe_file
from foldmesh.io import read
from foldmesh.unfold import planarity
from helpers import l_patch

DATA = Path(__file__).resolve().parents[2] / "data"


def test_info_on_a_real_tsurf(capsys):
    path = DATA / "implicit_benchmark" / "claudius_fault.ts"
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "GOCAD TSurf 'SmallFault': 93 vertices, 133 triangles, 1 part(s), ZPOSITIVE Elevation" in out
    assert "kind: triangulated surface" in out
    assert "points: 93\ntriangles: 133\n" in out
    assert re.search(r"boundary loops: 1 \(largest first: 51 vertices, length \d+", out)
    assert "bounding box: x 550988 .. 551521, y 7.8166e+06 .. 7.81766e+06, z -10920 .. -9694.88" in out
    ratio = float(re.search(r"planarity ratio s3/s2: ([0-9.e-]+)", out).group(1))
    assert ratio == pytest.approx(planarity(read(path).vertices), rel=1e-2)  # printed to three digits


def test_info_on_a_surface_with_a_hole_and_on_a_cloud(tmp_path, capsys):
    vertices, faces = l_patch(120.0)
    obj = tmp_path / "l.obj"
    obj.write_text("\n".join([f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
                             + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]) + "\n")
    info = describe_file(obj)
    assert info["kind"] == "surface" and info["triangles"] == len(faces)
    assert info["boundary_loops"]["count"] == 2 and info["boundary_loops"]["pieces"] == 1
    outer, hole = info["boundary_loops"]["lengths"]
    assert hole > 800 and outer > 4000  # 4 x 200 m cut-out, 4 km of L outline (longer on the curved surface)
    cloud = tmp_path / "c.xyz"
    np.savetxt(cloud, vertices)
    assert main(["info", str(cloud)]) == 0
    out = capsys.readouterr().out
    assert "kind: point cloud" in out and f"points: {len(vertices)}" in out and "boundary loops" not in out


def test_info_reports_a_non_manifold_surface_and_wells(tmp_path, capsys):
    obj = tmp_path / "fin.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 2 5\n")
    assert main(["info", str(obj)]) == 0
    out = capsys.readouterr().out
    assert "boundary loops: none — surface 'fin' is not a manifold: 1 edge(s)" in out
    well = tmp_path / "w.pl"
    well.write_text("GOCAD PLine 1\nILINE\nVRTX 1 0 0 0\nVRTX 2 0 0 -100\nVRTX 3 0 0 -300\nSEG 1 2\nSEG 2 3\nEND\n")
    assert main(["info", str(well)]) == 0
    out = capsys.readouterr().out
    assert "kind: polyline (well)" in out and "lines: 1 (3 points, length 300)" in out


def test_info_on_a_bad_file_is_one_error_line(tmp_path, capsys):
    bad = tmp_path / "bad.ts"
    bad.write_text("GOCAD TSurf 1\nTFACE\nVRTX 1 0 0 0\n")
    assert main(["info", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("foldmesh: error: ") and "no END line" in err
