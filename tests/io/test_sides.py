"""Local face numbering (OpenGeoSys, Exodus) and the choice of side of internal surfaces."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from foldmesh.io.sides import (
    EXODUS_TET_SIDES,
    OGS_TET_FACES,
    bulk_sides,
    exodus_side_ids,
    ogs_face_ids,
    opposite_vertex,
)
from foldmesh.geometry.quality import tet_volumes

EVEN_PERMUTATIONS = [np.array(p) for p in itertools.permutations(range(4)) if np.linalg.det(np.eye(4)[list(p)]) > 0]


@settings(max_examples=60, deadline=None)
@given(corners=st.lists(st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3), min_size=4, max_size=4),
       perm=st.integers(0, len(EVEN_PERMUTATIONS) - 1), face=st.integers(0, 3))
def test_face_tables_name_the_face_and_wind_it_outward(corners, perm, face):
    points = np.array(corners, dtype=float)
    tet = np.arange(4)[None, :]
    volume = tet_volumes(points, tet)[0]
    scale = np.ptp(points, axis=0).max()
    if not abs(volume) > 1e-6 * scale**3:
        return  # degenerate
    if volume < 0:
        tet = tet[:, [1, 0, 2, 3]]
    tet = tet[:, EVEN_PERMUTATIONS[perm]]  # still positive, other vertex order
    opposite = np.array([face])
    tri = np.delete(tet[0], face)[None, :]
    assert opposite_vertex(tet, np.array([0]), tri).tolist() == [face]
    ogs_nodes = tet[0, OGS_TET_FACES[ogs_face_ids(opposite)[0]]]
    exo_nodes = tet[0, EXODUS_TET_SIDES[exodus_side_ids(opposite)[0] - 1]]
    assert set(ogs_nodes.tolist()) == set(exo_nodes.tolist()) == set(tri[0].tolist())
    # Both conventions wind the face outward: the apex lies behind its normal.
    apex = points[tet[0, face]]
    for nodes in (ogs_nodes, exo_nodes):
        a, b, c = points[nodes]
        assert np.dot(np.cross(b - a, c - a), apex - a) < 0


def _sheet_with_tets(points, faces, flip, seed=0):
    """Two synthetic tets per face, apexes on either side; the stored winding randomly flipped."""
    rng = np.random.default_rng(seed)
    a, b, c = (points[faces[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    centre = (a + b + c) / 3
    k = len(faces)
    apex = np.vstack([centre + 0.1 * n, centre - 0.1 * n])
    all_points = np.vstack([points, apex])
    above = np.column_stack([faces, len(points) + np.arange(k)])  # positive: apex on the + side
    below = np.column_stack([faces[:, [0, 2, 1]], len(points) + k + np.arange(k)])
    tets = np.vstack([above, below])
    assert np.all(tet_volumes(all_points, tets) > 0)
    stored = np.where(flip[:, None], faces[:, [0, 2, 1]], faces)
    order = rng.random(k) < 0.5
    face_tets = np.where(order[:, None], np.column_stack([np.arange(k), k + np.arange(k)]),
                         np.column_stack([k + np.arange(k), np.arange(k)]))
    return all_points, tets, stored, face_tets


def _recumbent_fold(n_theta=24, n_y=6):
    """A C-shaped (overturned) sheet: upper limb, hinge, lower limb; triangles wound outward."""
    theta = np.linspace(-0.5 * np.pi, 0.5 * np.pi, n_theta)  # from the lower limb through the hinge
    y = np.linspace(0.0, 1.0, n_y)
    tt, yy = np.meshgrid(theta, y, indexing="ij")
    points = np.column_stack([np.cos(tt).ravel(), yy.ravel(), np.sin(tt).ravel()])
    idx = np.arange(n_theta * n_y).reshape(n_theta, n_y)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], axis=-1).reshape(-1, 4)
    faces = np.vstack([quads[:, [0, 2, 1]], quads[:, [0, 3, 2]]])
    return points, faces


def test_an_overturned_fold_keeps_one_side_across_the_hinge():
    points, faces = _recumbent_fold()
    rng = np.random.default_rng(1)
    flip = rng.random(len(faces)) < 0.5
    pts, tets, stored, face_tets = _sheet_with_tets(points, faces, flip)
    sides = bulk_sides(pts, tets, stored, np.ones(len(faces), dtype=int), face_tets)
    oriented = sides.nodes
    # Coherent: every interior edge is run once in each direction.
    half = np.concatenate([oriented[:, [0, 1]], oriented[:, [1, 2]], oriented[:, [2, 0]]])
    directed = {tuple(e) for e in half.tolist()}
    assert len(directed) == len(half)
    interior = {tuple(sorted(e)) for e in half.tolist() if tuple(e[::-1]) in directed}
    assert len(interior) > len(faces)  # most edges are interior
    # The whole sheet chose the same side: all normals point outward of the C, or all inward.
    a, b, c = (pts[oriented[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    radial = (a + b + c) / 3 * [1, 0, 1]
    signs = np.sign(np.einsum("ij,ij->i", normal, radial))
    assert abs(signs.sum()) == len(faces)
    # The bulk tet is the one the oriented normal points away from.
    apex = pts[tets[sides.bulk, sides.opposite]]
    assert np.all(np.einsum("ij,ij->i", normal, apex - a) < 0)


def test_a_tilted_plane_points_up_whatever_the_stored_winding():
    xy = np.random.default_rng(2).random((40, 2))
    from scipy.spatial import Delaunay

    faces = Delaunay(xy).simplices
    points = np.column_stack([xy, 0.3 * xy[:, 0] - 0.2 * xy[:, 1]])
    for seed in range(3):
        flip = np.random.default_rng(seed).random(len(faces)) < 0.5
        pts, tets, stored, face_tets = _sheet_with_tets(points, faces, flip, seed)
        sides = bulk_sides(pts, tets, stored, np.full(len(faces), 7), face_tets)
        a, b, c = (pts[sides.nodes[:, k]] for k in range(3))
        assert np.all(np.cross(b - a, c - a)[:, 2] > 0)
