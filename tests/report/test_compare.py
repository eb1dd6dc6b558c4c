"""``foldmesh compare`` and ``foldmesh report`` on the demo: compare.json facts and the HTML pages in Chromium."""

from __future__ import annotations

import base64
import io
import json
import re
import subprocess
from dataclasses import replace

import numpy as np
import pytest

from foldmesh.cli import main
from foldmesh.datasets import demo_model, write_model
from foldmesh.datatypes import Polyline
from foldmesh.errors import ModelError
from foldmesh.model import WellSpec
from foldmesh.pipeline import mesh
from helpers import chromium

REFINE = 200.0  # as the `compared` fixture (tests/report/conftest.py): coarse, TetWild takes ~8 s on the demo


@pytest.mark.slow
def test_per_material_volumes_agree_within_half_a_percent(compared):
    _, data, truth = compared
    assert data["plc"]["identical"] and data["volumes_agree"]
    assert len(data["materials"]) == 4
    for m in data["materials"]:
        assert m["matched"] and m["tetwild_material_ids"] == [m["material_id"]]
        assert abs(m["tetwild_volume"] - m["tetgen_volume"]) <= 0.005 * m["tetgen_volume"]
        assert m["relative_difference"] == pytest.approx((m["tetwild_volume"] - m["tetgen_volume"])
                                                         / m["tetgen_volume"])
        # Both meshers are also close to the analytic unit volume (the fit of noisy clouds costs ~0.1 %).
        assert m["tetgen_volume"] == pytest.approx(truth.unit_volumes[m["name"]], rel=0.01)
    assert data["max_relative_volume_difference"] == pytest.approx(
        max(abs(m["relative_difference"]) for m in data["materials"]))
    assert data["max_relative_volume_difference"] < data["tolerance"]["volume_relative"] == 0.005


@pytest.mark.slow
def test_counts_areas_and_run_times(compared):
    _, data, truth = compared
    box_volume = float(np.prod(truth.box.extent))
    for key in ("tetgen", "tetwild"):
        m = data["meshers"][key]
        assert m["counts"]["tets"] > 1000 and m["counts"]["points"] > 200 and m["counts"]["compartments"] == 8
        assert m["total_volume"] == pytest.approx(box_volume, rel=1e-4)
        assert m["run_time_s"] >= sum(m["timings_s"].values()) > 0
        assert m["run_time_s"] >= m["timings_s"]["volume"] > 0
    walls = {"domain_xmin": 1.5e6, "domain_xmax": 1.5e6, "domain_zmin": 3e6, "domain_zmax": 3e6}
    rows = {s["name"]: s for s in data["surfaces"]}
    for name, area in walls.items():
        assert rows[name]["tetgen_area"] == pytest.approx(area, rel=1e-9)  # TetGen keeps the PLC's walls
        assert rows[name]["tetwild_area"] == pytest.approx(area, rel=1e-3)
    for s in data["surfaces"]:
        assert abs(s["relative_difference"]) < 0.005 and s["tetwild_triangles"] > 0


@pytest.mark.slow
def test_boundary_distances_to_the_plc(compared):
    _, data, _ = compared
    envelope = data["tolerance"]["tetwild_envelope"]
    tg, tw = data["meshers"]["tetgen"]["boundary_distance"], data["meshers"]["tetwild"]["boundary_distance"]
    # TetGen with preserved surfaces returns the PLC's own triangles, up to the grid
    # its input is snapped to (a power of two below 1e-7 of the scale).
    assert tg["hausdorff"] < 1e-7 * data["tolerance"]["scale"]
    # TetWild's surface is within its envelope of the PLC, and not identical to it.
    assert 0 < tw["mean"] < tw["hausdorff"] <= envelope
    assert tw["hausdorff"] == max(tw["mesh_to_plc"]["max"], tw["plc_to_mesh"]["max"])
    assert tw["hausdorff_relative"] == pytest.approx(tw["hausdorff"] / data["tolerance"]["scale"])


