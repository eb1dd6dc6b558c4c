"""Model validation: one place (the dataclasses' __post_init__), whether the model comes from TOML or Python."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from foldmesh.datatypes import PointCloud, Polyline, TriSurface
from foldmesh.errors import FoldmeshError, ModelError
from foldmesh.model import (
    EXPORT_FORMATS,
    MESHERS,
    Box,
    MeshOptions,
    Model,
    SurfaceSpec,
    UnitSpec,
    WellSpec,
    export_formats,
    load_model,
    model_from_dict,
)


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
    doc = _doc(mesh={"refine_length": 1, "min_angle": 20}, model={"name": "m"})
    doc["surface"][0]["refine_length"] = 0.5
    model = model_from_dict(doc, base=base)
    assert model.mesh.refine_length == 1.0 and isinstance(model.mesh.refine_length, float)
    assert model.refine_length(model.surfaces[0]) == 0.5
    assert model.domain.volume == 1.0


@pytest.mark.parametrize(
    "doc, match",
    [
        (_doc(meshing={}), r"unknown table\(s\) \['meshing'\]"),
        (_doc(mesh={"refine": 1.0}), r"unknown key\(s\) \['refine'\]; allowed keys: \[.*'refine_length'"),
        (_doc(mesh={"refine_length": "big"}), r"\[mesh\] refine_length = 'big': must be a number, not str"),
        (_doc(mesh={"refine_length": -1.0}), r"\[mesh\] refine_length = -1.0: must be a positive length"),
        (_doc(mesh={"mesher": "gmsh"}), r"mesher = 'gmsh': must be one of \['tetgen', 'tetwild'\]"),
        (_doc(mesh={"min_angle": 40}), r"min_angle = 40: must lie in \(0, 34\] degrees"),
        (_doc(mesh={"preserve_surfaces": 1}), "preserve_surfaces = 1: must be true or false"),
        (_doc(mesh={"max_radius_edge": 0.5}), "theoretical minimum"),
        (_doc(domain={"box": [0, 0, 0, 1, 1]}), "list of 6 finite numbers"),
        (_doc(domain={"box": [0, 0, 0, 1, -1, 1]}), "each min < max"),
        (_doc(surface=[{"source": "a.xyz"}]), "has no `name`"),
        (_doc(surface=[{"name": "a"}]), "has no `source`"),
        (_doc(surface=[{"name": "a", "source": "b.xyz"}]), r"'b.xyz' not found"),
        (_doc(surface=[{"name": "a", "source": "a.xyz", "role": "dyke"}]),
         r"surface 'a' role = 'dyke': must be one of \['horizon', 'fault'"),
        (_doc(surface=[{"name": "a", "source": 3}]), "source = 3: must be a file path"),
        (_doc(surface=[{"name": "a", "source": "a.xyz", "bounded_by": ["F"]}]), r"\['F'\] is not a fault"),
        (_doc(export={"formats": ["abaqus"]}), r"\['abaqus'\] are not available; choose from"),
        (_doc(surface=[{"name": "a", "source": "a.xyz"}, {"name": "a", "source": "a.xyz"}]), "named 'a'"),
        (_doc(surface=[]), r"has no \[\[surface\]\]"),
        (_doc(unit=[{"name": "u"}]), "has no `material_id`"),
        (_doc(unit=[{"name": "u", "material_id": 1, "seed": [0, 0]}]),
         r"seed #1 = \[0, 0\]: must be a list of 3 finite"),
        (_doc(unit=[{"name": "u", "material_id": -1}]), "unit 'u' material_id = -1: must be an integer in 0.."),
        (_doc(unit=[{"name": "u", "material_id": 1, "seed": [5, 5, 5]}]), "lies outside the domain box"),
        (_doc(unit=[{"name": "u", "material_id": 1}, {"name": "v", "material_id": 1}]), r"material_id \[1\]"),
        (_doc(surface={"name": "a"}), "array of tables"),
        (_doc(stratigraphy={"order": ["a", "b"]}), r"\[stratigraphy\] order names 'b', which is not a horizon of "
                                                  r"the model; the horizons: \['a'\]"),
        (_doc(stratigraphy={"order": ["a", "a"]}), r"\[stratigraphy\] order = \['a', 'a'\]: 'a' is listed twice"),
        (_doc(stratigraphy={"relations": {"a": "unconformable"}}),
         r"relations.a = 'unconformable': must be one of \['conformable', 'erode', 'onlap'\]"),
        (_doc(stratigraphy={"relations": {"z": "erode"}}), "relations names 'z', which is not a horizon"),
        (_doc(stratigraphy={"on_crossing": "ignore"}), r"on_crossing = 'ignore': must be one of \['resolve', 'error'\]"),
        (_doc(stratigraphy={"min_thickness": -1.0}), r"min_thickness = -1.0: must be a finite length >= 0"),
        (_doc(stratigraphy={"top": ["a"]}), r"\[stratigraphy\] has unknown key\(s\) \['top'\]"),
        (_doc(surface=[{"name": "a", "source": "a.xyz"}, {"name": "b", "source": "a.xyz"}],
              stratigraphy={"order": ["b"]}), r"order = \['b'\] leaves out the horizon\(s\) \['a'\]"),
        (_doc(surface=[{"name": "a", "source": "a.xyz", "smoothing": "gcv"}]),
         r"smoothing = 'gcv': must be a finite number >= 0 \(0 interpolates exactly\) or \"auto\""),
    ],
)
def test_bad_documents_name_the_problem(base, doc, match):
    with pytest.raises(ModelError, match=match):
        model_from_dict(doc, base=base)
    with pytest.raises(ModelError, match=r"^where\.toml: "):
        model_from_dict(doc, base=base, where="where.toml")


def test_errors_are_foldmesh_and_value_errors(base):
    with pytest.raises(FoldmeshError):
        model_from_dict(_doc(mesh={"x": 1}), base=base)
    with pytest.raises(ValueError):
        model_from_dict(_doc(mesh={"x": 1}), base=base)


def test_an_unreadable_model_file_is_a_model_error(tmp_path, monkeypatch):
    path = tmp_path / "m.toml"
    path.write_text("[mesh]\n")

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "read_text", refuse)
    with pytest.raises(ModelError, match=r"m\.toml: cannot be read \(Permission denied\); check its permissions"):
        load_model(path)


def test_invalid_toml_names_the_file(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text("[mesh\nrefine_length = 1")
    with pytest.raises(ModelError, match="not a valid TOML file"):
        load_model(path)


def test_seeds_merge_seed_and_seeds(base):
    doc = _doc(unit=[{"name": "u", "material_id": 3, "seed": [0.5, 0.5, 0.5], "seeds": [[0.1, 0.1, 0.1]]}])
    unit = model_from_dict(doc, base=base).units[0]
    assert unit.seeds == ((0.5, 0.5, 0.5), (0.1, 0.1, 0.1))


# --- models built in Python: the same checks, at construction ----------------------------------

CLOUD = PointCloud(np.random.default_rng(0).random((20, 3)))
BOX = Box((0, 0, 0), (1, 1, 1))


def _model(**overrides):
    fields = {"name": "m", "surfaces": (SurfaceSpec("top", data=CLOUD),), "domain": BOX}
    fields.update(overrides)
    return Model(**fields)


def test_refine_length_zero_fails_at_construction_not_deep_in_the_pipeline():
    with pytest.raises(ModelError, match=r"^\[mesh\] refine_length = 0: must be a positive length \(model units\)$"):
        _model(mesh=MeshOptions(refine_length=0))


def test_replace_runs_the_same_validation():
    model = _model()
    with pytest.raises(ModelError, match=r"\[mesh\] refine_length = -5"):
        replace(model.mesh, refine_length=-5)
    with pytest.raises(ModelError, match="must be one of"):
        replace(model.surfaces[0], unfold="umap")
    assert replace(model.mesh, refine_length=10).refine_length == 10.0


@pytest.mark.parametrize(
    "options, match",
    [
        ({"refine_length": np.nan}, "refine_length = nan: must be a positive length"),
        ({"refine_length": np.inf}, "refine_length = inf: must be a positive length"),
        ({"refine_length": True}, "refine_length = True: must be a number, not bool"),
        ({"min_angle": 0}, r"min_angle = 0: must lie in \(0, 34\]"),
        ({"min_angle": 34.5}, r"min_angle = 34.5: must lie in \(0, 34\]"),
        ({"min_angle": "steep"}, "min_angle = 'steep': must be a number"),
        ({"max_radius_edge": 0.5}, "max_radius_edge = 0.5: must be at least 0.62 .*theoretical minimum"),
        ({"max_radius_edge": np.inf}, "max_radius_edge = inf: must be at least 0.62"),
        ({"mesher": "gmsh"}, r"\[mesh\] mesher = 'gmsh': must be one of \['tetgen', 'tetwild'\]"),
        ({"max_volume": 0}, r"max_volume = 0: must be a positive volume \(model units cubed\)"),
        ({"max_volume": -1.0}, "max_volume = -1.0: must be a positive volume"),
        ({"preserve_surfaces": "yes"}, "preserve_surfaces = 'yes': must be true or false"),
        ({"radius_edge_bound": 1.1}, "radius_edge_bound = 1.1: must be finite, above 0.62 and at least "
                                     "max_radius_edge = 1.2"),
        ({"radius_edge_bound": 0.6, "max_radius_edge": 0.62}, "radius_edge_bound = 0.6: must be finite, above 0.62"),
        ({"radius_edge_bound": np.inf}, "radius_edge_bound = inf: must be finite"),
        ({"radius_edge_bound": "2"}, "radius_edge_bound = '2': must be a number"),
    ],
)
def test_mesh_options_are_checked(options, match):
    with pytest.raises(ModelError, match=match):
        MeshOptions(**options)


def test_radius_edge_bound_defaults_to_two_or_tetgens_target():
    """The bound the final mesh must meet: 2 by default, TetGen's own target when that is larger, or as given."""
    assert MeshOptions().final_radius_edge_bound == 2.0 and MeshOptions().radius_edge_bound is None
    assert MeshOptions(max_radius_edge=2.5).final_radius_edge_bound == 2.5
    given = MeshOptions(radius_edge_bound=np.int64(3))
    assert given.final_radius_edge_bound == 3.0 and type(given.radius_edge_bound) is float
    # The default follows max_radius_edge when only that changes.
    assert replace(MeshOptions(), max_radius_edge=2.2).final_radius_edge_bound == 2.2


