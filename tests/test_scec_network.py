"""Real fault networks mesh together: intersecting finite faults of the SCEC Community Fault Model (UTM metres).

Each intersecting pair of the six faults in ``data/scec_cfm/`` is meshed in a box around both (1 km margin, top at
sea level, so Whittier and Newport-Inglewood are cut by the top wall) at refine lengths 8, 4, 2 and 1 km (8x), and
all six together (Newport-Inglewood split into its eight pieces) at 8, 4 and 2 km.  In each mesh every fault is
recovered from its facet markers with its input area (clipped to the box), each pair's intersection is made of
tetrahedron edges that lie on both input faults, every fault is two-sided, and the same model moved to the box's
corner gives the same mesh.  The coarsest length runs in the normal suite, the finer ones are marked slow.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from foldmesh.geometry.intersect import chain_segments, intersect_meshes
from foldmesh.geometry.quality import triangle_areas
from foldmesh.io import read
from foldmesh.model import Box, MeshOptions, Model, SurfaceSpec
from foldmesh.plc.arrangement import WELD_REACH
from foldmesh.tol import LOOP_SNAP
from helpers import distance_to_triangles, tet_face_keys

SCEC = Path(__file__).resolve().parents[1] / "data" / "scec_cfm"
FILES = {"Compton": "CLEP-LABS", "Elysian": "CLEP-PHLS", "Whittier": "WHIT", "Newport": "NIRC", "COYT": "COYT",
         "PuenteLA": "PHTS-LABS"}
MARGIN = 1000.0
TOP = 0.0
#: Every pair of the six that meets (the others are kilometres apart; tests/plc/test_scec_intersections.py).
#: Newport-Inglewood is eight pieces (Newport.1 ... Newport.8) that cross each other and run along Compton.
PAIRS = [("Whittier", "COYT"), ("Elysian", "Whittier"), ("Compton", "Newport")]
PAIR_PARAMS = [pytest.param(p, id="x".join(p)) for p in PAIRS]
LENGTHS = [pytest.param(8000.0, id="8km"), pytest.param(4000.0, id="4km", marks=pytest.mark.slow),
           pytest.param(2000.0, id="2km", marks=pytest.mark.slow),
           pytest.param(1000.0, id="1km", marks=pytest.mark.slow)]
#: Every pair at 8, 4 and 2 km (4x); at 1 km only the hardest pair (Compton x Newport-Inglewood): the other two mesh
#: there too (benchmarks/bench_scec_network.py) but cost the suite a minute it does not have (15 min budget).
PAIR_LENGTHS = [pytest.param(pair.values[0], length.values[0], id=f"{length.id}-{pair.id}", marks=length.marks)
                for pair in PAIR_PARAMS for length in LENGTHS
                if length.values[0] > 1000.0 or pair.values[0] == ("Compton", "Newport")]


def source(name: str):
    (path,) = [p for p in SCEC.glob("*.ts") if FILES[name] in p.name]
    return read(path, name=name)


def network_model(names, length: float, *, shift=(0.0, 0.0, 0.0)) -> Model:
    surfaces = {n: source(n) for n in names}
    points = np.vstack([s.vertices for s in surfaces.values()])
    lower, upper = np.floor(points.min(axis=0) - MARGIN), np.ceil(points.max(axis=0) + MARGIN)
    upper[2] = TOP
    specs = tuple(SurfaceSpec(n, role="fault", extend=False, data=s) for n, s in surfaces.items())
    # TetGen's mesh as it is (no MMG optimisation, which keeps every marked face and is tested in tests/volume):
    # the facts checked here are the network's, and the optimisation of the slivers where Newport-Inglewood's
    # splays cross at small angles takes a minute a mesh (benchmarks/bench_scec_network.py runs the default).
    options = MeshOptions(refine_length=length, optimize="none")
    model = Model("network", specs, domain=Box(tuple(lower), tuple(upper)), mesh=options)
    return model.shifted(shift) if any(shift) else model


@lru_cache(maxsize=None)
def meshed(names: tuple, length: float, shifted: bool = False):
    from foldmesh.pipeline import mesh

    model = network_model(names, length)
    if shifted:
        model = network_model(names, length, shift=tuple(-np.asarray(model.domain.lower)))
    return model, mesh(model)


def clipped_area(vertices: np.ndarray, faces: np.ndarray, top: float) -> float:
    """Area of the triangles below ``z = top`` (each triangle clipped by the plane, exactly)."""
    tri = vertices[faces]
    total = 0.0
    above = tri[:, :, 2] > top
    total += triangle_areas(vertices, faces[~above.any(axis=1)]).sum()
    for k in np.flatnonzero(above.any(axis=1) & ~above.all(axis=1)):
        polygon = []
        for a, b in zip(tri[k], np.roll(tri[k], -1, axis=0)):
            if a[2] <= top:
                polygon.append(a)
            if (a[2] <= top) != (b[2] <= top):
                polygon.append(a + (top - a[2]) / (b[2] - a[2]) * (b - a))
        polygon = np.array(polygon)
        fan = np.column_stack([np.zeros(len(polygon) - 2, int), np.arange(1, len(polygon) - 1),
                               np.arange(2, len(polygon))])
        total += triangle_areas(polygon, fan).sum()
    return float(total)


def markers_of(result, name: str) -> list[int]:
    """The facet markers of a fault: its own, or those of its pieces (``NAME.1`` ... ``NAME.k``)."""
    found = [k for k, v in result.surface_names.items() if v == name or v.startswith(f"{name}.")]
    assert found, name
    return found


def fault_faces(result, name: str) -> np.ndarray:
    return result.faces[np.isin(result.facet_markers, markers_of(result, name))]


def check_faults(result, names, length: float) -> None:
    """Each fault recovered from its markers with its input area (clipped to the box), two-sided, on its input."""
    for name in names:
        data = source(name)
        faces = fault_faces(result, name)
        area = triangle_areas(result.points, faces).sum()
        expected = clipped_area(data.vertices, data.faces, TOP)
        # Triangulated sources keep their input triangles (refined), so the area is the input's, clipped.
        assert area == pytest.approx(expected, rel=1e-3 if length <= 2000 else 1e-2)
        # Two-sided: a tetrahedron on both sides of every fault triangle.
        sides = result.face_tets[np.isin(result.facet_markers, markers_of(result, name))]
        assert np.all(sides >= 0)
        # Every fault triangle lies on the input fault: a refinement of its triangles, except that an input vertex
        # or edge within the weld reach of a line node (two snap distances, 2e-3 refine lengths) goes through that
        # node, so the surface follows the input within that reach there (measured: at most 1.1e-3).
        centroids = result.points[faces].mean(axis=1)
        sample = centroids[:: max(len(centroids) // 300, 1)]
        reach = WELD_REACH * LOOP_SNAP * length
        assert distance_to_triangles(sample, data.vertices, data.faces).max() <= reach


def check_intersection(model, result, pair, length: float) -> None:
    """The pair's intersection polylines are tetrahedron edges on both faults, covering the exact intersection."""
    a, b = (source(n) for n in pair)
    diagonal = model.domain.diagonal
    edges = {}
    for name in pair:
        faces = fault_faces(result, name)
        e = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        edges[name] = {tuple(row) for row in e.tolist()}
    shared = np.array(sorted(edges[pair[0]] & edges[pair[1]]))
    assert len(shared) > 0
    # Edges of both faults' triangles are edges of the tetrahedral mesh.
    tet_edges = np.sort(result.tets[:, [0, 1, 0, 2, 0, 3, 1, 2, 1, 3, 2, 3]].reshape(-1, 2), axis=1)
    assert {tuple(r) for r in shared.tolist()} <= {tuple(r) for r in tet_edges.tolist()}
    ends = result.points[np.unique(shared)]
    # Points along every edge (the ends excluded), 1/16 of it apart.
    steps = np.linspace(0.0, 1.0, 17)[1:-1, None, None]
    along = (result.points[shared[:, 0]] * (1.0 - steps) + result.points[shared[:, 1]] * steps).reshape(-1, 3)
    for surface in (a, b):
        # Every node on both faults within 1e-6 of the diagonal (the arrangement welds a node only where it stays
        # on every surface of its lines, and puts a node where a line crosses an input edge on that edge) ...
        assert distance_to_triangles(ends, surface.vertices, surface.faces).max() <= 1e-6 * diagonal
        # ... and every edge between them too: a weld that would make a chord across a bend of the input triangles
        # is left out (nodes metres apart stay; the conform stage flips the slivers Triangle leaves along them).
        assert distance_to_triangles(along, surface.vertices, surface.faces).max() <= 1e-6 * diagonal
    # They cover the faults' exact intersection inside the box: the same length, and every exact node on them.
    segments, _ = intersect_meshes(a.vertices, a.faces, b.vertices, b.faces, tol=1e-10 * diagonal)
    lines = chain_segments(segments, tol=1e-9 * diagonal)
    exact = sum(float(np.linalg.norm(np.diff(p[p[:, 2] <= TOP], axis=0), axis=1).sum()) for p, _ in lines)
    meshed_length = float(np.linalg.norm(np.diff(result.points[shared], axis=1)[:, 0], axis=1).sum())
    assert meshed_length == pytest.approx(exact, rel=1e-3)


