"""``foldmesh batch`` end to end on a real Dask cluster (a scheduler and two workers on 127.0.0.1) and a LocalCluster.

The processes are started on free ports and stopped by their PIDs when the
module's tests are done; every wait is bounded.
"""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from foldmesh.cli import main

pytestmark = pytest.mark.slow  # every test here runs the pipeline

STARTUP_TIMEOUT = 60.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(processes) -> None:
    for proc in processes:
        if proc.poll() is None:
            proc.terminate()
    for proc in processes:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


def _dask(*args) -> list[str]:
    """The ``dask`` command of this interpreter's environment."""
    script = Path(sys.executable).with_name("dask")
    return [str(script), *args] if script.exists() else [shutil.which("dask") or "dask", *args]


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """``tcp://127.0.0.1:PORT`` of a running ``dask scheduler`` with two ``dask worker`` processes."""
    from distributed import Client

    logs = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    processes = []
    try:
        processes.append(subprocess.Popen(_dask("scheduler", "--host", "127.0.0.1", "--port", str(port),
                                                "--no-dashboard", "--dashboard-address", "127.0.0.1:0"),
                                          cwd=logs, stdout=open(logs / "scheduler.log", "w"),
                                          stderr=subprocess.STDOUT))
        for k in range(2):
            processes.append(subprocess.Popen(
                _dask("worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny", "--no-dashboard",
                      "--name", f"w{k}"), cwd=logs, stdout=open(logs / f"worker{k}.log", "w"),
                stderr=subprocess.STDOUT))
        with Client(address, timeout=STARTUP_TIMEOUT) as client:
            client.wait_for_workers(2, timeout=STARTUP_TIMEOUT)
        yield address
    finally:
        _stop(processes)


def _models(root: Path) -> list[Path]:
    """Three small one-horizon models (an uncertain horizon each) and a model whose units share a compartment."""
    from foldmesh.datasets import Horizon, layered_model, write_model

    paths = []
    for k, amplitude in enumerate((60.0, 90.0, 120.0)):
        horizon = Horizon("H1", -500.0, amplitude, 20.0, 1000.0, 1000.0, 1500.0)
        model, _ = layered_model(horizons=(horizon,), fault=None, refine_length=200.0, points_per_surface=500)
        surfaces = tuple(replace(s, depth_sigma=15.0, correlation_length=400.0) for s in model.surfaces)
        paths.append(write_model(replace(model, name=f"m{k}", surfaces=surfaces), root / f"m{k}"))
    broken = root / "m1" / "broken.toml"  # meshes, then fails on the worker: both seeds in one compartment
    text = paths[1].read_text().replace('name = "m1"', 'name = "broken"')
    broken.write_text(text.rsplit("seeds = ", 1)[0] + "seeds = [[1000.0, 750.0, -900.0]]\n")  # Upper's seed below
    return paths + [broken]


def _vtu(folder: Path) -> bytes:
    return (folder / "mesh.vtu").read_bytes()