def test_mesh_options_normalise_numbers():
    options = MeshOptions(refine_length=np.int64(10), min_angle=20, max_volume=5)
    assert options.refine_length == 10.0 and type(options.refine_length) is float
    assert type(options.min_angle) is float and type(options.max_volume) is float
    assert MeshOptions().mesher in MESHERS


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"name": ""}, r"\[\[surface\]\] name = '': must be a non-empty string"),
        ({"name": 5}, r"\[\[surface\]\] name = 5: must be a non-empty string"),
        ({"name": "domain_top"}, "surface 'domain_top': names starting with 'domain_' are reserved"),
        ({"data": None}, "surface 's' has no source: give `source`"),
        ({"data": np.zeros((5, 3))}, "surface 's' data must be a PointCloud or a TriSurface, got ndarray"),
        ({"role": "dyke"}, r"surface 's' role = 'dyke': must be one of \['horizon', 'fault', 'boundary'\]"),
        ({"boundary": "concave"}, r"boundary = 'concave': must be one of \['auto', 'convex', 'alpha'"),
        ({"unfold": "umap"}, r"unfold = 'umap': must be one of \['auto', 'pca', 'isomap'\]"),
        ({"interpolation": "kriging"}, r"interpolation = 'kriging': must be one of \['tps', 'idw'\]"),
        ({"as_points": "no"}, "as_points = 'no': must be true or false"),
        ({"extend": 0}, "extend = 0: must be true or false"),
        ({"refine_length": 0.0}, "surface 's' refine_length = 0.0: must be a positive length"),
        ({"smoothing": -1}, "smoothing = -1: must be a finite number >= 0"),
        ({"bounded_by": [1]}, r"bounded_by = \[1\]: must be a list of surface names"),
        ({"source": 3, "data": None}, "source = 3: must be a file path"),
        ({"boundary": "mesh"}, r"surface 's': boundary = \"mesh\" needs a triangulated source.*its data hold only"),
        ({"data": PointCloud(np.ones((2, 3)))}, "surface 's': 2 point\\(s\\) given, at least 3 are needed"),
        ({"data": PointCloud([[0, 0, 0], [1, 0, 0], [0, np.inf, 0], [0, 0, np.nan]])},
         r"surface 's': 2 point\(s\) with NaN or infinite coordinates \(first: row 3\); remove or fill"),
        ({"boundary": "mesh", "as_points": True, "data": TriSurface(np.eye(3), [[0, 1, 2]])},
         r"boundary = \"mesh\" needs a triangulated source.*as_points = true"),
        ({"depth_sigma": -2.0, "correlation_length": 100.0}, "depth_sigma = -2.0: must be a positive standard dev"),
        ({"depth_sigma": 2.0, "correlation_length": "far"}, "correlation_length = 'far': must be a number"),
        ({"depth_sigma": 2.0}, "surface 's': depth_sigma is given but correlation_length is not; realizations"),
        ({"correlation_length": 50.0}, "surface 's': correlation_length is given but depth_sigma is not"),
    ],
)
def test_surface_fields_are_checked(fields, match):
    with pytest.raises(ModelError, match=match):
        SurfaceSpec(**{"name": "s", "data": CLOUD, **fields})