@pytest.mark.parametrize(("pair", "length"), PAIR_LENGTHS)
def test_pair_meshes_with_its_areas_and_two_sides(pair, length):
    model, result = meshed(pair, length)
    check_faults(result, pair, length)


@pytest.mark.parametrize(("pair", "length"), PAIR_LENGTHS)
def test_pair_intersection_is_made_of_mesh_edges_on_both_faults(pair, length):
    model, result = meshed(pair, length)
    check_intersection(model, result, pair, length)


@pytest.mark.parametrize("length", LENGTHS[:3])  # 8, 4, 2 km: at 1 km a second mesh of each pair costs a minute
@pytest.mark.parametrize("pair", PAIR_PARAMS)
def test_pair_meshes_identically_at_the_box_corner(pair, length):
    model, utm = meshed(pair, length)
    _, local = meshed(pair, length, shifted=True)
    np.testing.assert_array_equal(utm.tets, local.tets)
    np.testing.assert_array_equal(utm.facet_markers, local.facet_markers)
    np.testing.assert_array_equal(utm.faces, local.faces)
    np.testing.assert_allclose(local.points + np.asarray(model.domain.lower), utm.points, rtol=0,
                               atol=1e-9 * model.domain.diagonal)


def test_a_fault_face_set_is_a_face_set_of_the_tets():
    _, result = meshed(PAIRS[0], 8000.0)
    keys = {tuple(r) for r in tet_face_keys(result.tets).tolist()}
    assert {tuple(r) for r in np.sort(result.faces, axis=1).tolist()} <= keys


