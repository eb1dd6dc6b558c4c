"""Shared fixtures: meshed demo models, computed once per session; tests that use them are marked ``slow``.

``slow`` marks every test that runs the pipeline (``foldmesh.mesh``, the CLI's
``mesh``, ``demo``, ``batch`` or ``compare``), directly or through a fixture:
the session fixtures below are handled here, other tests carry the mark
themselves (``pytestmark`` for modules that are end-to-end throughout).
``pytest -m "not slow"`` is the quick unit run; plain ``pytest`` (and
``./run.sh test``) runs everything.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from helpers import UTM

# Under CI the property tests draw the same examples on every run (a failure found once is found again, and a
# submission never fails on a draw no one can reproduce); locally they explore new examples each run.
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


#: Fixtures of this file that run the pipeline (directly or through another one).
MESHING_FIXTURES = frozenset({"demo", "demo_utm", "demo_written", "single_horizon", "compared"})


def pytest_collection_modifyitems(config, items):
    for item in items:
        if MESHING_FIXTURES.intersection(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


def mesh(model):
    """Run the whole pipeline (imported here so that unit tests do not need the pipeline to import)."""
    from foldmesh.pipeline import mesh as run

    return run(model)


@pytest.fixture(scope="session")
def demo():
    """The demo model at refine length 100 m, its analytic truth and its mesh."""
    from foldmesh.datasets import demo_model

    model, truth = demo_model(refine_length=100.0)
    return model, truth, mesh(model)


@pytest.fixture(scope="session")
def demo_utm(demo):
    """The same demo shifted to UTM coordinates."""
    model, truth, _ = demo
    shifted = model.shifted(UTM)
    return shifted, mesh(shifted)


@pytest.fixture(scope="session")
def demo_written(demo, tmp_path_factory):
    """The demo written to disk: (folder, result)."""
    _, _, result = demo
    out = tmp_path_factory.mktemp("demo_out")
    result.write(out)
    return out, result


@pytest.fixture(scope="session")
def single_horizon():
    """A small box cut by one anticlinal horizon, no fault."""
    from foldmesh.datasets import Horizon, layered_model

    horizon = Horizon("H1", -500.0, 100.0, 20.0, 1000.0, 1000.0, 1500.0)
    model, truth = layered_model(horizons=(horizon,), fault=None, refine_length=150.0, points_per_surface=800)
    return model, truth, mesh(model)