def test_surface_spec_normalises_source_and_bounded_by():
    spec = SurfaceSpec("s", source="data/s.xyz", bounded_by="F")
    assert spec.source == Path("data/s.xyz") and spec.bounded_by == ("F",)
    assert SurfaceSpec("s", source="s.xyz", bounded_by=["F", "G"]).bounded_by == ("F", "G")


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"data": None}, "well 'w' has no source"),
        ({"data": np.zeros((1, 3))}, "well 'w': a trajectory needs at least 2 finite x, y, z rows, got 1"),
        ({"data": [[0, 0, 0], [0, 0, np.nan]]}, "2 rows with NaN or infinite values"),
        ({"data": np.zeros((4, 2))}, r"well 'w' data: .*shape \(n, 3\)"),
        ({"refine_length": -2}, "well 'w' refine_length = -2: must be a positive length"),
        ({"name": None}, r"\[\[well\]\] name = None"),
    ],
)
def test_well_fields_are_checked(fields, match):
    with pytest.raises(ModelError, match=match):
        WellSpec(**{"name": "w", "data": [[0, 0, 0], [0, 0, -1]], **fields})


def test_well_arrays_become_polylines():
    well = WellSpec("w", data=[[0, 0, 0], [0, 0, -1]])
    assert isinstance(well.data, Polyline) and well.data.name == "w" and well.data.points.shape == (2, 3)


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"material_id": -1}, r"unit 'u' material_id = -1: must be an integer in 0\.\.2147483647"),
        ({"material_id": 1.5}, "material_id = 1.5: must be an integer"),
        ({"material_id": True}, "material_id = True: must be an integer"),
        ({"material_id": 2**31}, "material_id = 2147483648: must be an integer in"),
        ({"seeds": (0.5, 0.5, 0.5)}, r"seeds = \(0.5, 0.5, 0.5\): must be a list of \[x, y, z\] points"),
        ({"seeds": ((0.5, 0.5),)}, r"unit 'u' seed #1 = \(0.5, 0.5\): must be a list of 3 finite numbers"),
        ({"seeds": ((0.5, 0.5, 0.5), (0, np.nan, 0))}, "seed #2 = .*must be a list of 3 finite numbers"),
        ({"seeds": 7}, "seeds = 7: must be a list"),
    ],
)
def test_unit_fields_are_checked(fields, match):
    with pytest.raises(ModelError, match=match):
        UnitSpec(**{"name": "u", "material_id": 1, **fields})


