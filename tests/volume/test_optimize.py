"""The optimisation stage: MMG + local repair keep every marked triangle, compartment and well edge."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.datatypes import PLC
from foldmesh.errors import MeshingError, ModelError
from foldmesh.geometry.quality import dihedral_angles, radius_edge_ratio, tet_volumes
from foldmesh.model import MeshOptions
from foldmesh.volume import optimize, tetrahedralize
from foldmesh.volume.improve import improve_tets, tet_scores
from foldmesh.volume.optimization import face_pairs
from foldmesh.volume.volume_mesh import VolumeMesh
from helpers import cube_tets, tet_face_keys

_TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


def _layered_box_with_well():
    """A 4 x 3 x 2 box split by a wavy internal surface at z ~ 1 (marker 7), crossed by a vertical well."""
    n = 9
    xs, ys = np.linspace(0, 4, n), np.linspace(0, 3, n)
    levels = (0.0, None, 2.0)
    pts, tris, marks = [], [], []
    grid = {}
    for k, z in enumerate(levels):
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                height = 1.0 + 0.15 * np.sin(1.7 * x) * np.cos(2.1 * y) if z is None else z
                grid[k, i, j] = len(pts)
                pts.append([x, y, height])
    for k, marker in ((0, 1), (1, 7), (2, 2)):
        for j in range(n - 1):
            for i in range(n - 1):
                a, b, c, d = grid[k, i, j], grid[k, i + 1, j], grid[k, i + 1, j + 1], grid[k, i, j + 1]
                tris += [[a, b, c], [a, c, d]]
                marks += [marker, marker]
    # Walls: quads between consecutive levels along the four sides.
    sides = [[(i, 0) for i in range(n)], [(n - 1, j) for j in range(n)], [(i, n - 1) for i in range(n)][::-1],
             [(0, j) for j in range(n)][::-1]]
    for s, side in enumerate(sides):
        for k in (0, 1):
            for (i0, j0), (i1, j1) in zip(side[:-1], side[1:]):
                p, q = grid[k, i0, j0], grid[k, i1, j1]
                r, t = grid[k + 1, i1, j1], grid[k + 1, i0, j0]
                tris += [[p, q, r], [p, r, t]]
                marks += [3 + s, 3 + s]
    # A well from (1.9, 1.4, 0.3) to (2.1, 1.6, 1.7) in four segments (its nodes are PLC vertices).
    first = len(pts)
    pts += np.linspace([1.9, 1.4, 0.3], [2.1, 1.6, 1.7], 5).tolist()
    segments = np.column_stack([np.arange(first, first + 4), np.arange(first + 1, first + 5)])
    pts = np.array(pts)
    return PLC(pts, np.array(tris), np.array(marks), segments)


@pytest.fixture(scope="module")
def meshed():
    """TetGen's mesh of the layered box (child process), and the MMG optimisation of it (child process)."""
    plc = _layered_box_with_well()
    # Keep only well segments that stay on one side of the internal surface (z < 0.8 here).
    below = plc.vertices[plc.segments].max(axis=1)[:, 2] < 0.8
    plc = PLC(plc.vertices, plc.triangles, plc.markers, plc.segments[below])
    tetra = tetrahedralize(plc, max_volume=0.01)
    return plc, tetra, optimize(tetra, plc, method="mmg", min_dihedral=10.0, radius_edge_bound=2.0)


def test_tetgen_leaves_slivers_that_mmg_removes(meshed):
    """On this small box (surface triangles as large as the tets) a few tets with all four corners on surfaces stay
    poor; the demos reach >= 10 degrees everywhere (tests/test_pipeline.py)."""
    _, tetra, result = meshed
    before = dihedral_angles(tetra.points, tetra.tets).min(axis=1)
    assert result.method == "mmg" and result.warnings == []
    after = dihedral_angles(result.mesh.points, result.mesh.tets).min(axis=1)
    assert after.min() > 2 * before.min()
    assert (after < 10).sum() * 3 <= (before < 10).sum()
    assert np.percentile(radius_edge_ratio(result.mesh.points, result.mesh.tets), 99) <= 2.0