def test_batch_on_a_running_cluster_matches_foldmesh_mesh_and_resumes(scheduler, tmp_path):
    models = _models(tmp_path / "models")
    out = tmp_path / "out"
    assert main(["batch", *map(str, models), "-o", str(out), "--scheduler", scheduler, "-q"]) == 1
    batch = json.loads((out / "batch.json").read_text())
    assert batch["scheduler"] == scheduler and batch["workers"] == 2
    assert batch["counts"] == {"ok": 3, "error": 1, "skipped": 0}
    records = {r["name"]: r for r in batch["tasks"]}
    assert list(records) == ["m0", "m1", "m2", "broken"]
    assert records["broken"]["status"] == "error" and "same compartment" in records["broken"]["error"]
    assert not (out / "broken").exists()
    for name, path in zip(["m0", "m1", "m2"], models):
        record = records[name]
        assert record["status"] == "ok" and record["model_file"] == str(path) and record["seconds"] > 0
        assert record["worker"].startswith("tcp://127.0.0.1:")
        single = tmp_path / "single" / name
        assert main(["mesh", str(path), "-o", str(single), "-q"]) == 0
        assert _vtu(out / name) == _vtu(single)  # same bytes as foldmesh mesh
        assert (out / name / "surfaces.vtu").read_bytes() == (single / "surfaces.vtu").read_bytes()
        summary = json.loads((out / name / "summary.json").read_text())
        assert record["tets"] == summary["counts"]["tets"] > 1000
        assert summary["model_hash"] == json.loads((single / "summary.json").read_text())["model_hash"]
    assert len({r["worker"] for r in records.values() if r["status"] == "ok"}) >= 1
    stamps = {name: (out / name / "mesh.vtu").stat().st_mtime_ns for name in ("m0", "m1", "m2")}

    # Rerun: the three finished tasks are skipped (their files untouched), the broken one fails again.
    assert main(["batch", *map(str, models), "-o", str(out), "--scheduler", scheduler, "-q"]) == 1
    again = json.loads((out / "batch.json").read_text())
    assert [r["status"] for r in again["tasks"]] == ["skipped", "skipped", "skipped", "error"]
    assert [r["tets"] for r in again["tasks"][:3]] == [records[n]["tets"] for n in ("m0", "m1", "m2")]
    assert {name: (out / name / "mesh.vtu").stat().st_mtime_ns for name in stamps} == stamps
    # A changed model is meshed again.
    models[0].write_text(models[0].read_text().replace("refine_length = 200.0", "refine_length = 190.0"))
    assert main(["batch", str(models[0]), "-o", str(out), "--scheduler", scheduler, "-q"]) == 0
    assert json.loads((out / "batch.json").read_text())["tasks"][0]["status"] == "ok"


def test_realizations_are_reproducible_on_any_worker(scheduler, tmp_path):
    (model, *_) = _models(tmp_path / "models")
    runs = []
    for root in ("first", "second"):
        out = tmp_path / root
        assert main(["batch", str(model), "-o", str(out), "--scheduler", scheduler, "--realizations", "2",
                     "--seed", "7", "-q"]) == 0
        runs.append(json.loads((out / "batch.json").read_text()))
    names = ["m0_r0", "m0_r1"]
    assert [r["name"] for r in runs[0]["tasks"]] == names
    for name in names:
        assert _vtu(tmp_path / "first" / name) == _vtu(tmp_path / "second" / name)
        summary = json.loads((tmp_path / "first" / name / "summary.json").read_text())
        assert summary["model"]["realization"] == {"seed": 7, "index": int(name[-1])}
    assert _vtu(tmp_path / "first" / names[0]) != _vtu(tmp_path / "first" / names[1])  # each its own surface
    (spread,) = runs[0]["realizations"]
    assert spread["group"] == "m0" and spread["seed"] == 7 and spread["realizations"] == 2
    lower = next(u for u in spread["units"] if u["name"] == "Lower")
    volumes = [r["volumes"]["Lower"] for r in runs[0]["tasks"]]
    assert lower["n"] == 2 and lower["min"] == min(volumes) and lower["max"] == max(volumes)
    assert 0 < lower["std"] < 0.1 * lower["mean"]
    assert runs[0]["realizations"] == runs[1]["realizations"]


def test_a_local_cluster_runs_the_batch_and_reports_a_missing_scheduler(tmp_path, capsys, monkeypatch):
    from foldmesh.batch import plan_tasks, run_batch
    from foldmesh.batch import run as batch_run

    (model, *_) = _models(tmp_path / "models")
    data = run_batch(plan_tasks([model], sweeps=[("refine_length", [250.0, 200.0])]), tmp_path / "out", workers=2,
                     timeout=600)
    assert data["workers"] == 2 and data["scheduler"].startswith("tcp://127.0.0.1:")
    assert [(r["name"], r["status"]) for r in data["tasks"]] == [("m0_refine_length-250", "ok"),
                                                                 ("m0_refine_length-200", "ok")]
    tets = [r["tets"] for r in data["tasks"]]
    assert tets[0] < tets[1]  # the finer sweep value gives more tetrahedra
    summary = json.loads((tmp_path / "out" / "m0_refine_length-250" / "summary.json").read_text())
    assert summary["model"]["mesh"]["refine_length"] == 250.0
    port = _free_port()  # nothing listens there
    monkeypatch.setattr(batch_run, "CONNECT_TIMEOUT", 3.0)
    start = time.monotonic()
    assert main(["batch", str(model), "-o", str(tmp_path / "x"), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    assert time.monotonic() - start < 60
    assert "no Dask scheduler answered" in capsys.readouterr().err
