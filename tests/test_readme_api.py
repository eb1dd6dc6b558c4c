"""The README's Python examples, run as they are written (a model file of the demo; an in-memory model)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # end-to-end: the examples run the pipeline

README = Path(__file__).resolve().parent.parent / "README.md"


def snippets() -> list[str]:
    text = README.read_text()
    section = text[text.index("## Python\n"):text.index("Batch meshing:")]
    found = re.findall(r"```python\n(.*?)```", section, re.DOTALL)
    assert len(found) == 2, "the README's Python section lost an example"
    return found


def test_readme_model_file_example(tmp_path, monkeypatch, capsys):
    from dataclasses import replace

    from foldmesh.datasets import demo_model, write_model

    model, _ = demo_model(refine_length=250.0, points_per_surface=600)
    folder = write_model(replace(model, export=("vtu", "gmsh")), tmp_path / "model").parent
    monkeypatch.chdir(folder)
    exec(compile(snippets()[0], "README.md", "exec"), {"__name__": "readme"})
    lines = capsys.readouterr().out.splitlines()
    stages = [line.split(":")[0] for line in lines[:-1]]
    # Each stage once when it starts (compile only on a first run), then news from inside it (TetGen's phases).
    assert [s for s in dict.fromkeys(stages) if s != "compile"] == ["load", "estimate", "surfaces", "intersect", "conform",
                                                                     "assemble", "volume", "optimize", "regions",
                                                                     "quality"]
    assert any(line.startswith("volume: TetGen: refining mesh (") for line in lines)
    summary = json.loads((folder / "out" / "summary.json").read_text())
    # The model's [export] formats were honoured without formats=.
    assert (folder / "out" / "mesh.msh").is_file() and summary["export"]["formats"] == ["vtu", "gmsh"]
    assert lines[-1] == f"{summary['counts']['tets']} tetrahedra; wrote {len(summary['files'])} files"


def test_readme_in_memory_example(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    scope = {"__name__": "readme"}
    exec(compile(snippets()[1], "README.md", "exec"), scope)
    result = scope["result"]
    summary = json.loads((tmp_path / "out_memory" / "summary.json").read_text())
    assert {m["name"] for m in summary["materials"]} == {"cover", "base"}
    assert summary["total_volume"] == pytest.approx(1000 * 800 * 600, rel=1e-9)
    assert sorted(p.name for p in (tmp_path / "out_memory" / "ogs").iterdir()) == sorted(
        f"{n}.vtu" for n in result.surface_names.values())