def test_marked_triangles_compartments_and_wells_are_kept(meshed):
    plc, tetra, result = meshed
    out = result.mesh
    volumes = tet_volumes(out.points, out.tets)
    assert volumes.min() > 0
    # The PLC's vertices come first, at their exact coordinates.
    np.testing.assert_array_equal(out.points[:len(plc.vertices)], plc.vertices)
    # The same triangles (same vertex ids, same markers, same order), each a face of the new tets.
    np.testing.assert_array_equal(out.faces, tetra.faces)
    np.testing.assert_array_equal(out.face_markers, tetra.face_markers)
    keys = {tuple(k) for k in tet_face_keys(out.tets).tolist()}
    assert all(tuple(sorted(f)) in keys for f in out.faces.tolist())
    for row, (a, b) in zip(out.faces, out.face_tets):
        assert set(row) < set(out.tets[a]) and (b < 0 or set(row) < set(out.tets[b]))
    # Compartment volumes unchanged to 1e-9; the two sides of the internal surface differ.
    comps_before = np.round(tetra.attributes).astype(int)
    comps = np.round(out.attributes).astype(int)
    before = tet_volumes(tetra.points, tetra.tets)
    for c in np.unique(comps_before):
        assert volumes[comps == c].sum() == pytest.approx(before[comps_before == c].sum(), rel=1e-9)
    internal = out.face_markers == 7
    assert np.all(comps[out.face_tets[internal, 0]] != comps[out.face_tets[internal, 1]])
    # Every well segment is still an edge.
    edges = {tuple(sorted(e)) for t in out.tets.tolist() for e in ((t[0], t[1]), (t[0], t[2]), (t[0], t[3]),
                                                                   (t[1], t[2]), (t[1], t[3]), (t[2], t[3]))}
    assert len(plc.segments) and all(tuple(sorted(s)) in edges for s in plc.segments.tolist())


def test_same_input_gives_the_same_mesh(meshed):
    plc, tetra, result = meshed
    again = optimize(tetra, plc, method="mmg", min_dihedral=10.0, radius_edge_bound=2.0, isolate=False)
    np.testing.assert_array_equal(again.mesh.points, result.mesh.points)
    np.testing.assert_array_equal(again.mesh.tets, result.mesh.tets)


@pytest.mark.parametrize("damage", ["lost", "moved"])
def test_a_single_lost_or_moved_marked_triangle_is_refused(meshed, damage, monkeypatch):
    """If one marked triangle vanished (two coplanar wall triangles re-split along the other diagonal: volumes
    unchanged) or one of its vertices moved, the TetGen mesh is kept with a warning."""
    plc, tetra, _ = meshed
    from foldmesh.volume import optimization

    real = optimization.improve_tets

    def broken(points, tets, refs, free, **kw):
        points, tets, refs = real(points, tets, refs, free, **kw)
        if damage == "moved":
            points = points.copy()
            points[int(tetra.faces[0, 0])] += 1e-3
        else:
            tets = _flip_one_marked_triangle(points, tets, tetra.faces)
        return points, tets, refs

    monkeypatch.setattr(optimization, "improve_tets", broken)
    result = optimize(tetra, plc, method="mmg", min_dihedral=10.0, radius_edge_bound=2.0, isolate=False)
    assert result.method == "none (fallback)" and result.mesh is tetra
    assert len(result.warnings) == 1 and "TetGen's mesh kept" in result.warnings[0]
    assert ("moved" if damage == "moved" else "no longer faces") in result.warnings[0]


def _flip_one_marked_triangle(points, tets, faces):
    """Two bottom-wall triangles (z = 0) that share an edge and whose tets share the apex, re-split along the
    other diagonal of their quad: the same volume, but both marked triangles are gone (pairs already gone in an
    earlier pass are skipped)."""
    bottom = np.flatnonzero(np.all(points[faces][:, :, 2] == 0.0, axis=1))
    keys = tet_face_keys(tets)
    owner = np.tile(np.arange(len(tets)), 4)
    lookup = {tuple(k): int(o) for k, o in zip(keys.tolist(), owner.tolist())}
    for i in bottom.tolist():
        for j in bottom.tolist():
            shared = set(faces[i]) & set(faces[j])
            if i < j and len(shared) == 2 and all(tuple(sorted(faces[k])) in lookup for k in (i, j)):
                ti, tj = lookup[tuple(sorted(faces[i]))], lookup[tuple(sorted(faces[j]))]
                apex = set(tets[ti]) - set(faces[i])
                if apex == set(tets[tj]) - set(faces[j]):
                    a, b = sorted(shared)
                    c, d = (set(faces[i]) - shared).pop(), (set(faces[j]) - shared).pop()
                    out = tets.copy()
                    out[ti], out[tj] = [a, c, d, apex.pop()], [b, c, d, list(set(tets[tj]) - set(faces[j]))[0]]
                    for t in (ti, tj):
                        if tet_volumes(points, out[t:t + 1])[0] < 0:
                            out[t, :2] = out[t, 1::-1]
                    return out
    raise AssertionError("no two bottom triangles share an apex")


