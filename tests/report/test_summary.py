"""summary.json: counts equal the arrays, volumes sum to the box, the keys the README promises."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import grid_points, tet_signed_volumes

import foldmesh
from foldmesh.boundary import loop_area
from foldmesh.datatypes import PointCloud
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, UnitSpec
from foldmesh.report.summary import fit_report, model_dict
from foldmesh.surface import Sheet, fit_height, grid_mesh
from foldmesh.surface.fitted import FittedSurface
from foldmesh.unfold import pca_frame

QUALITY_STATS = {"min", "mean", "p99", "max"}


def _areas(points, faces):
    a, b, c = (points[faces[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


@pytest.mark.slow
def test_counts_are_the_lengths_of_the_arrays(single_horizon):
    _, _, result = single_horizon
    counts = result.summary["counts"]
    assert counts["points"] == len(result.points) and counts["tets"] == len(result.tets)
    assert counts["faces"] == len(result.faces)
    assert counts["plc_vertices"] == len(result.plc.vertices) and counts["plc_triangles"] == len(result.plc.triangles)
    assert counts["compartments"] == 2  # one horizon through the box
    assert counts["intersection_lines"] >= 4 and counts["triple_points"] >= 8  # the horizon meets the four walls
    assert set(counts) == {"points", "tets", "faces", "plc_vertices", "plc_triangles", "intersection_lines",
                           "triple_points", "compartments"}


@pytest.mark.slow
def test_material_volumes_and_tets_add_up_to_the_box(single_horizon):
    model, _, result = single_horizon
    summary = result.summary
    volumes = tet_signed_volumes(result.points, result.tets)
    assert summary["total_volume"] == pytest.approx(model.domain.volume, rel=1e-9)
    assert summary["total_volume"] == pytest.approx(volumes.sum(), rel=1e-12)
    materials = summary["materials"]
    assert sum(m["tets"] for m in materials) == len(result.tets)
    assert sum(m["volume"] for m in materials) == pytest.approx(model.domain.volume, rel=1e-9)
    for m in materials:
        mine = result.material_ids == m["material_id"]
        assert m["tets"] == int(mine.sum()) and m["volume"] == pytest.approx(volumes[mine].sum(), rel=1e-9)
        assert {"material_id", "name", "compartments", "seeded", "tets", "volume"} <= set(m)
    assert {m["name"] for m in materials} == {u.name for u in model.units}


@pytest.mark.slow
def test_every_surface_entry_matches_its_marked_faces(single_horizon):
    model, _, result = single_horizon
    surfaces = result.summary["surfaces"]
    assert [s["marker"] for s in surfaces] == sorted(result.surface_names)
    assert {s["marker"]: s["name"] for s in surfaces} == result.surface_names
    areas = _areas(result.points, result.faces)
    for entry in surfaces:
        mine = result.facet_markers == entry["marker"]
        assert entry["triangles"] == int(mine.sum()) > 0
        assert entry["area"] == pytest.approx(areas[mine].sum(), rel=1e-9)
    walls = {s["name"]: s["area"] for s in surfaces if s["role"] == "boundary"}
    extent = np.asarray(model.domain.upper) - np.asarray(model.domain.lower)
    assert walls["domain_zmin"] == pytest.approx(extent[0] * extent[1], rel=1e-9)
    assert walls["domain_xmax"] == pytest.approx(extent[1] * extent[2], rel=1e-9)


@pytest.mark.slow
def test_model_surfaces_report_their_data_routing_and_extension(single_horizon):
    model, _, result = single_horizon
    (horizon,) = [s for s in result.summary["surfaces"] if s["role"] != "boundary"]
    assert horizon["name"] == model.surfaces[0].name
    assert horizon["points"] == len(model.surfaces[0].data.points)
    assert horizon["duplicates_merged"] >= 0 and horizon["point_spacing"] > 0
    assert 0 <= horizon["planarity_ratio"] < 0.5
    assert horizon["unfold"] == "pca" and horizon["boundary"] == "alpha" and horizon["interpolation"] == "tps"
    assert horizon["routing"]["unfold"] == "pca" and "reason" in horizon["routing"]
    extension = horizon["extension"]
    assert set(extension) >= {"extended", "area", "fraction", "max_distance_to_data"}
    assert 0.0 <= extension["fraction"] <= 1.0
    assert extension["area"] == pytest.approx(extension["fraction"] * horizon["area"], rel=1e-6)


@pytest.mark.slow
def test_summary_keys_quality_and_json(single_horizon):
    model, _, result = single_horizon
    summary = result.summary
    assert {"foldmesh_version", "model", "counts", "surfaces", "materials", "total_volume", "quality", "checks",
            "warnings", "timings_s", "tolerance"} <= set(summary)
    assert summary["foldmesh_version"] == foldmesh.__version__
    assert summary["model"]["name"] == model.name
    assert summary["warnings"] == [] and summary["checks"] and all(isinstance(c, str) for c in summary["checks"])
    for name, stats in summary["quality"].items():
        if name == "bounds_met":
            continue
        assert set(stats) == QUALITY_STATS, name
        assert stats["min"] <= stats["mean"] <= stats["max"] and stats["min"] <= stats["p99"] <= stats["max"]
    assert summary["quality"]["volume"]["min"] > 0
    assert all(v >= 0 for v in summary["timings_s"].values())
    json.dumps(summary, allow_nan=False)  # plain JSON: a NaN or a numpy integer would raise


@pytest.mark.slow
def test_written_summary_lists_its_files_and_their_sizes(demo_written):
    folder, result = demo_written
    written = json.loads((folder / "summary.json").read_text())
    assert written["counts"] == result.summary["counts"]
    assert {"mesh.vtu", "surfaces.vtu", "summary.json"} <= set(written["files"])
    for name in written["files"]:
        assert (folder / name).is_file(), name
    for name, size in written["export"]["bytes"].items():
        assert (folder / name).stat().st_size == size, name
    assert "vtu" in written["export"]["formats"]


def test_model_dict_is_the_model_as_run_and_plain_json():
    box = Box((0.0, 0.0, -100.0), (200.0, 150.0, 0.0))
    cloud = PointCloud(np.random.default_rng(0).random((20, 3)) * [200.0, 150.0, 0.0] + [0.0, 0.0, -50.0])
    model = Model("tiny", (SurfaceSpec("top", data=cloud), SurfaceSpec("f", role="fault", data=cloud,
                                                                      refine_length=7.0, interpolation="idw")),
                  domain=box, mesh=MeshOptions(refine_length=20.0),
                  units=(UnitSpec("below", 0, ((100.0, 75.0, -90.0),)), UnitSpec("above", 1)))
    d = json.loads(json.dumps(model_dict(model)))
    assert d["name"] == "tiny" and d["path"] is None
    assert d["domain"] == {"box": [0.0, 0.0, -100.0, 200.0, 150.0, 0.0]}
    assert d["mesh"]["refine_length"] == 20.0
    assert [s["name"] for s in d["surfaces"]] == ["top", "f"]
    assert [s["refine_length"] for s in d["surfaces"]] == [20.0, 7.0]  # the model default, then its own
    assert d["surfaces"][1]["role"] == "fault" and d["surfaces"][1]["interpolation"] == "idw"
    assert d["surfaces"][0]["source"] is None  # built in Python, not read from a file
    assert d["units"] == [{"name": "below", "material_id": 0, "seeds": [[100.0, 75.0, -90.0]]},
                          {"name": "above", "material_id": 1, "seeds": []}]


def _flat_fit(**extra):
    """A horizontal sheet z = -500 fitted to a 50 m grid of data over [0, 500]^2, as a FittedSurface."""
    xy = grid_points(11, 11, spacing=50.0)
    data = np.column_stack([xy, np.full(len(xy), -500.0)])
    frame, _ = pca_frame(data)
    local = frame.to_local(data)
    sheet = Sheet("H", 1, "horizon", frame, fit_height(local[:, :2], local[:, 2]), 100.0)
    square = np.array([[0.0, 0.0, -500.0], [500.0, 0.0, -500.0], [500.0, 500.0, -500.0], [0.0, 500.0, -500.0]])
    loop = sheet.to_uv(square)
    loop = loop if loop_area(loop) > 0 else loop[::-1]
    return FittedSurface(sheet, loop, 0.0, len(data), 50.0, "alpha", routing={"unfold": "pca"}, **extra)


def _faces_over(lower, upper, spacing=100.0):
    uv, faces = grid_mesh(np.asarray(lower, float), np.asarray(upper, float), spacing)
    return np.column_stack([uv, np.full(len(uv), -500.0)]), faces


def test_fit_report_measures_the_extension_beyond_the_data():
    points, faces = _faces_over([0.0, 0.0], [1000.0, 1000.0])  # four times the data's square
    report = fit_report(_flat_fit(duplicates_merged=3), points, faces)
    extension = report["extension"]
    assert extension["extended"] and extension["area"] == pytest.approx(7.5e5, rel=1e-9)
    assert extension["fraction"] == pytest.approx(0.75, rel=1e-9)
    assert extension["max_distance_to_data"] == pytest.approx(np.hypot(500.0, 500.0), rel=1e-9)  # (1000, 1000)
    assert report["points"] == 121 and report["duplicates_merged"] == 3 and report["point_spacing"] == 50.0
    assert report["unfold"] == "pca" and report["interpolation"] == "tps" and report["boundary"] == "alpha"
    assert report["routing"] == {"unfold": "pca"} and "loops" not in report


def test_fit_report_of_a_surface_inside_its_data_is_not_extended():
    points, faces = _faces_over([100.0, 100.0], [400.0, 400.0])
    report = fit_report(_flat_fit(loops=(40,)), points, faces)
    assert report["extension"] == {"extended": False, "area": 0.0, "fraction": 0.0,
                                   "max_distance_to_data": pytest.approx(0.0, abs=1e-9)}
    assert report["loops"] == [40]


def test_the_misfit_measured_on_the_plc_while_the_mesher_runs_is_the_misfit_of_the_marked_faces():
    """summary.json's misfit is measured on the PLC during the volume stage: the marked faces are its triangles
    (TetGen keeps the facets, the optimisation every marked triangle), and the numbers are the faces' bit for bit."""
    from types import SimpleNamespace

    from foldmesh.datasets import demo_model
    from foldmesh.pipeline import mesh
    from foldmesh.report.summary import mesh_misfit, same_faces

    model, _ = demo_model(refine_length=200.0)
    result = mesh(model)
    markers = {name: marker for marker, name in result.surface_names.items()}
    sheets = [SimpleNamespace(marker=markers[s.name]) for s in model.surfaces]
    data = [s.data for s in model.surfaces]
    assert same_faces(result.points, result.faces, result.facet_markers, result.plc)
    on_plc = mesh_misfit(result.plc.vertices, result.plc.triangles, result.plc.markers, sheets, data, model.domain)
    on_faces = mesh_misfit(result.points, result.faces, result.facet_markers, sheets, data, model.domain)
    assert set(on_plc) == set(on_faces) == {sheet.marker for sheet in sheets}
    for marker, stats in on_faces.items():
        for key in ("points", "inside", "rms", "mean", "p99", "max", "where"):
            assert on_plc[marker][key] == stats[key]
        np.testing.assert_array_equal(on_plc[marker]["distances"], stats["distances"])
        entry = next(e for e in result.summary["surfaces"] if e["marker"] == marker)
        # The run's data are snapped on loading (foldmesh.io.load) and measured in local coordinates.
        assert entry["misfit"]["rms"] == pytest.approx(stats["rms"], abs=1e-6 * model.domain.diagonal)
        assert entry["misfit"]["max"] == pytest.approx(stats["max"], abs=1e-6 * model.domain.diagonal)
    # Faces that are not the PLC's triangles (another marker, another triangle, another vertex) are told apart.
    changed = result.facet_markers.copy()
    changed[0] = changed[-1] if changed[-1] != changed[0] else changed[0] + 1
    assert not same_faces(result.points, result.faces, changed, result.plc)
    other = result.faces.copy()
    other[0, 0] = next(v for v in range(len(result.plc.vertices)) if v not in other[0])
    assert not same_faces(result.points, other, result.facet_markers, result.plc)
    moved = result.points.copy()
    moved[result.faces[0, 0]] += 1e-6
    assert not same_faces(moved, result.faces, result.facet_markers, result.plc)
