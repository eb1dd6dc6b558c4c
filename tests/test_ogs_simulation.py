"""OpenGeoSys runs on the exported bundle: steady-state diffusion through a layered model, checked analytically.

Four flat layers with different diffusion coefficients, p = 1 on the top
(``ogs/domain_zmax.vtu``) and p = 0 on the bottom (``ogs/domain_zmin.vtu``):
the flux through the top is the series-resistance value A / sum(d_i / k_i),
and the pressure is piecewise linear in z.  This exercises MaterialIDs (a
wrong id gives a wrong coefficient), bulk_node_ids (Dirichlet values land
on the wrong nodes otherwise) and the surface-flux arrays.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import pyvista as pv

from foldmesh.cli import main
from foldmesh.datasets import Horizon, layered_model, write_model
from foldmesh.model import Box

pytestmark = pytest.mark.slow  # end-to-end: every test here runs the pipeline

BOX = Box((0.0, 0.0, -1000.0), (2000.0, 1500.0, 0.0))
DEPTHS = (-780.0, -520.0, -240.0)
#: Diffusion coefficient per unit, bottom to top.
COEFFICIENTS = {"Basement": 1.0, "Unit1": 4.0, "Unit2": 0.25, "Cover": 2.0}

MEDIUM = """
        <medium id="{id}"><properties>
            <property><name>diffusion</name><type>Constant</type><value>{k!r}</value></property>
            <property><name>reference_temperature</name><type>Constant</type><value>293.15</value></property>
        </properties></medium>"""

PROJECT = """<?xml version="1.0" encoding="ISO-8859-1"?>
<OpenGeoSysProject>
    <meshes>
        <mesh>{out}/mesh.vtu</mesh>
        <mesh>{out}/ogs/domain_zmax.vtu</mesh>
        <mesh>{out}/ogs/domain_zmin.vtu</mesh>
    </meshes>
    <processes>
        <process>
            <name>diffusion</name>
            <type>STEADY_STATE_DIFFUSION</type>
            <integration_order>2</integration_order>
            <process_variables><process_variable>pressure</process_variable></process_variables>
            <secondary_variables>
                <secondary_variable internal_name="darcy_velocity" output_name="v"/>
            </secondary_variables>
            <calculatesurfaceflux>
                <mesh>domain_zmax</mesh>
                <property_name>specific_flux</property_name>
            </calculatesurfaceflux>
        </process>
    </processes>
    <media>{media}
    </media>
    <time_loop>
        <processes>
            <process ref="diffusion">
                <nonlinear_solver>picard</nonlinear_solver>
                <convergence_criterion><type>DeltaX</type><norm_type>NORM2</norm_type><abstol>1e-12</abstol>
                </convergence_criterion>
                <time_discretization><type>BackwardEuler</type></time_discretization>
                <time_stepping><type>SingleStep</type></time_stepping>
            </process>
        </processes>
        <output>
            <type>VTK</type>
            <prefix>result_{{:meshname}}</prefix>
            <timesteps><pair><repeat>1</repeat><each_steps>1</each_steps></pair></timesteps>
            <variables><variable>pressure</variable><variable>specific_flux</variable></variables>
            <meshes><mesh>mesh</mesh><mesh>domain_zmax</mesh></meshes>
        </output>
    </time_loop>
    <parameters>
        <parameter><name>p0</name><type>Constant</type><value>0</value></parameter>
        <parameter><name>p_top</name><type>Constant</type><value>1</value></parameter>
        <parameter><name>p_bottom</name><type>Constant</type><value>0</value></parameter>
    </parameters>
    <process_variables>
        <process_variable>
            <name>pressure</name>
            <components>1</components>
            <order>1</order>
            <initial_condition>p0</initial_condition>
            <boundary_conditions>
                <boundary_condition><mesh>domain_zmax</mesh><type>Dirichlet</type><parameter>p_top</parameter>
                </boundary_condition>
                <boundary_condition><mesh>domain_zmin</mesh><type>Dirichlet</type><parameter>p_bottom</parameter>
                </boundary_condition>
            </boundary_conditions>
        </process_variable>
    </process_variables>
    <nonlinear_solvers>
        <nonlinear_solver><name>picard</name><type>Picard</type><max_iter>10</max_iter><linear_solver>lu</linear_solver>
        </nonlinear_solver>
    </nonlinear_solvers>
    <linear_solvers>
        <linear_solver><name>lu</name><eigen><solver_type>SparseLU</solver_type><scaling>true</scaling></eigen>
        </linear_solver>
    </linear_solvers>
