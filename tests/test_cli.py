"""The command line: demo output files, one clear error line for bad input with no output files, and one line
naming an internal error (traceback in a file) for a bug."""

from __future__ import annotations

import json
import re
import tempfile
from pathlib import Path

import meshio
import numpy as np
import pytest

from foldmesh import cli
from foldmesh.cli import main
from foldmesh.geometry.quality import radius_edge_ratio

BOX = "[0, 0, -1000, 2000, 1500, 0]"


def _cloud(n=400, seed=1):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * [2000, 1500]
    return np.column_stack([xy, -500 + 0.05 * xy[:, 0] + rng.normal(0, 1, n)])


def _write_model(tmp_path, *, rows=None, source="top.xyz", extra="", box=BOX):
    rows = _cloud() if rows is None else rows
    if isinstance(rows, str):
        (tmp_path / "top.xyz").write_text(rows)
    else:
        np.savetxt(tmp_path / "top.xyz", rows, header="x y z", comments="")
    path = tmp_path / "model.toml"
    path.write_text(f"""
[model]
name = "bad"
[domain]
box = {box}
[mesh]
refine_length = 200.0
{extra}
[[surface]]
name = "top"
source = "{source}"
[[unit]]
name = "below"
material_id = 1
seed = [1000, 750, -900]
""")
    return path


