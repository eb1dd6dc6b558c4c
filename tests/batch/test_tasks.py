"""Planning a batch: sweeps, realizations, task names, the spread of unit volumes (no Dask, no meshing)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from foldmesh.batch import Task, parse_sweep, plan_tasks, realization_spread, run_task
from foldmesh.errors import InputError
from foldmesh.model import Realization


def write_model(folder: Path, name: str, *, sigma: bool = True, refine: float = 200.0) -> Path:
    """A one-horizon model file (not meshed here)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "top.xyz").write_text("0 0 -500\n1000 0 -510\n0 1000 -490\n1000 1000 -505\n500 500 -480\n")
    extra = "depth_sigma = 10.0\ncorrelation_length = 300.0\n" if sigma else ""
    path = folder / "model.toml"
    path.write_text(f'[model]\nname = "{name}"\n[domain]\nbox = [0, 0, -1000, 1000, 1000, 0]\n'
                    f'[mesh]\nrefine_length = {refine}\n[[surface]]\nname = "top"\nsource = "top.xyz"\n{extra}')
    return path


@pytest.mark.parametrize("text, expected", [
    ("mesh.refine_length=100,70,50", ("refine_length", [100, 70, 50])),
    ("refine_length = 62.5, 40", ("refine_length", [62.5, 40])),
    ("mesh.preserve_surfaces=true,false", ("preserve_surfaces", [True, False])),
    ("mesh.mesher=tetgen,tetwild", ("mesher", ["tetgen", "tetwild"])),
])
def test_sweeps_are_parsed_as_toml_values(text, expected):
    assert parse_sweep(text) == expected


@pytest.mark.parametrize("text, match", [
    ("mesh.refine=1,2", r"--sweep 'mesh.refine=1,2': give mesh.KEY=V1,V2,... with KEY one of \['refine_length'"),
    ("refine_length", "give mesh.KEY=V1,V2"),
    ("mesh.refine_length=,", "no values after '='"),
])
def test_bad_sweeps_say_what_is_expected(text, match):
    with pytest.raises(InputError, match=match):
        parse_sweep(text)


def test_tasks_are_models_times_sweeps_times_realizations(tmp_path):
    a, b = write_model(tmp_path / "a", "alpha"), write_model(tmp_path / "b", "beta")
    tasks = plan_tasks([a, b], sweeps=[parse_sweep("mesh.refine_length=100,62.5"), parse_sweep("min_angle=20,25")],
                       realizations=2, seed=9)
    assert len(tasks) == 2 * 2 * 2 * 2
    assert tasks[0] == Task("alpha_refine_length-100_min_angle-20_r0", a, (("refine_length", 100), ("min_angle", 20)),
                            Realization(9, 0), "alpha_refine_length-100_min_angle-20")
    assert tasks[-1].name == "beta_refine_length-62.5_min_angle-25_r1"
    assert len({t.name for t in tasks}) == len(tasks) and len({t.group for t in tasks}) == 8
    plain = plan_tasks([a])
    assert [(t.name, t.mesh, t.realization) for t in plain] == [("alpha", (), None)]


def test_planning_refuses_what_cannot_run_and_keeps_a_broken_file_as_a_failed_task(tmp_path):
    good = write_model(tmp_path / "a", "alpha")
    with pytest.raises(InputError, match="two tasks would write 'alpha'"):
        plan_tasks([good, write_model(tmp_path / "b", "alpha")])
    with pytest.raises(InputError, match=r"--sweep for .*refine_length = -5: must be a positive length"):
        plan_tasks([good], sweeps=[parse_sweep("mesh.refine_length=-5")])
    with pytest.raises(InputError, match="--realizations needs a \\[\\[surface\\]\\] with depth_sigma"):
        plan_tasks([write_model(tmp_path / "c", "gamma", sigma=False)], realizations=3)
    broken = tmp_path / "d" / "broken.toml"
    broken.parent.mkdir()
    broken.write_text("[model\n")
    tasks = plan_tasks([good, broken])
    assert [t.name for t in tasks] == ["alpha", "broken"]
    assert tasks[1].error.startswith(f"{broken}: not a valid TOML file")
    record = run_task(tasks[1], tmp_path / "out")
    assert record["status"] == "error" and "not a valid TOML file" in record["error"] and "\n" not in record["error"]
    assert not (tmp_path / "out" / "broken").exists()


def test_spread_of_unit_volumes_over_the_finished_realizations():
    tasks = [Task(f"m_r{k}", Path("m.toml"), (), Realization(4, k), "m") for k in range(4)]
    volumes = [{"A": 10.0, "B": 5.0}, {"A": 12.0, "B": 4.0}, {"A": 11.0, "B": 6.0}, {}]
    records = [{"group": "m", "status": s, "volumes": v} for s, v in zip(["ok", "skipped", "ok", "error"], volumes)]
    (spread,) = realization_spread(records, tasks)
    assert spread["group"] == "m" and spread["seed"] == 4 and spread["realizations"] == 3
    a, b = spread["units"]
    assert a == {"name": "A", "n": 3, "mean": 11.0, "std": 1.0, "min": 10.0, "max": 12.0}
    assert b["name"] == "B" and b["mean"] == 5.0 and np.isclose(b["std"], 1.0)
    assert realization_spread(records, [Task("m", Path("m.toml"))]) == []  # no realizations: no table


@pytest.mark.parametrize("extra, match", [
    (["--workers", "0"], "--workers 0: must be at least 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers applies to the local cluster only"),
    (["--sweep", "mesh.nope=1"], "--sweep 'mesh.nope=1': give mesh.KEY=V1,V2"),
    (["--realizations", "-1"], "--realizations -1: must be 0"),
    (["--seed", "-3"], "--seed -3: must be an integer >= 0"),
])
def test_bad_batch_options_are_one_error_line_before_any_cluster_starts(tmp_path, capsys, extra, match):
    from foldmesh.cli import main

    model = write_model(tmp_path / "a", "alpha")
    assert main(["batch", str(model), "-o", str(tmp_path / "out"), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("foldmesh: error: ") and match in err[0]
    assert not (tmp_path / "out").exists()