FIVE = ("Compton", "Elysian", "Whittier", "COYT", "PuenteLA")


@pytest.mark.parametrize("length", [pytest.param(8000.0, id="8km"), pytest.param(2000.0, id="2km",
                                                                               marks=pytest.mark.slow)])
def test_five_faults_mesh_as_one_network(length):
    model, result = meshed(FIVE, length)
    for name in FIVE:
        data = source(name)
        area = triangle_areas(result.points, fault_faces(result, name)).sum()
        assert area == pytest.approx(clipped_area(data.vertices, data.faces, TOP), rel=1e-3 if length <= 2000 else 1e-2)
        assert np.all(result.face_tets[np.isin(result.facet_markers, markers_of(result, name))] >= 0)


SIX = tuple(FILES)
SIX_LENGTHS = [pytest.param(8000.0, id="8km"), pytest.param(4000.0, id="4km", marks=pytest.mark.slow),
               pytest.param(2000.0, id="2km", marks=pytest.mark.slow)]


@pytest.mark.parametrize("length", SIX_LENGTHS)
def test_six_faults_with_newport_inglewood_split_mesh_as_one_network(length):
    model, result = meshed(SIX, length)
    assert sum(name.startswith("Newport.") for name in result.surface_names.values()) == 8
    check_faults(result, SIX, length)
    for pair in PAIRS:
        check_intersection(model, result, pair, length)


@pytest.mark.slow
def test_six_faults_mesh_identically_at_the_box_corner():
    model, utm = meshed(SIX, 8000.0)
    _, local = meshed(SIX, 8000.0, shifted=True)
    np.testing.assert_array_equal(utm.tets, local.tets)
    np.testing.assert_array_equal(utm.faces, local.faces)
    np.testing.assert_array_equal(utm.facet_markers, local.facet_markers)
    np.testing.assert_allclose(local.points + np.asarray(model.domain.lower), utm.points, rtol=0,
                               atol=1e-9 * model.domain.diagonal)
