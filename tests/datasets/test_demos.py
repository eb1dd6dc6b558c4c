"""The demos' analytic truth: the quadrature behind unit volumes and surface areas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from foldmesh.datasets import demo_model
from foldmesh.datasets.demos import _integrate
from foldmesh.model import Box

BOX = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))


def test_the_quadrature_is_exact_on_polynomials_and_to_rounding_on_a_gaussian_bump():
    assert _integrate(BOX, lambda x, y: x**3 * y**2 + 1.0) == pytest.approx(2000.0**4 / 4 * 1500.0**3 / 3 + 3e6,
                                                                           rel=1e-13)
    width = 300.0  # a bump well inside the footprint: its integral is pi * width^2 (erf terms ~1)
    bump = _integrate(BOX, lambda x, y: np.exp(-((x - 1000.0) ** 2 + (y - 750.0) ** 2) / width**2))
    exact = math.pi * width**2 * math.erf(1000.0 / width) * math.erf(750.0 / width)
    assert bump == pytest.approx(exact, rel=1e-12)


def test_the_demo_units_fill_the_box():
    _, truth = demo_model()
    assert sum(truth.unit_volumes.values()) == pytest.approx(2000.0 * 1500.0 * 1000.0, rel=1e-13)
    assert truth.surface_areas["domain_zmax"] == 2000.0 * 1500.0
    assert all(truth.surface_areas[h.name] > 2000.0 * 1500.0 for h in truth.horizons)  # curved: above the plane