def test_method_none_and_tetgen_return_the_mesh_unchanged(meshed):
    plc, tetra, _ = meshed
    for method in ("none", "tetgen"):
        result = optimize(tetra, plc, method=method, min_dihedral=10.0, radius_edge_bound=2.0)
        assert result.mesh is tetra and result.method == method


def test_face_pairs_refuses_a_non_manifold_mesh():
    points, tets = cube_tets((1, 1, 1))
    with pytest.raises(MeshingError, match="face-manifold"):
        face_pairs(np.vstack([tets, tets[:1]]))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.05, 0.3))
def test_repair_never_lowers_the_worst_score_and_keeps_the_volume(seed, jitter):
    """Random interior perturbations of a cube mesh: the repair keeps boundary vertices and the total volume,
    and the worst score does not drop."""
    points, tets = cube_tets((4, 4, 4))
    rng = np.random.default_rng(seed)
    interior = np.all((points > 1e-9) & (points < 1 - 1e-9), axis=1)
    moved = points.copy()
    moved[interior] += rng.uniform(-jitter, jitter, (interior.sum(), 3)) / 4
    keep = tet_volumes(moved, tets) > 0
    if not keep.all():
        moved = points  # a perturbation that inverts a tet is not a mesh; repair the unperturbed one
    before = tet_scores(moved, tets, min_dihedral=30.0, max_radius_edge=2.0).min()
    out_points, out_tets, refs = improve_tets(moved, tets, np.zeros(len(tets), int), interior, min_dihedral=30.0,
                                              max_radius_edge=2.0)
    np.testing.assert_array_equal(out_points[:len(moved)][~interior], moved[~interior])  # new vertices follow
    assert tet_volumes(out_points, out_tets).min() > 0
    assert tet_volumes(out_points, out_tets).sum() == pytest.approx(1.0, rel=1e-12)
    assert tet_scores(out_points, out_tets, min_dihedral=30.0, max_radius_edge=2.0).min() >= before - 1e-12
    assert len(refs) == len(out_tets)


def test_mesh_options_validate_optimize_and_min_dihedral():
    assert MeshOptions().optimize == "mmg" and MeshOptions().min_dihedral == 10.0
    with pytest.raises(ModelError, match="optimize"):
        MeshOptions(optimize="fast")
    for bad in (0.0, -1.0, 75.0, float("nan"), "10"):
        with pytest.raises(ModelError, match="min_dihedral"):
            MeshOptions(min_dihedral=bad)


