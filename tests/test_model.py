"""Model file validation."""

from __future__ import annotations

import pytest

from foldmesh.errors import FoldmeshError, ModelError
from foldmesh.model import load_model, model_from_dict


def _doc(**overrides):
    doc = {"domain": {"box": [0, 0, 0, 1, 1, 1]}, "surface": [{"name": "a", "source": "a.xyz"}]}
    doc.update(overrides)
    return doc


@pytest.fixture
def base(tmp_path):
    (tmp_path / "a.xyz").write_text("0 0 0\n1 0 0\n0 1 0\n")
    return tmp_path


def test_relative_sources_resolve_against_the_model_file(base):
    (base / "sub").mkdir()
    (base / "sub" / "model.toml").write_text('[[surface]]\nname = "a"\nsource = "../a.xyz"\n')
    model = load_model(base / "sub" / "model.toml")
    assert model.surfaces[0].source == (base / "a.xyz").resolve()
    assert model.name == "model"
    assert model.refine_length(model.surfaces[0]) == 50.0


def test_defaults_and_overrides(base):
    doc = _doc(mesh={"refine_length": 10, "min_angle": 20}, model={"name": "m"})
    doc["surface"][0]["refine_length"] = 5.0
    model = model_from_dict(doc, base=base)
    assert model.mesh.refine_length == 10.0 and isinstance(model.mesh.refine_length, float)
    assert model.refine_length(model.surfaces[0]) == 5.0
    assert model.domain.volume == 1.0


@pytest.mark.parametrize(
    "doc, match",
    [
        (_doc(meshing={}), r"unknown table\(s\) \['meshing'\]"),
        (_doc(mesh={"refine": 1.0}), r"unknown key\(s\) \['refine'\]; allowed keys: \[.*'refine_length'"),
        (_doc(mesh={"refine_length": "big"}), "must be of type float"),
        (_doc(mesh={"refine_length": -1.0}), "must be a positive length"),
        (_doc(mesh={"mesher": "gmsh"}), r"is not one of \['tetgen', 'tetwild'\]"),
        (_doc(mesh={"max_radius_edge": 0.5}), "theoretical minimum"),
        (_doc(domain={"box": [0, 0, 0, 1, 1]}), "list of 6 finite numbers"),
        (_doc(domain={"box": [0, 0, 0, 1, -1, 1]}), "each min < max"),
        (_doc(surface=[{"source": "a.xyz"}]), "has no `name`"),
        (_doc(surface=[{"name": "a"}]), "has no `source`"),
        (_doc(surface=[{"name": "a", "source": "b.xyz"}]), r"'b.xyz' not found"),
        (_doc(surface=[{"name": "a", "source": "a.xyz", "role": "dyke"}]), r"not one of \['horizon', 'fault'"),
        (_doc(surface=[{"name": "a", "source": "a.xyz"}, {"name": "a", "source": "a.xyz"}]), "named 'a'"),
        (_doc(surface=[]), r"has no \[\[surface\]\]"),
        (_doc(unit=[{"name": "u"}]), "has no `material_id`"),
        (_doc(unit=[{"name": "u", "material_id": 1, "seed": [0, 0]}]), "list of 3 finite numbers"),
        (_doc(unit=[{"name": "u", "material_id": 1}, {"name": "v", "material_id": 1}]), r"material_id \[1\]"),
        (_doc(surface={"name": "a"}), "array of tables"),
    ],
)
def test_bad_documents_name_the_problem(base, doc, match):
    with pytest.raises(ModelError, match=match):
        model_from_dict(doc, base=base)


def test_errors_are_foldmesh_and_value_errors(base):
    with pytest.raises(FoldmeshError):
        model_from_dict(_doc(mesh={"x": 1}), base=base)
    with pytest.raises(ValueError):
        model_from_dict(_doc(mesh={"x": 1}), base=base)


def test_invalid_toml_names_the_file(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text("[mesh\nrefine_length = 1")
    with pytest.raises(ModelError, match="not a valid TOML file"):
        load_model(path)


def test_seeds_merge_seed_and_seeds(base):
    doc = _doc(unit=[{"name": "u", "material_id": 3, "seed": [0.5, 0.5, 0.5], "seeds": [[0.1, 0.1, 0.1]]}])
    unit = model_from_dict(doc, base=base).units[0]
    assert unit.seeds == ((0.5, 0.5, 0.5), (0.1, 0.1, 0.1))
