"""The README's batch example, run as it is written on a folder of small generated clouds."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline

README = Path(__file__).resolve().parent.parent / "README.md"


def batch_snippet() -> str:
    text = README.read_text()
    start = text.index("Batch meshing:")
    match = re.compile(r"```python\n(.*?)```", re.DOTALL).search(text, start)
    assert match, "the README lost its batch example"
    return match.group(1)


def cloud(seed: int, n: int = 400) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * [1000.0, 800.0]
    z = -300 + 40 * np.sin(xy[:, 0] / 300 + seed) + rng.normal(0, 1, n)
    return np.column_stack([xy, z])


def test_readme_batch_example_runs_on_ply_and_obj_clouds(tmp_path, monkeypatch, capsys):
    import open3d

    folder = tmp_path / "clouds"
    folder.mkdir()
    top, base = cloud(1), cloud(2)
    open3d.io.write_point_cloud(str(folder / "top.ply"), open3d.geometry.PointCloud(open3d.utility.Vector3dVector(top)))
    (folder / "base.OBJ").write_text("\n".join(f"v {x!r} {y!r} {z!r}" for x, y, z in base.tolist()) + "\n")
    (folder / "notes.txt").write_text("not a cloud: the example only takes .ply and .obj files\n")
    monkeypatch.chdir(tmp_path)
    exec(compile(batch_snippet(), "README.md", "exec"), {"__name__": "readme"})
    printed = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in printed] == ["base.OBJ", "top.ply"]
    for name, points in (("base", base), ("top", top)):
        summary = json.loads((tmp_path / "out" / name / "summary.json").read_text())
        volumes = {m["name"]: m["volume"] for m in summary["materials"]}
        lower, upper = points.min(axis=0), points.max(axis=0)
        pad = 0.25 * np.max(upper[:2] - lower[:2])
        box = np.prod(upper[:2] - lower[:2]) * (upper[2] - lower[2] + 2 * pad)
        assert abs(sum(volumes.values()) - box) <= 1e-6 * box
        # The horizon lies near z = -300 (+-40), the box from its lowest to its highest point padded by 250 m:
        # "below" is the slab from the box floor up to the surface.
        below = np.prod(upper[:2] - lower[:2]) * (-300 - (lower[2] - pad))
        assert abs(volumes["below"] - below) <= 0.05 * below
        assert (tmp_path / "out" / name / "mesh.vtu").is_file()
