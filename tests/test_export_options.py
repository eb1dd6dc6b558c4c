"""Choosing exports: ``[export] formats`` in the model file, ``--format`` on the CLI, and ``foldmesh extract``."""

from __future__ import annotations

import json

import numpy as np
import pytest
import pyvista as pv

from foldmesh.cli import main
from foldmesh.errors import ModelError
from foldmesh.model import EXPORT_FORMATS, Model, SurfaceSpec, load_model

MODEL = """
[model]
name = "one_horizon"
[domain]
box = [0, 0, -1000, 2000, 1500, 0]
[mesh]
refine_length = 250.0
{export}
[[surface]]
name = "top"
source = "top.xyz"
[[unit]]
name = "below"
material_id = 1
seed = [1000, 750, -900]
[[unit]]
name = "above"
material_id = 2
seed = [1000, 750, -100]
"""


def _model(tmp_path, export=""):
    rng = np.random.default_rng(4)
    xy = rng.random((300, 2)) * [2000, 1500]
    np.savetxt(tmp_path / "top.xyz", np.column_stack([xy, -500 + 0.05 * xy[:, 0]]), header="x y z", comments="")
    path = tmp_path / "model.toml"
    path.write_text(MODEL.format(export=export))
    return path


def test_export_table_sets_the_model_formats(tmp_path):
    model = load_model(_model(tmp_path, '[export]\nformats = ["exodus", "ogs"]'))
    assert model.export == ("exodus", "ogs")
    assert load_model(_model(tmp_path)).export == ("vtu",)


def test_unknown_export_format_lists_the_choices(tmp_path):
    with pytest.raises(ModelError, match=r"\['abaqus'\] are not available; choose from \['vtu', 'exodus'"):
        load_model(_model(tmp_path, '[export]\nformats = ["exodus", "abaqus"]'))
    with pytest.raises(ModelError, match="choose from"):
        Model("m", (SurfaceSpec("s", source="s.xyz"),), export=("nastran",))


@pytest.mark.slow
def test_format_flag_overrides_the_model_file(tmp_path):
    source = _model(tmp_path, '[export]\nformats = ["gmsh"]')
    assert main(["mesh", str(source), "-o", str(tmp_path / "from_file"), "-q"]) == 0
    assert (tmp_path / "from_file" / "mesh.msh").is_file() and not (tmp_path / "from_file" / "mesh.exo").exists()
    out = tmp_path / "from_flag"
    assert main(["mesh", str(source), "-o", str(out), "-q", "--format", "exodus", "--format", "obj,ogs"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["export"]["formats"] == ["vtu", "exodus", "obj", "ogs"]
    assert summary["model"]["export"] == ["exodus", "obj", "ogs"]
    assert not (out / "mesh.msh").exists()
    for name in ("mesh.vtu", "surfaces.vtu", "mesh.exo", "surfaces/top.obj", "ogs/top.vtu", "ogs/domain_zmax.vtu"):
        assert (out / name).is_file(), name
    assert set(summary["files"]) == {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}


def test_unknown_format_flag_fails_before_meshing(tmp_path, capsys):
    source = _model(tmp_path)
    out = tmp_path / "out"
    assert main(["mesh", str(source), "-o", str(out), "-q", "--format", "exodus,abaqus"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--format: ['abaqus'] are not available" in err[0], err
    assert str(list(EXPORT_FORMATS)) in err[0], err
    assert not out.exists()


def _triangle_set(corners: np.ndarray) -> set:
    return {tuple(sorted(map(tuple, t))) for t in corners.tolist()}


@pytest.mark.parametrize("ext", [".stl", ".obj", ".vtp"])
def test_extract_writes_exactly_one_surface(demo_written, tmp_path, ext):
    folder, result = demo_written
    marker = next(m for m, n in result.surface_names.items() if n == "F1")
    target = tmp_path / f"fault{ext}"
    assert main(["extract", str(folder), "--surface", "F1", "-o", str(target)]) == 0
    surface = pv.read(str(target))
    mine = result.faces[result.facet_markers == marker]
    assert surface.n_cells == len(mine)
    corners = surface.points[surface.faces.reshape(-1, 4)[:, 1:]]  # (k, 3, 3)
    want = result.points[mine]
    if ext == ".stl":  # single precision
        assert np.allclose(np.sort(corners.reshape(-1, 3), axis=0), np.sort(want.reshape(-1, 3), axis=0),
                           rtol=1e-6, atol=1e-3)
    else:  # OBJ and VTP keep the coordinates exactly
        assert _triangle_set(corners) == _triangle_set(want)
    assert not list(tmp_path.glob(".*"))


def test_extract_unknown_surface_lists_the_names(demo_written, tmp_path, capsys):
    folder, result = demo_written
    assert main(["extract", str(folder), "--surface", "F9", "-o", str(tmp_path / "x.stl")]) == 2
    err = capsys.readouterr().err.strip()
    assert "'F9'" in err and all(name in err for name in result.surface_names.values()), err
    assert not (tmp_path / "x.stl").exists()
    assert main(["extract", str(folder), "--surface", "F1", "-o", str(tmp_path / "x.dxf")]) == 2
    assert ".stl, .obj, .vtp" in capsys.readouterr().err
    assert main(["extract", str(tmp_path), "--surface", "F1", "-o", str(tmp_path / "x.stl")]) == 2
    assert "surfaces.vtu not found" in capsys.readouterr().err