def test_unit_seeds_become_float_tuples():
    unit = UnitSpec("u", np.int32(2), [np.array([0, 1, 2]), [0.5, 0.5, 0.5]])
    assert unit.material_id == 2 and type(unit.material_id) is int
    assert unit.seeds == ((0.0, 1.0, 2.0), (0.5, 0.5, 0.5))
    assert all(type(v) is float for seed in unit.seeds for v in seed)


def test_model_level_checks():
    top = SurfaceSpec("top", data=CLOUD)
    well = WellSpec("w", data=[[0.5, 0.5, 1.0], [0.5, 0.5, 0.0]])
    with pytest.raises(ModelError, match=r"model 'm' has no \[\[surface\]\]"):
        _model(surfaces=())
    with pytest.raises(ModelError, match=r"two \[\[surface\]\] entries are named 'top'"):
        _model(surfaces=(top, top))
    with pytest.raises(ModelError, match=r"two \[\[well\]\] entries are named 'w'"):
        _model(wells=(well, well))
    with pytest.raises(ModelError, match=r"two \[\[unit\]\] entries are named 'u'"):
        _model(units=(UnitSpec("u", 1), UnitSpec("u", 2)))
    with pytest.raises(ModelError, match=r"material_id \[1\] used by more than one \[\[unit\]\]"):
        _model(units=(UnitSpec("u", 1), UnitSpec("v", 1)))
    with pytest.raises(ModelError, match=r"surfaces must be a list of SurfaceSpec"):
        _model(surfaces=("top",))
    with pytest.raises(ModelError, match="domain must be a Box, got list"):
        _model(domain=[0, 0, 0, 1, 1, 1])
    with pytest.raises(ModelError, match=r"\[model\] name = ''"):
        _model(name="")