def _long_octahedron():
    """An octahedron stretched along x (corners +-2.5, +-1, +-1) cut into the four tets around its long diagonal
    (radius-edge 3.16); every corner is fixed and every hull triangle marked, as when all four corners of a tet
    lie on surfaces."""
    points = np.array([[2.5, 0, 0], [-2.5, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    ring = [2, 4, 3, 5]
    tets = np.array([[0, 1, ring[i], ring[(i + 1) % 4]] for i in range(4)])
    tets[tet_volumes(points, tets) < 0] = tets[tet_volumes(points, tets) < 0][:, [1, 0, 2, 3]]
    hull = np.array([[a, ring[i], ring[(i + 1) % 4]] for a in (0, 1) for i in range(4)])
    return points, tets, hull


@pytest.mark.parametrize("moves", ["all", "no edge removal", "neither"])
def test_a_tet_with_all_corners_fixed_is_repaired_by_edge_removal_or_insertion(moves, monkeypatch):
    """No corner may move and no marked face flip: the old moves (smoothing, collapse, 2-3 and 3-2 flips) leave
    the tets as they are; a 4-4 edge removal swaps to a short diagonal, and a new vertex inside (an edge split,
    placed where the worst new tet is best) also meets the bound."""
    from foldmesh.volume import improve

    points, tets, hull = _long_octahedron()
    assert radius_edge_ratio(points, tets).max() > 3
    if moves != "all":
        monkeypatch.setattr(improve, "_MAX_RING", 3)
    if moves == "neither":
        monkeypatch.setattr(improve, "_insert", lambda mesh, t: False)
        monkeypatch.setattr(improve, "_star", lambda mesh, t: False)
    out_points, out_tets, _ = improve_tets(points, tets, np.zeros(4, int), np.zeros(6, bool), min_dihedral=10.0,
                                           max_radius_edge=2.0, keep_faces=hull)
    np.testing.assert_array_equal(out_points[:6], points)
    volumes = tet_volumes(out_points, out_tets)
    assert volumes.min() > 0 and volumes.sum() == pytest.approx(tet_volumes(points, tets).sum(), rel=1e-12)
    keys = {tuple(k) for k in tet_face_keys(out_tets).tolist()}
    assert all(tuple(sorted(f)) in keys for f in hull.tolist())
    ratio = radius_edge_ratio(out_points, out_tets).max()
    if moves == "neither":
        assert len(out_tets) == 4 and ratio > 3
    else:
        assert ratio <= 2.0
        # Edge removal keeps the six corners (a short diagonal); insertion adds one vertex inside, joined to the
        # eight hull triangles.
        assert (len(out_points), len(out_tets)) == ((6, 4) if moves == "all" else (7, 8))
        if moves != "all":
            assert np.all(np.abs(out_points[6]) < [2.5, 1, 1])


def _wedge(angle=60.0, spacing=50.0, rows=(14.7, 45.0), length=300.0):
    """A prism around the x axis between two marked half-planes at ``angle`` (markers 1 and 2: a fault meeting a
    horizon), closed by an outer face (3) and end caps (4).  Each plane's first row of vertices is ``rows[0]`` from
    the axis, halfway between the axis vertices (``spacing`` apart): triangles of base 50 and height 14.7 on both
    planes, as where fault_offset's fault meets a horizon at refine 50.  Returns a PLC, every vertex on a surface."""
    turn = np.radians(angle)
    directions = {1: np.array([0.0, 1.0, 0.0]), 2: np.array([0.0, np.cos(turn), np.sin(turn)])}
    axis_x = np.arange(-length / 2, length / 2 + 1e-9, spacing)
    mid_x = np.concatenate([[axis_x[0]], axis_x[:-1] + spacing / 2, [axis_x[-1]]])
    points, triangles, markers = [[x, 0.0, 0.0] for x in axis_x], [], []

    def row(xs, r, direction):
        ids = list(range(len(points), len(points) + len(xs)))
        points.extend([[x, 0.0, 0.0] + r * direction for x in xs])
        return ids

    def strip(lower, upper, marker):  # triangles between two rows, in order of x
        i = j = 0
        while i < len(lower) - 1 or j < len(upper) - 1:
            if j == len(upper) - 1 or (i < len(lower) - 1 and points[lower[i + 1]][0] <= points[upper[j + 1]][0]):
                triangles.append([lower[i], lower[i + 1], upper[j]])
                i += 1
            else:
                triangles.append([lower[i], upper[j + 1], upper[j]])
                j += 1
            markers.append(marker)

    axis, outer = list(range(len(axis_x))), {}
    for marker, direction in directions.items():
        first, second = row(mid_x, rows[0], direction), row(axis_x, rows[1], direction)
        strip(axis, first, marker)
        strip(first, second, marker)
        outer[marker] = first, second
    strip(outer[1][1], outer[2][1], 3)
    for end in (0, -1):
        o, p1, a, b, p2 = axis[end], outer[1][0][end], outer[1][1][end], outer[2][1][end], outer[2][0][end]
        triangles += [[o, p1, p2], [p1, a, p2], [p2, a, b]]
        markers += [4, 4, 4]
    return PLC(np.array(points), np.array(triangles), np.array(markers), np.zeros((0, 2), np.int64))


@pytest.mark.parametrize("star", [False, True])
def test_star_insertion_repairs_the_tets_between_two_marked_planes_at_60_degrees(star, monkeypatch):
    """Every corner on a surface and two faces marked (one on each plane): smoothing, collapse, flips and the fixed
    cavities of a one-vertex insertion leave the wedge's tets at radius-edge 2.02; one new vertex joined to a cavity
    grown for it (star insertion) meets the bounds, with every marked triangle kept."""
    from foldmesh.volume import improve

    plc = _wedge()
    tetra = tetrahedralize(plc)
    assert len(tetra.points) == len(plc.vertices)  # TetGen added no vertex: nothing is free
    if not star:
        monkeypatch.setattr(improve, "_star", lambda mesh, t: False)
    free = np.zeros(len(tetra.points), dtype=bool)
    points, tets, _ = improve_tets(tetra.points, tetra.tets, np.zeros(len(tetra.tets), int), free,
                                   min_dihedral=10.0, max_radius_edge=2.0, keep_faces=tetra.faces)
    np.testing.assert_array_equal(points[:len(plc.vertices)], plc.vertices)
    volumes = tet_volumes(points, tets)
    assert volumes.min() > 0 and volumes.sum() == pytest.approx(tet_volumes(tetra.points, tetra.tets).sum(), rel=1e-12)
    keys = {tuple(k) for k in tet_face_keys(tets).tolist()}
    assert all(tuple(sorted(f)) in keys for f in plc.triangles.tolist())
    # The tets at the end caps (a third marked plane, 90 degrees to both) are left out: the cavity cannot cross it.
    caps = np.unique(plc.triangles[plc.markers == 4])
    away = ~np.isin(tets, caps).any(axis=1)
    ratio = radius_edge_ratio(points, tets)[away]
    if star:
        assert ratio.max() <= 2.0 and dihedral_angles(points, tets)[away].min() >= 10.0
        assert len(points) > len(plc.vertices)
    else:
        assert ratio.max() > 2.0


def test_the_repair_tries_a_hopeless_tet_once_and_a_sealed_one_never(monkeypatch):
    """With edge removal, insertion and star insertion off, the stretched octahedron (every corner fixed, every
    hull triangle marked) is hopeless; a cube of eight cells whose free centre is pushed towards a corner is not
    (smoothing moves it back), so a second sweep runs, and it skips the octahedron's tets (nothing changed around
    them); a sliver whose four faces are marked is never tried.  Work is counted in attempts (tets a sweep tries
    its moves on), not time."""
    from foldmesh.volume import improve

    octahedron, eight, hull = _long_octahedron()
    cube, cells = cube_tets((2, 2, 2))
    centre = int(np.flatnonzero(np.all(np.abs(cube - 0.5) < 1e-9, axis=1))[0])
    cube[centre] = [0.06, 0.08, 0.1]
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 0.01]], float)
    points = np.vstack([octahedron, cube + [10, 0, 0], sliver + [0, 10, 0]])
    tets = np.vstack([eight, cells + 6, [[0, 1, 2, 3]] + np.array(6 + len(cube))])
    sealed = np.sort(tets[-1][_TET_FACES], axis=1)
    free = np.zeros(len(points), dtype=bool)
    free[6 + centre] = True
    before = tet_scores(points, tets, min_dihedral=10.0, max_radius_edge=2.0)
    assert before[:4].max() < 1 and before[4:-1].min() < 1 and before[-1] < 1
    monkeypatch.setattr(improve, "_MAX_RING", 3)
    monkeypatch.setattr(improve, "_insert", lambda mesh, t: False)
    monkeypatch.setattr(improve, "_star", lambda mesh, t: False)
    tried = []
    real_flip = improve._flip
    monkeypatch.setattr(improve, "_flip", lambda mesh, t: tried.append(t) or real_flip(mesh, t))
    stats = {}
    out_points, out_tets, _ = improve_tets(points, tets, np.zeros(len(tets), int), free, min_dihedral=10.0,
                                           max_radius_edge=2.0, keep_faces=np.vstack([hull, sealed]), stats=stats)
    after = tet_scores(out_points, out_tets, min_dihedral=10.0, max_radius_edge=2.0)
    np.testing.assert_array_equal(out_tets[:4], eight)  # the octahedron is as it was
    assert after[:4].max() < 1 and after[4:-1].min() >= 1.0  # and the cube repaired
    assert tried.count(len(tets) - 1) == 0 and all(tried.count(t) == 1 for t in range(4))
    assert stats["skipped"] >= 4 + 1 and stats["attempts"] == len(tried) <= improve._WORK * int(np.sum(before < 1))


