"""Multi-piece sources: a triangulated source of several separate pieces meshes as NAME.1 ... NAME.k."""

from __future__ import annotations

import json

import numpy as np
import pytest

from foldmesh.cli import main
from foldmesh.datatypes import TriSurface
from foldmesh.errors import ModelError
from foldmesh.geometry.quality import triangle_areas
from foldmesh.io.load import split_sources
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec, load_model
from helpers import UTM, joined


def planar_piece(corner, along, across, nu: int, nv: int):
    """A grid of exactly planar triangles: corner + i * along + j * across (dyadic steps: exact coordinates)."""
    i, j = np.meshgrid(np.arange(nu + 1), np.arange(nv + 1), indexing="ij")
    points = np.asarray(corner, float) + i.ravel()[:, None] * np.asarray(along, float) \
        + j.ravel()[:, None] * np.asarray(across, float)
    idx = np.arange((nu + 1) * (nv + 1)).reshape(nu + 1, nv + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return points, np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


#: Three separate planar fault patches in a 1 km box, given smallest first: a steep one (area 37,500), a dipping
#: one (400 x 300 at dip 0.5: 134,164.1) and a vertical one (300 x 200: 60,000).
PIECES = [planar_piece((600, 725, -700), (50, 37.5, 0), (0, 0, 50), 4, 3),
          planar_piece((100, 350, -600), (50, 0, 25), (0, 50, 0), 8, 6),
          planar_piece((700, 150, -500), (0, 50, 0), (0, 0, 50), 6, 4)]


def three_piece_fault():
    return joined(PIECES)


def write_tsurf(path, vertices, faces, name="F") -> None:
    rows = [f"VRTX {k + 1} {x:.6f} {y:.6f} {z:.6f}" for k, (x, y, z) in enumerate(vertices)]
    rows += [f"TRGL {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("GOCAD TSurf 1\nHEADER {\nname: " + name + "\n}\nTFACE\n" + "\n".join(rows) + "\nEND\n")


def model_file(tmp_path, *, merge: bool = False):
    vertices, faces = three_piece_fault()
    write_tsurf(tmp_path / "fault.ts", vertices, faces)
    (tmp_path / "m.toml").write_text(
        '[model]\nname = "pieces"\n[domain]\nbox = [0, 0, -1000, 1000, 1000, 0]\n[mesh]\nrefine_length = 100.0\n'
        '[[surface]]\nname = "F"\nrole = "fault"\nsource = "fault.ts"\n' + ("merge_pieces = true\n" if merge else ""))
    return tmp_path / "m.toml"


def input_areas():
    return sorted((float(triangle_areas(v, f).sum()) for v, f in PIECES), reverse=True)


@pytest.mark.slow
def test_three_piece_fault_gives_three_markers_with_the_input_areas(tmp_path):
    from foldmesh.pipeline import mesh

    result = mesh(load_model(model_file(tmp_path)))
    names = {name: marker for marker, name in result.surface_names.items()}
    assert [n for n in names if n.startswith("F")] == ["F.1", "F.2", "F.3"]
    areas = triangle_areas(result.points, result.faces)
    meshed = [areas[result.facet_markers == names[f"F.{i}"]].sum() for i in (1, 2, 3)]
    np.testing.assert_allclose(meshed, input_areas(), rtol=1e-9)
    (entry,) = result.summary["pieces"]
    assert entry["name"] == "F" and entry["pieces"] == 3 and entry["surfaces"] == ["F.1", "F.2", "F.3"]
    np.testing.assert_allclose(entry["input_areas"], input_areas(), rtol=1e-9)
    np.testing.assert_allclose(entry["areas"], input_areas(), rtol=1e-9)
    by_name = {s["name"]: s for s in result.summary["surfaces"]}
    assert by_name["F.2"]["piece_of"] == "F" and by_name["F.2"]["finite"]
    # Each piece is a two-sided internal facet: a tetrahedron on both sides of every one of its faces.
    for i in (1, 2, 3):
        assert np.all(result.face_tets[result.facet_markers == names[f"F.{i}"]] >= 0)
    written = result.write(tmp_path / "out")
    assert any(p.name == "summary.json" for p in written)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["pieces"][0]["pieces"] == 3


@pytest.mark.slow
def test_merged_pieces_keep_one_marker(tmp_path):
    from foldmesh.pipeline import mesh

    result = mesh(load_model(model_file(tmp_path, merge=True)))
    names = {name: marker for marker, name in result.surface_names.items()}
    assert "F" in names and not any(n.startswith("F.") for n in names)
    assert names["domain_xmin"] == 2  # the box faces follow the model's markers without a gap
    areas = triangle_areas(result.points, result.faces)
    np.testing.assert_allclose(areas[result.facet_markers == names["F"]].sum(), sum(input_areas()), rtol=1e-9)
    (entry,) = [s for s in result.summary["surfaces"] if s["name"] == "F"]
    assert entry["pieces"] == 3 and len([s for s in result.summary["surfaces"] if s["marker"] == names["F"]]) == 1


@pytest.mark.slow
def test_pieces_mesh_identically_at_utm():
    from foldmesh.pipeline import mesh

    vertices, faces = three_piece_fault()
    model = Model("p", (SurfaceSpec("F", role="fault", data=TriSurface(vertices, faces)),),
                  domain=Box((0, 0, -1000), (1000, 1000, 0)), mesh=MeshOptions(refine_length=150.0))
    here, there = mesh(model), mesh(model.shifted(UTM))
    np.testing.assert_array_equal(here.tets, there.tets)
    np.testing.assert_array_equal(here.facet_markers, there.facet_markers)
    np.testing.assert_allclose(here.points + UTM, there.points, rtol=0, atol=1e-6)


def test_split_sources_names_pieces_and_expands_bounded_by():
    vertices, faces = three_piece_fault()
    fault = TriSurface(vertices, faces, "F")
    horizon = TriSurface(*planar_piece((0, 0, -800), (250, 0, 0), (0, 250, 0), 4, 4), "H")
    model = Model("p", (SurfaceSpec("F", role="fault", data=fault),
                        SurfaceSpec("H", data=horizon, bounded_by=("F",))), domain=Box((0, 0, -1000), (1000, 1000, 0)))
    sources = split_sources(model, [fault, horizon])
    assert [s.name for s in sources.model.surfaces] == ["F.1", "F.2", "F.3", "H"]
    assert sources.model.surfaces[3].bounded_by == ("F.1", "F.2", "F.3")
    assert sources.markers == (1, 2, 3, 4) and sources.next_marker == 5
    assert [len(d.faces) for d in sources.data[:3]] == [96, 48, 24]
    merged = split_sources(Model("p", (SurfaceSpec("F", data=fault, merge_pieces=True),)), [fault])
    assert merged.markers == (1, 1, 1) and merged.names == {1: "F"} and merged.next_marker == 2
    single = split_sources(Model("p", (SurfaceSpec("H", data=horizon),)), [horizon])
    assert single.model.surfaces[0].name == "H" and single.pieces == ()


def test_a_piece_name_taken_by_another_surface_is_an_error():
    vertices, faces = three_piece_fault()
    fault = TriSurface(vertices, faces, "F")
    other = TriSurface(*planar_piece((0, 0, -800), (250, 0, 0), (0, 250, 0), 4, 4), "F.2")
    model = Model("p", (SurfaceSpec("F", data=fault), SurfaceSpec("F.2", data=other)))
    with pytest.raises(ModelError, match="'F.2' is already a surface of the model; rename that surface"):
        split_sources(model, [fault, other])


def test_merge_pieces_must_be_a_flag():
    with pytest.raises(ModelError, match="merge_pieces"):
        SurfaceSpec("F", data=TriSurface(*three_piece_fault()), merge_pieces="yes")


def test_info_lists_the_pieces(tmp_path, capsys):
    vertices, faces = three_piece_fault()
    write_tsurf(tmp_path / "fault.ts", vertices, faces)
    assert main(["info", str(tmp_path / "fault.ts")]) == 0
    out = capsys.readouterr().out
    assert "in 3 separate pieces" in out
    lines = [line for line in out.splitlines() if line.strip().startswith("piece ")]
    assert [line.split()[1].rstrip(":") for line in lines] == ["1", "2", "3"]
    assert "96 triangles" in lines[0] and "area 134164" in lines[0] and "area 37500" in lines[2]