def test_bounded_by_must_name_another_fault_of_the_model():
    fault = SurfaceSpec("F", role="fault", data=CLOUD)
    with pytest.raises(ModelError, match=r"surface 'top' bounded_by = \['G'\]: \['G'\] is not a fault.*\['F'\]"):
        _model(surfaces=(SurfaceSpec("top", data=CLOUD, bounded_by=("G",)), fault))
    with pytest.raises(ModelError, match=r"\['other'\] is not a fault"):
        _model(surfaces=(SurfaceSpec("top", data=CLOUD, bounded_by=("other",)), SurfaceSpec("other", data=CLOUD)))
    with pytest.raises(ModelError, match=r"surface 'F' bounded_by = \['F'\]: \['F'\] is not a fault"):
        _model(surfaces=(replace(fault, bounded_by=("F",)),))
    model = _model(surfaces=(SurfaceSpec("top", data=CLOUD, bounded_by=("F",)), fault))
    assert model.surfaces[0].bounded_by == ("F",)


def test_tetwild_with_wells_is_refused_when_the_model_is_built():
    well = WellSpec("W1", data=[[0.5, 0.5, 1.0], [0.5, 0.5, 0.0]])
    model = _model(wells=(well,))
    with pytest.raises(ModelError, match=r'mesher = "tetwild" cannot keep \[\[well\]\] \'W1\''):
        replace(model, mesh=replace(model.mesh, mesher="tetwild"))
    assert replace(model, wells=(), mesh=MeshOptions(mesher="tetwild")).mesh.mesher == "tetwild"


def test_seeds_must_lie_in_the_domain():
    with pytest.raises(ModelError, match=r"unit 'u': seed \[2.0, 0.5, 0.5\] lies outside the domain box"):
        _model(units=(UnitSpec("u", 1, ((2.0, 0.5, 0.5),)),))
    assert _model(domain=None, units=(UnitSpec("u", 1, ((2.0, 0.5, 0.5),)),)).domain is None


def test_a_model_without_domain_is_refused_only_when_meshed():
    model = _model(domain=None)
    with pytest.raises(ModelError, match=r"model 'm' has no \[domain\] box; give `box = "):
        model.require_domain()
    assert _model(mesh=MeshOptions(refine_length=0.1)).require_domain() is BOX
    with pytest.raises(ModelError, match=r"\[mesh\] refine_length = 50 is longer than the domain box"):
        _model().require_domain()  # the default 50 in a unit box: refused when meshed, not when built


def test_export_formats_are_checked_in_one_place():
    assert _model(export="exodus").export == ("exodus",)
    with pytest.raises(ModelError, match=r"\[export\] formats: \['nastran'\] are not available; choose from"):
        _model(export=("vtu", "nastran"))
    with pytest.raises(ModelError, match=r"--format: \['x'\] are not available"):
        export_formats(["x"], label="--format")
    assert export_formats(list(EXPORT_FORMATS)) == EXPORT_FORMATS


@pytest.mark.parametrize(
    "lower, upper, match",
    [
        ((0, 0), (1, 1, 1), "give two corners of 3 numbers each"),
        ((0, 0, "a"), (1, 1, 1), "give two corners of 3 numbers each"),
        ((0, 0, np.nan), (1, 1, 1), "not finite"),
        ((0, 2, 0), (1, 1, 1), r"empty \(ymin 2 >= ymax 1\); give \[xmin, ymin, zmin, xmax, ymax, zmax\]"),
    ],
)
def test_box_is_checked(lower, upper, match):
    with pytest.raises(ModelError, match=match):
        Box(lower, upper)


def test_box_grown_and_shifted():
    grown = BOX.grown(0.5)
    assert grown.lower == (-0.5, -0.5, -0.5) and grown.upper == (1.5, 1.5, 1.5)
    assert BOX.shifted([1, 0, 0]).lower == (1.0, 0.0, 0.0)
    assert all(type(v) is float for v in BOX.shifted(np.ones(3)).upper)


def test_shifted_model_moves_data_seeds_and_domain_together():
    model = _model(units=(UnitSpec("u", 1, ((0.5, 0.5, 0.5),)),))
    moved = model.shifted((1e5, 2e6, 0))
    assert moved.units[0].seeds == ((100000.5, 2000000.5, 0.5),)
    assert moved.domain.lower == (1e5, 2e6, 0.0)


# --- realizations and the content hash (foldmesh batch) ---