def test_the_work_is_bounded_where_the_moves_keep_splitting_poor_tets(monkeypatch):
    """Two marked planes at 8 degrees, every corner on them: insertions raise the worst tet a little at a time and
    leave several poor tets in place of one, so each sweep finds more; the attempts stop at :data:`_WORK` per poor
    tet at the start (above a floor for small cases), however many sweeps are allowed (without the bound they grow
    with the sweeps: 509 here), and the result still never lowers the worst score or loses a marked triangle."""
    from foldmesh.volume import improve

    tetra = tetrahedralize(_wedge(angle=8.0, rows=(14.7, 30.0), length=200.0))
    args = (tetra.points, tetra.tets, np.zeros(len(tetra.tets), int), np.zeros(len(tetra.points), bool))
    kwargs = {"min_dihedral": 10.0, "max_radius_edge": 2.0, "keep_faces": tetra.faces, "passes": 12}
    poor = int(np.sum(tet_scores(tetra.points, tetra.tets, min_dihedral=10.0, max_radius_edge=2.0) < 1))
    monkeypatch.setattr(improve, "_MIN_WORK", 0)  # the floor (1000 attempts) is above this small case's 509
    improve_module_work = improve._WORK
    bounded, unbounded = {}, {}
    points, tets, _ = improve_tets(*args, **kwargs, stats=bounded)
    monkeypatch.setattr(improve, "_WORK", 1000)
    improve_tets(*args, **kwargs, stats=unbounded)
    assert bounded["attempts"] <= improve_module_work * poor < unbounded["attempts"]
    assert tet_scores(points, tets, min_dihedral=10.0, max_radius_edge=2.0).min() >= \
        tet_scores(tetra.points, tetra.tets, min_dihedral=10.0, max_radius_edge=2.0).min()
    keys = {tuple(k) for k in tet_face_keys(tets).tolist()}
    assert all(tuple(sorted(f)) in keys for f in tetra.faces.tolist())


