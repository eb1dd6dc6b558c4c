"""The demo through ``foldmesh compare``, shared by the comparison and the browser tests of the report."""

from __future__ import annotations

import json

import pytest

REFINE = 200.0  # coarse: TetWild takes ~8 s on the demo at this length, ~25 s at 100


@pytest.fixture(scope="session")
def compared(tmp_path_factory):
    """The demo meshed by `foldmesh compare`: (output folder, compare.json, analytic truth)."""
    from foldmesh.cli import main
    from foldmesh.datasets import demo_model, write_model

    root = tmp_path_factory.mktemp("compare")
    model, truth = demo_model(refine_length=REFINE)
    source = write_model(model, root / "model")
    out = root / "out"
    assert main(["compare", str(source), "-o", str(out), "-q"]) == 0
    return out, json.loads((out / "compare.json").read_text()), truth
