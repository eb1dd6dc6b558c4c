"""End to end through the command line: every class of issue 11 ends in a mesh or one error line, nothing left."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from foldmesh import cli
from foldmesh.cli import main

pytestmark = pytest.mark.slow

BOX = "[0, 0, -1000, 2000, 1500, 0]"


def _model(tmp_path, points, *, extra="", units=None, surfaces=None):
    np.savetxt(tmp_path / "top.xyz", points, header="x y z", comments="")
    units = units or '[[unit]]\nname = "deep"\nmaterial_id = 1\nseed = [1000, 750, -900]\n'
    (tmp_path / "model.toml").write_text(f'[model]\nname = "r"\n[domain]\nbox = {BOX}\n[mesh]\nrefine_length = 250.0\n'
                                         f'{extra}\n[[surface]]\nname = "top"\nsource = "top.xyz"\n{surfaces or ""}'
                                         f'{units}')
    return tmp_path / "model.toml"


def _plane(z, n=300, seed=0, tilt=0.0):
    xy = np.random.default_rng(seed).random((n, 2)) * [2000, 1500]
    return np.column_stack([xy, z + tilt * xy[:, 0]])


def _one_error(tmp_path, capsys, argv, match):
    code = main(argv)
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("foldmesh: error:"), err
    assert match in err[0], err[0]
    out = Path(argv[argv.index("-o") + 1])
    assert not out.is_dir() or not any(out.rglob("*")), list(out.rglob("*"))
    return err[0]


@pytest.mark.parametrize("z", [0.0, -1e-6, -1000.0])
def test_a_horizon_on_the_top_or_bottom_face_is_one_error_not_a_segfault(tmp_path, capsys, z):
    model = _model(tmp_path, _plane(z))
    _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "out"), "-q"],
               "lies on the domain face domain_z")


def test_identical_points_are_one_error(tmp_path, capsys):
    model = _model(tmp_path, np.tile([[1000.0, 700.0, -500.0]], (10, 1)))
    _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "out"), "-q"], "1 distinct point")


def test_collinear_points_are_one_line_only(tmp_path, capsys):
    t = np.linspace(0, 1, 50)
    model = _model(tmp_path, np.column_stack([2000 * t, 1500 * t, np.full(50, -500.0)]))
    _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "out"), "-q"], "one straight line")


def test_a_bad_output_path_fails_before_any_stage(tmp_path, capsys, monkeypatch):
    model = _model(tmp_path, _plane(-500.0))
    (tmp_path / "file").write_text("x")
    import foldmesh.pipeline

    monkeypatch.setattr(foldmesh.pipeline, "mesh", lambda *a, **k: pytest.fail("meshed before checking -o"))
    _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "file"), "-q"], "is an existing file")
    _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "file" / "sub"), "-q"], "is a file")


@pytest.mark.parametrize("argv, match", [(["--refine-length", "1"], "max_elements = 20000000"),
                                         (["--refine-length", "1e9"], "longer than the domain box"),
                                         (["--max-elements", "100"], "max_elements = 100 (--max-elements)")])
def test_sizes_that_cannot_finish_are_refused_at_once(tmp_path, capsys, argv, match):
    model = _model(tmp_path, _plane(-500.0, tilt=0.05))
    start = time.perf_counter()
    _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "out"), "-q", *argv], match)
    assert time.perf_counter() - start < 30


def test_two_units_in_one_compartment_are_found_before_the_volume_stage(tmp_path, capsys, monkeypatch):
    units = ('[[unit]]\nname = "a"\nmaterial_id = 1\nseed = [1000, 750, -900]\n'
             '[[unit]]\nname = "b"\nmaterial_id = 2\nseed = [200, 200, -800]\n')
    model = _model(tmp_path, _plane(-500.0), units=units)
    import foldmesh.volume

    monkeypatch.setattr(foldmesh.volume, "mesh_volume", lambda *a, **k: pytest.fail("TetGen ran"))
    line = _one_error(tmp_path, capsys, ["mesh", str(model), "-o", str(tmp_path / "out"), "-q"],
                      "have seeds in the same compartment")
    assert "[1000.0, 750.0, -900.0] and [200.0, 200.0, -800.0]" in line


def test_messages_are_in_the_users_frame_at_utm(tmp_path, capsys):
    # A seed on the horizon of a model at UTM coordinates: the message gives the seed as the user wrote it.
    shift = np.array([5.5e5, 7.8e6, -1e4])
    points = _plane(-500.0) + shift
    np.savetxt(tmp_path / "top.xyz", points, header="x y z", comments="")
    box = [float(v) for v in np.r_[np.array([0, 0, -1000.0]) + shift, np.array([2000, 1500, 0.0]) + shift]]
    seed = [float(v) for v in points[0]]
    (tmp_path / "model.toml").write_text(f'[model]\nname = "r"\n[domain]\nbox = {box}\n[mesh]\nrefine_length = 250.0\n'
                                         f'[[surface]]\nname = "top"\nsource = "top.xyz"\n'
                                         f'[[unit]]\nname = "u"\nmaterial_id = 1\nseed = {seed}\n')
    line = _one_error(tmp_path, capsys, ["mesh", str(tmp_path / "model.toml"), "-o", str(tmp_path / "out"), "-q"],
                      "lies on the surface 'top'")
    assert f"seed {[float(f'{c:.10g}') for c in seed]} lies on" in line, line
    assert "np.float64" not in line


def test_a_tangent_dome_meshes_and_a_second_run_replaces_the_first_whole(tmp_path, capsys):
    rng = np.random.default_rng(2)
    xy = rng.random((600, 2)) * [2000, 1500]
    dome = np.column_stack([xy, -((xy[:, 0] - 1000) ** 2 + (xy[:, 1] - 750) ** 2) / 2000.0])
    model = _model(tmp_path, np.vstack([dome, [[1000.0, 750.0, 0.0]]]))
    out = tmp_path / "out"
    (out / ".foldmesh-x").mkdir(parents=True)  # a staging folder without owner, older than a minute
    os.utime(out / ".foldmesh-x", (time.time() - 3600, time.time() - 3600))
    (out / "report.html").write_text("<html>an older mesh</html>")
    assert main(["mesh", str(model), "-o", str(out), "-q"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["mesh.vtu", "summary.json", "surfaces.vtu"], names


def test_ctrl_c_is_one_line_exit_130_and_nothing_left(tmp_path):
    model = _model(tmp_path, _plane(-500.0, tilt=0.05), extra="")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(Path(cli.__file__).parents[1]))
    process = subprocess.Popen([sys.executable, "-m", "foldmesh.cli", "mesh", str(model), "-o", str(out), "-q",
                                "--refine-length", "60"], stderr=subprocess.PIPE, text=True, env=env,
                               start_new_session=True)
    time.sleep(4.0)
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["foldmesh: interrupted"]
    assert not out.exists() or not any(out.rglob("*"))