def test_the_repair_removes_a_flat_tet_between_coplanar_marked_triangles():
    """TetGen can leave a zero-volume tet on three coplanar marked triangles (a point inside an input triangle):
    the repair flips it away (2-3 across its unmarked face), every marked triangle kept, the volume unchanged."""
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 0], [0.3, 0.3, 1], [0.3, 0.3, -1]], float)
    tets = np.array([[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 3, 5], [1, 2, 3, 5], [2, 0, 3, 5]])
    volumes = tet_volumes(points, tets)
    tets[volumes < 0] = tets[volumes < 0][:, [1, 0, 2, 3]]
    assert np.sum(tet_volumes(points, tets) == 0) == 1
    marked = np.array([[0, 1, 3], [1, 2, 3], [2, 0, 3]])
    out_points, out_tets, _ = improve_tets(points, tets, np.zeros(len(tets), int), np.zeros(len(points), bool),
                                           min_dihedral=10.0, max_radius_edge=2.0, keep_faces=marked,
                                           keep_edges=np.zeros((0, 2), int))
    volumes = tet_volumes(out_points, out_tets)
    assert volumes.min() > 0 and volumes.sum() == pytest.approx(tet_volumes(points, tets).sum(), rel=1e-12)
    keys = tet_face_keys(out_tets)
    for face in np.sort(marked, axis=1):
        assert np.sum(np.all(keys == face, axis=1)) == 2  # a tet on both sides of each marked triangle


def test_when_mmg_fails_the_local_repair_still_improves_tetgens_mesh(meshed, monkeypatch):
    """MMG exits with "Remeshing failed" on some regions (seen on the SCEC six-fault network at 1 km): the repair
    still runs on TetGen's mesh, through the same checks, and the run says so."""
    plc, tetra, _ = meshed
    from foldmesh.volume import optimization

    def failing(*args, **kwargs):
        raise MeshingError("MMG exited with code 1 (Remeshing failed)")

    monkeypatch.setattr(optimization, "_mmg_region", failing)
    result = optimize(tetra, plc, method="mmg", min_dihedral=10.0, radius_edge_bound=2.0, isolate=False)
    assert result.method == "repair (MMG failed)" and result.mesh is not tetra
    assert len(result.warnings) == 1 and "Remeshing failed" in result.warnings[0]
    before = tet_scores(tetra.points, tetra.tets, min_dihedral=10.0, max_radius_edge=2.0).min()
    after = tet_scores(result.mesh.points, result.mesh.tets, min_dihedral=10.0, max_radius_edge=2.0).min()
    assert tet_volumes(result.mesh.points, result.mesh.tets).min() > 0 and after > before
    np.testing.assert_array_equal(np.sort(result.mesh.faces, axis=1), np.sort(tetra.faces, axis=1))