@pytest.mark.slow
def test_quality_histograms_share_bins_and_count_every_tet(compared):
    _, data, _ = compared
    tg, tw = data["meshers"]["tetgen"], data["meshers"]["tetwild"]
    for metric in ("radius_edge_ratio", "min_dihedral_deg", "aspect_ratio"):
        assert tg["quality"][metric]["histogram"]["edges"] == tw["quality"][metric]["histogram"]["edges"]
        for m in (tg, tw):
            q = m["quality"][metric]
            assert sum(q["histogram"]["counts"]) == m["counts"]["tets"]
            assert q["min"] <= q["mean"] <= q["p99"] <= q["max"]
    # The regular tetrahedron bounds every measure.
    for m in (tg, tw):
        assert m["quality"]["radius_edge_ratio"]["min"] >= np.sqrt(6) / 4 - 1e-9
        assert m["quality"]["aspect_ratio"]["min"] >= 1 - 1e-9
        assert m["quality"]["min_dihedral_deg"]["max"] <= np.degrees(np.arccos(1 / 3)) + 1e-9


@pytest.mark.slow
def test_both_meshes_are_written_and_reportable(compared):
    out, data, _ = compared
    for key in ("tetgen", "tetwild"):
        summary = json.loads((out / key / "summary.json").read_text())
        assert summary["model"]["mesh"]["mesher"] == key
        assert summary["counts"]["tets"] == data["meshers"][key]["counts"]["tets"]
    assert main(["report", str(out / "tetwild"), "-q"]) == 0
    page = (out / "tetwild" / "report.html").read_text()
    # Three quality histograms, the misfit histogram, three rendered views; the interactive view.
    assert "tetwild" in page and page.count("<img") == 7 and "<table" in page and "view3d-0" in page


def test_report_of_a_folder_without_a_mesh_is_an_error(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "mesh.vtu, surfaces.vtu, summary.json not found" in capsys.readouterr().err
    assert not (tmp_path / "report.html").exists()


def test_tetwild_cannot_keep_wells(tmp_path, capsys):
    model, _ = demo_model(refine_length=REFINE)
    well = WellSpec("W1", data=Polyline(np.array([[1000.0, 750.0, -100.0], [1000.0, 750.0, -900.0]]), name="W1"))
    source = write_model(replace(model, wells=(well,)), tmp_path / "model")
    assert main(["mesh", str(source), "-o", str(tmp_path / "out"), "--mesher", "tetwild"]) == 2
    assert re.search(r'mesher = "tetwild" cannot keep \[\[well\]\] \'W1\'', capsys.readouterr().err)
    assert not (tmp_path / "out" / "mesh.vtu").exists()
    with pytest.raises(ModelError, match="cannot keep"):
        mesh(replace(model, wells=(well,), mesh=replace(model.mesh, mesher="tetwild")))


# --- the pages in a browser -----------------------------------------------------------------


def _browse(page, tmp_path, *args) -> subprocess.CompletedProcess:
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--hide-scrollbars"]
    return subprocess.run([chromium(), *flags, *args, page.as_uri()], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.slow
def test_report_renders_in_headless_chromium(compared, tmp_path):
    from matplotlib.image import imread

    out, _, _ = compared
    page = out / "report.html"
    # The DOM after loading: tables and the embedded pictures, no external resource.
    dom = _browse(page, tmp_path, "--dump-dom").stdout
    assert dom.count("<table") >= 5 and "Basement" in dom and "TetWild" in dom
    sources = re.findall(r'<img src="([^"]+)"', dom)
    assert len(sources) == 3 + 1 + 2 * 3  # three quality histograms, the misfit histogram, three views of each mesh
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    # No element refers to the network (the inlined plotly.js mentions URLs in its code, which loads none of them).
    assert not re.search(r'(src|href)="(https?:|//)', re.sub(r"<script.*?</script>", "", dom, flags=re.DOTALL))
    for s in sources:
        picture = imread(io.BytesIO(base64.b64decode(s.split(",", 1)[1])), format="png")
        assert picture.shape[0] > 200 and picture[..., :3].std() > 0.05
    # A screenshot of the whole page: not blank, and coloured where the pictures are.
    shot = tmp_path / "shot.png"
    result = _browse(page, tmp_path, f"--screenshot={shot}", "--window-size=1400,6000")
    assert shot.exists(), result.stderr[-2000:]
    pixels = imread(shot)[..., :3]
    assert pixels.std() > 0.1
    saturation = pixels.max(axis=2) - pixels.min(axis=2)
    # Tables and text are grey; materials, histograms and surfaces are in colour.
    assert (saturation > 0.25).mean() > 0.03
