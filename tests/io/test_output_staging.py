"""The output folder: checked before meshing, one run's files only, stale staging of dead runs removed."""

from __future__ import annotations

import json
import os
import socket

import pytest

from foldmesh.errors import InputError
from foldmesh.io.output import (RUN_OUTPUTS, check_output_folder, clean_stale, move_into_place,
                                staging_folder)


def _dead_pid() -> int:
    pid = 2**22 - 1
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return pid
        except PermissionError:
            pass
        pid -= 1


def _stage(folder, name, owner):
    staging = folder / name
    staging.mkdir(parents=True)
    (staging / ".owner.json").write_text(json.dumps(owner))
    return staging


def test_an_existing_file_or_a_path_below_a_file_is_refused(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="is an existing file, not a folder"):
        check_output_folder(tmp_path / "f")
    with pytest.raises(InputError, match="is a file, not a folder"):
        check_output_folder(tmp_path / "f" / "a" / "b")
    assert check_output_folder(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"


def test_staging_of_a_dead_run_is_removed_and_a_live_one_kept(tmp_path):
    host = socket.gethostname()
    dead = _stage(tmp_path, ".foldmesh-dead", {"pid": _dead_pid(), "start": "1", "host": host})
    live = _stage(tmp_path, ".foldmesh-live", {"pid": os.getpid(), "start": None, "host": host})
    reused = _stage(tmp_path, ".foldmesh-reused", {"pid": os.getpid(), "start": "-1", "host": host})
    (dead / "mesh.vtu").write_text("partial")
    removed = clean_stale(tmp_path)
    assert sorted(p.name for p in removed) == [".foldmesh-dead", ".foldmesh-reused"] or not os.path.exists("/proc")
    assert live.exists() and not dead.exists()
    assert not (tmp_path / "mesh.vtu").exists()  # a dead run that had not begun its switch moves nothing


def test_a_dead_runs_interrupted_switch_is_finished(tmp_path):
    staging = _stage(tmp_path, ".foldmesh-dead", {"pid": _dead_pid(), "start": "1", "host": socket.gethostname()})
    for name in ("mesh.vtu", "summary.json"):
        (staging / name).write_text("new")
    (staging / ".commit.json").write_text(json.dumps({"tops": ["mesh.vtu", "summary.json", "surfaces.vtu"],
                                                      "stale": ["report.html"]}))
    (tmp_path / "surfaces.vtu").write_text("new")  # moved before the run died
    (tmp_path / "report.html").write_text("old")
    clean_stale(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh.vtu", "summary.json", "surfaces.vtu"]
    assert all((tmp_path / n).read_text() == "new" for n in ("mesh.vtu", "summary.json", "surfaces.vtu"))


def test_a_new_run_removes_every_older_output_it_does_not_write(tmp_path):
    for name in ("report.html", "compare.json", "mesh.exo"):
        (tmp_path / name).write_text("old")
    (tmp_path / "tetgen").mkdir()
    (tmp_path / "notes.txt").write_text("the user's")
    with staging_folder(tmp_path) as staging:
        (staging / "mesh.vtu").write_text("new")
        move_into_place(staging, tmp_path, ["mesh.vtu"], stale=RUN_OUTPUTS)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh.vtu", "notes.txt"]


def test_the_staging_folder_is_gone_after_a_failure(tmp_path):
    with pytest.raises(RuntimeError):
        with staging_folder(tmp_path) as staging:
            (staging / "mesh.vtu").write_text("partial")
            raise RuntimeError("writer failed")
    assert list(tmp_path.iterdir()) == []