def _run_bad(tmp_path, capsys, model, match):
    out = tmp_path / "out"
    code = main(["mesh", str(model), "-o", str(out), "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("foldmesh: error:"), err
    assert match in err[0], err[0]
    assert not out.exists() or not any(out.rglob("*")), list(out.rglob("*"))
    return err[0]


def test_missing_file(tmp_path, capsys):
    model = _write_model(tmp_path, source="nope.xyz")
    _run_bad(tmp_path, capsys, model, "'nope.xyz' not found")


def test_missing_model_file(tmp_path, capsys):
    _run_bad(tmp_path, capsys, tmp_path / "none.toml", "does not exist")


def test_unknown_key_lists_the_allowed_ones(tmp_path, capsys):
    model = _write_model(tmp_path, extra="refine = 3.0")
    line = _run_bad(tmp_path, capsys, model, "unknown key(s) ['refine']")
    assert "refine_length" in line and "max_radius_edge" in line


@pytest.mark.slow
def test_too_few_points(tmp_path, capsys):
    model = _write_model(tmp_path, rows="x y z\n0 0 -500\n10 0 -500\n")
    _run_bad(tmp_path, capsys, model, "2")


@pytest.mark.slow
def test_nan_rows(tmp_path, capsys):
    rows = "x y z\n" + "\n".join(f"{x} {y} -500" for x, y in _cloud(20)[:, :2]) + "\n5 5 nan\n"
    model = _write_model(tmp_path, rows=rows)
    _run_bad(tmp_path, capsys, model, "line 22")


@pytest.mark.slow
def test_duplicate_points_that_leave_too_few(tmp_path, capsys):
    rows = np.array([[0.0, 0.0, -500.0], [2000.0, 1500.0, -480.0]] * 30)
    rows[::2, 2] += np.linspace(0, 1, 30)  # same x, y, different z
    model = _write_model(tmp_path, rows=rows)
    _run_bad(tmp_path, capsys, model, "after merging duplicates")


@pytest.mark.slow
def test_surface_outside_the_domain(tmp_path, capsys):
    rows = _cloud() + [0, 0, 5000]
    model = _write_model(tmp_path, rows=rows)
    _run_bad(tmp_path, capsys, model, "entirely outside the domain")


def test_wrong_type(tmp_path, capsys):
    model = _write_model(tmp_path, extra='min_angle = "steep"')
    _run_bad(tmp_path, capsys, model, "[mesh] min_angle = 'steep': must be a number, not str")


def test_refine_length_override_is_checked_by_the_model(tmp_path, capsys):
    model = _write_model(tmp_path)
    out = tmp_path / "out"
    for command in (["mesh", str(model)], ["compare", str(model)]):
        assert main([*command, "-o", str(out), "-q", "--refine-length", "0"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == ["foldmesh: error: [mesh] refine_length = 0.0: must be a positive length (model units)"], err
        assert not out.exists()


def test_unknown_format_flag_lists_the_formats(tmp_path, capsys):
    model = _write_model(tmp_path)
    assert main(["mesh", str(model), "-o", str(tmp_path / "out"), "-q", "--format", "exodus,nastran"]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith("foldmesh: error: --format: ['nastran'] are not available; choose from ['vtu', 'exodus'")


# --- unexpected exceptions: one line, a traceback file, distinct exit codes ----------------------------------


def _failing(monkeypatch, tmp_path, exc: BaseException):
    """Make ``foldmesh info`` raise ``exc``; tracebacks go to ``tmp_path``."""

    def handler(args):
        raise exc

    monkeypatch.setitem(cli.COMMANDS, "info", (cli.add_info_args, handler, "raises"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))


def test_an_unexpected_exception_is_one_line_naming_the_traceback_file(monkeypatch, tmp_path, capsys):
    _failing(monkeypatch, tmp_path, ZeroDivisionError("boom\non two lines"))
    code = main(["info", "anything.xyz"])
    out, err = capsys.readouterr()
    assert code == 3 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    found = re.fullmatch(r"foldmesh: internal error: ZeroDivisionError: boom on two lines "
                         r"\(traceback written to (.+foldmesh-traceback-\d{8}-\d{6}-.*\.txt); please report it\)",
                         lines[0])
    assert found, lines[0]
    path = Path(found.group(1))
    assert path.parent == tmp_path
    text = path.read_text()
    assert "Traceback (most recent call last)" in text and "ZeroDivisionError: boom" in text
    assert "command: foldmesh info anything.xyz" in text and "foldmesh 0." in text
    assert "Traceback" not in err


def test_an_unwritable_traceback_still_gives_one_line(monkeypatch, tmp_path, capsys):
    _failing(monkeypatch, tmp_path, KeyError("surface"))

    def refuse(*args, **kwargs):
        raise PermissionError("read-only")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    assert main(["info", "x.xyz"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["foldmesh: internal error: KeyError: 'surface' (traceback not written: read-only; "
                   "please report it)"], err


def test_ctrl_c_is_one_line_and_exit_code_130(monkeypatch, tmp_path, capsys):
    _failing(monkeypatch, tmp_path, KeyboardInterrupt())
    assert main(["info", "x.xyz"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["foldmesh: interrupted"]
    assert not list(tmp_path.glob("foldmesh-traceback-*"))


def test_a_file_system_error_is_a_user_error_not_a_bug(monkeypatch, tmp_path, capsys):
    _failing(monkeypatch, tmp_path, PermissionError(13, "Permission denied", "/out/mesh.vtu"))
    assert main(["info", "x.xyz"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "foldmesh: error: [Errno 13] Permission denied: '/out/mesh.vtu'"]
    assert not list(tmp_path.glob("foldmesh-traceback-*"))


def _crossing_model(tmp_path, column: str = ""):
    rng = np.random.default_rng(3)
    west = rng.random((300, 2)) * [1000, 1500]
    east = rng.random((300, 2)) * [1000, 1500] + [1000, 0]
    np.savetxt(tmp_path / "a.xyz", np.column_stack([west, -500 + 0.4 * (west[:, 0] - 1000)]))
    np.savetxt(tmp_path / "b.xyz", np.column_stack([east, np.full(300, -400.0)]))
    model = tmp_path / "model.toml"
    model.write_text(f"""
[domain]
box = {BOX}
[mesh]
refine_length = 200.0
[[surface]]
name = "steep"
source = "a.xyz"
[[surface]]
name = "flat"
source = "b.xyz"
{column}""")
    return model


@pytest.mark.slow
def test_horizons_crossing_in_a_data_gap_are_named_when_crossings_are_refused(tmp_path, capsys):
    model = _crossing_model(tmp_path, '[stratigraphy]\non_crossing = "error"\n')
    line = _run_bad(tmp_path, capsys, model, "cross inside the domain")
    assert "'steep'" in line and "'flat'" in line


@pytest.mark.slow
def test_horizons_crossing_in_a_data_gap_are_resolved_by_default_with_a_warning(tmp_path, capsys):
    model = _crossing_model(tmp_path)
    assert main(["mesh", str(model), "-o", str(tmp_path / "out"), "-q"]) == 0
    err = capsys.readouterr().err
    # The flat horizon's data lie where the steep one's extension rises above it: the steep one ends below it.
    assert "horizons 'steep' and 'flat' would cross inside the domain" in err and "m²" in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["stratigraphy"]["order"] == ["flat", "steep"]
    (change,) = summary["stratigraphy"]["changes"]
    assert (change["horizon"], change["against"]) == ("steep", "flat")
    assert change["extent"][0][0] == pytest.approx(1250.0, abs=100.0)  # they cross at x = 1250


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_demo")
    code = main(["demo", "-o", str(out), "-q", "--refine-length", "150", "--points", "800"])
    return code, out


@pytest.mark.slow
def test_demo_writes_the_three_files(demo_run):
    code, out = demo_run
    assert code == 0
    for name in ("mesh.vtu", "surfaces.vtu", "summary.json"):
        assert (out / name).is_file()
    assert not list(out.glob(".foldmesh-*"))


@pytest.mark.slow
def test_demo_files_carry_the_contract_arrays(demo_run):
    _, out = demo_run
    volume = meshio.read(out / "mesh.vtu")
    surfaces = meshio.read(out / "surfaces.vtu")
    summary = json.loads((out / "summary.json").read_text())
    material_ids = volume.cell_data["MaterialIDs"][0]
    assert material_ids.dtype == np.int32
    assert len(material_ids) == summary["counts"]["tets"]
    markers = surfaces.cell_data["FacetMarkers"][0]
    assert markers.dtype == np.int32
    assert set(np.unique(markers).tolist()) == {s["marker"] for s in summary["surfaces"]}
    bulk = surfaces.cell_data["bulk_element_ids"][0].astype(np.int64)
    tets = volume.cells_dict["tetra"]
    faces = surfaces.cells_dict["triangle"]
    # Each marked triangle's vertices are vertices of its bulk tetrahedron.
    assert all(set(f) <= set(t) for f, t in zip(faces.tolist(), tets[bulk].tolist()))
    assert summary["foldmesh_version"]
    assert set(summary["timings_s"]) >= {"load", "intersect", "volume"}


@pytest.mark.slow
def test_progress_goes_to_stderr_and_results_to_stdout(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "50")  # narrower than the longest line: nothing may wrap mid-phrase
    model = _write_model(tmp_path)
    out_dir = tmp_path / "a_rather_long_output_folder_name_to_pass_fifty_columns"
    code = main(["mesh", str(model), "-o", str(out_dir)])
    out, err = capsys.readouterr()
    assert code == 0
    for stage in ("load", "intersect", "conform", "volume"):
        assert f"{stage}:" in err and f"{stage}:" not in out
    assert "done volume in" in err
    lines = out.splitlines()
    summary = json.loads((out_dir / "summary.json").read_text())
    assert lines[0] == (f"{summary['counts']['tets']} tetrahedra, {summary['counts']['points']} nodes, "
                        f"{summary['counts']['compartments']} compartments, {summary['counts']['faces']} marked faces")
    wrote = [line.removeprefix("wrote ") for line in lines if line.startswith("wrote ")]
    assert wrote == [str(out_dir / f) for f in summary["files"]]
    assert lines[-1] == f"report: foldmesh report {out_dir}   (or `foldmesh view {out_dir}` to write and open it)"
    assert any(line.startswith("radius-edge ratio max ") and line.endswith(" s") for line in lines)
    # The model leaves the space above its horizon unseeded: that warning is on stderr, in one line.
    warning = [line for line in err.splitlines() if line.startswith("warning: ")]
    # Then one line per quality bound missed: none by default (the radius-edge bound is 2, not TetGen's 1.2).
    assert warning == [f"warning: {w}" for w in summary["warnings"] + cli.bound_warnings(summary)]
    assert "unit_2, bounded by" in warning[0] and not any("radius-edge" in w for w in warning)
    assert summary["quality"]["bounds_met"]["max_radius_edge"]["bound"] == 2.0
    # -q silences the progress only: the results and the warning are still printed.
    assert main(["mesh", str(model), "-o", str(out_dir), "-q"]) == 0
    quiet_out, quiet_err = capsys.readouterr()
    assert quiet_err.splitlines() == warning and quiet_out.splitlines()[-1] == lines[-1]


@pytest.mark.slow
def test_names_are_field_data(demo_run):
    _, out = demo_run
    volume = meshio.read(out / "mesh.vtu")
    surfaces = meshio.read(out / "surfaces.vtu")
    summary = json.loads((out / "summary.json").read_text())
    for m in summary["materials"]:
        assert volume.field_data[f"Material:{m['name']}"].tolist() == [m["material_id"]]
    for s in summary["surfaces"]:
        assert surfaces.field_data[f"Surface:{s['name']}"].tolist() == [s["marker"]]


def test_bound_warnings_name_each_missed_bound():
    met = {"bound": 10.0, "worst": 12.0, "beyond": 0, "met": True}
    missed = {"bound": 1.2, "worst": 1.99, "beyond": 431, "met": False}
    summary = {"quality": {"bounds_met": {"min_dihedral_deg": met, "max_radius_edge": missed, "all_met": False}}}
    assert cli.bound_warnings(summary) == ["max radius-edge ratio bound 1.2 missed: worst 1.99, 431 tetrahedra above "
                                           "it (summary.json quality.bounds_met)"]
    both = {"quality": {"bounds_met": {"min_dihedral_deg": {**met, "worst": 4.2, "beyond": 3, "met": False},
                                       "max_radius_edge": missed, "all_met": False}}}
    assert [line.split(" bound")[0] for line in cli.bound_warnings(both)] == ["min dihedral angle",
                                                                              "max radius-edge ratio"]
    assert cli.bound_warnings({"quality": {}}) == []


@pytest.mark.slow
def test_a_radius_edge_bound_below_what_the_mesh_reaches_is_reported_missed(tmp_path, capsys):
    """--radius-edge-bound 1.5 on the demo: the optimisation aims at it but misses it next to the surfaces;
    summary.json's bounds_met reports the bound used and how many tets are above it, and the CLI warns with the
    count.  (The default run has no radius-edge warning: test_progress_goes_to_stderr_and_results_to_stdout.)"""
    out = tmp_path / "out"
    demo = ["demo", "-q", "--refine-length", "150", "--points", "800"]
    assert main([*demo, "-o", str(out), "--radius-edge-bound", "1.5"]) == 0
    _, err = capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    ratio = radius_edge_ratio(*_mesh_arrays(out / "mesh.vtu"))
    bound = summary["quality"]["bounds_met"]["max_radius_edge"]
    assert summary["model"]["mesh"]["radius_edge_bound"] == 1.5 and bound["bound"] == 1.5
    assert bound["beyond"] == int((ratio > 1.5).sum()) > 0 and not bound["met"]
    assert bound["worst"] == pytest.approx(ratio.max(), rel=1e-9)
    assert (f"warning: max radius-edge ratio bound 1.5 missed: worst {bound['worst']:.3g}, {bound['beyond']} "
            "tetrahedra above it") in err
    # Below TetGen's own target it is refused with the fix named, before any meshing.
    assert main([*demo, "-o", str(tmp_path / "out2"), "--radius-edge-bound", "1.1"]) == 2
    assert "radius_edge_bound = 1.1: must be finite, above 0.62 and at least max_radius_edge = 1.2" in \
        capsys.readouterr().err


def _mesh_arrays(path):
    mesh = meshio.read(path)
    return mesh.points, mesh.cells_dict["tetra"].astype(np.int64)


def test_unknown_optimize_value_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["mesh", str(_write_model(tmp_path)), "-o", str(tmp_path / "out"), "--optimize", "fast"])
    assert exc.value.code == 2 and "--optimize" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