def test_realization_is_checked():
    from foldmesh.model import Realization

    assert Realization(3, 2) == Realization(seed=3, index=2)
    for bad in ({"seed": -1}, {"index": 1.5}, {"seed": True}):
        with pytest.raises(ModelError, match="realization (seed|index) = .*: must be an integer >= 0"):
            Realization(**bad)
    with pytest.raises(ModelError, match="realization must be a Realization, got tuple"):
        Model("m", (SurfaceSpec("top", data=CLOUD),), realization=(1, 2))


def test_model_hash_follows_content_not_paths(tmp_path):
    from foldmesh.model import Realization, load_model, model_hash

    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "top.xyz").write_text("0 0 -5\n10 0 -5\n0 10 -4\n10 10 -6\n")
        (tmp_path / folder / "m.toml").write_text('[model]\nname = "m"\n[domain]\nbox = [0, 0, -10, 10, 10, 0]\n'
                                                  '[[surface]]\nname = "top"\nsource = "top.xyz"\n')
    a, b = load_model(tmp_path / "a" / "m.toml"), load_model(tmp_path / "b" / "m.toml")
    assert model_hash(a) == model_hash(b)  # a copy elsewhere is the same model
    assert model_hash(replace(a, mesh=replace(a.mesh, refine_length=3.0))) != model_hash(a)
    assert model_hash(replace(a, realization=Realization(0, 1))) != model_hash(replace(a, realization=Realization(0, 2)))
    (tmp_path / "b" / "top.xyz").write_text("0 0 -5\n10 0 -5\n0 10 -4\n10 10 -7\n")
    assert model_hash(b) != model_hash(a)  # the data changed
    in_memory = Model("m", (SurfaceSpec("top", data=CLOUD),))
    moved = Model("m", (SurfaceSpec("top", data=PointCloud(CLOUD.points + 1.0)),))
    assert model_hash(in_memory) != model_hash(moved)


def test_a_realization_moves_each_uncertain_surface_vertically_by_its_own_field():
    from foldmesh.geometry.random_field import depth_field, field_seed
    from foldmesh.io.load import load_surface
    from foldmesh.model import Realization
    from foldmesh.tol import Tolerance

    rng = np.random.default_rng(5)
    points = np.column_stack([rng.random((300, 2)) * 1000.0, rng.normal(-500.0, 3.0, 300)])
    uncertain = SurfaceSpec("top", data=PointCloud(points), depth_sigma=20.0, correlation_length=300.0)
    certain = SurfaceSpec("base", data=PointCloud(points))
    tol = Tolerance(scale=1500.0)
    for origin in (np.zeros(3), np.array([5.5e5, 7.8e6, -1e4])):  # UTM: the same local perturbation
        plain = load_surface(replace(uncertain, data=PointCloud(points + origin)), origin=origin, tol=tol).points
        moved = load_surface(replace(uncertain, data=PointCloud(points + origin)), origin=origin, tol=tol,
                             realization=Realization(1, 4)).points
        np.testing.assert_array_equal(moved[:, :2], plain[:, :2])
        expected = depth_field(plain[:, :2], sigma=20.0, correlation_length=300.0, seed=field_seed(1, 4, "top"))
        np.testing.assert_allclose(moved[:, 2] - plain[:, 2], expected, atol=2 * tol.quantum(tol.data_grid))
        assert 5.0 < np.std(moved[:, 2] - plain[:, 2]) < 60.0
    unchanged = load_surface(certain, origin=np.zeros(3), tol=tol, realization=Realization(1, 4)).points
    np.testing.assert_array_equal(unchanged, load_surface(certain, origin=np.zeros(3), tol=tol).points)


def test_the_stratigraphy_table_and_auto_smoothing_are_read(base):
    doc = _doc(surface=[{"name": "a", "source": "a.xyz", "smoothing": "auto"},
                        {"name": "F", "source": "a.xyz", "role": "fault"}, {"name": "b", "source": "a.xyz"}],
               stratigraphy={"order": ["b", "a"], "relations": {"b": "erode"}, "on_crossing": "error"})
    model = model_from_dict(doc, base=base)
    assert model.surfaces[0].smoothing == "auto"
    column = model.stratigraphy
    assert column.order == ("b", "a") and column.on_crossing == "error"
    assert column.relation("b") == "erode" and column.relation("a") == "conformable"
    default = model_from_dict(_doc(), base=base).stratigraphy
    assert default.order is None and default.relations == () and default.on_crossing == "resolve"
    assert hash(column) == hash(replace(column))  # a model read from a file stays hashable