</OpenGeoSysProject>
"""


def _ogs() -> str:
    path = Path(sys.executable).parent / "ogs"
    found = str(path) if path.exists() else shutil.which("ogs")
    if not found:
        pytest.fail("OpenGeoSys (`ogs`) not found: install the test extra (pip install -e '.[test]')")
    return found


@pytest.fixture(scope="module")
def simulation(tmp_path_factory):
    root = tmp_path_factory.mktemp("ogs")
    horizons = tuple(Horizon(f"H{k + 1}", z, 0.0, 0.0, 1000.0, 1000.0, 1500.0) for k, z in enumerate(DEPTHS))
    model, _ = layered_model(box=BOX, horizons=horizons, fault=None, refine_length=250.0, points_per_surface=300,
                             noise=0.0, name="flat_layers")
    source = write_model(model, root / "model")
    assert main(["mesh", str(source), "-o", str(root / "out"), "-q", "--format", "ogs"]) == 0
    summary = json.loads((root / "out" / "summary.json").read_text())
    media = "".join(MEDIUM.format(id=m["material_id"], k=COEFFICIENTS[m["name"]]) for m in summary["materials"])
    (root / "run.prj").write_text(PROJECT.format(out="out", media=media))
    run = subprocess.run([_ogs(), "-o", "results", "run.prj"], cwd=root, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return root, summary


def _series_flux() -> tuple[float, np.ndarray, np.ndarray]:
    z = np.array([BOX.lower[2], *DEPTHS, BOX.upper[2]])
    k = np.array(list(COEFFICIENTS.values()))
    resistance = np.diff(z) / k
    area = (BOX.upper[0] - BOX.lower[0]) * (BOX.upper[1] - BOX.lower[1])
    return area / resistance.sum(), z, np.concatenate([[0.0], np.cumsum(resistance)]) / resistance.sum()


def test_flux_through_the_top_is_the_series_resistance_solution(simulation, record_property):
    root, _ = simulation
    top = pv.read(str(root / "results" / "result_domain_zmax_ts_1_t_1.000000.vtu"))
    flux = top.cell_data["specific_flux"]
    areas = top.compute_cell_sizes(length=False, volume=False)["Area"]
    assert areas.sum() == pytest.approx(2000.0 * 1500.0, rel=1e-12)
    assert np.all(np.sign(flux) == np.sign(flux[0]))  # every triangle of the top is oriented the same way
    total = abs(float((flux * areas).sum()))
    expected, _, _ = _series_flux()
    record_property("flux_relative_error", abs(total - expected) / expected)
    assert total == pytest.approx(expected, rel=5e-3)


def test_pressure_is_piecewise_linear_across_the_layers(simulation):
    root, _ = simulation
    bulk = pv.read(str(root / "results" / "result_mesh_ts_1_t_1.000000.vtu"))
    _, z, p = _series_flux()
    exact = np.interp(bulk.points[:, 2], z, p)
    assert np.abs(bulk.point_data["pressure"] - exact).max() < 1e-6
    # The four coefficients make the layers' gradients differ: a wrong MaterialIDs mapping cannot pass.
    assert len(np.unique(np.round(np.diff(p) / np.diff(z), 12))) == 4
