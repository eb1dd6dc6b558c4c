"""Unit seeds checked against the PLC, before the volume mesher runs.

A seed on a surface names no compartment, and two units whose seeds lie in
one compartment cannot both have it; both used to surface only after TetGen.
:func:`side_components` labels the two sides of every PLC triangle by the
compartment boundary they belong to: around every edge the incident triangles
are sorted by angle, and the facing sides of angular neighbours bound the same
wedge of space (a free edge joins the two sides of its triangle).  A seed's
compartment boundary is the side of the first triangle a ray from the seed
meets.  Sides with one label always face one compartment, so two seeds seeing
the same label share a compartment (exact).  A compartment can also be bounded
by several labels (a floating closed surface inside it), so different labels do
not prove different compartments: those cases are left to
:func:`foldmesh.volume.find_regions`, which checks again on the mesh.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from foldmesh.datatypes import PLC
from foldmesh.errors import ModelError
from foldmesh.geometry.proximity import closest_on_triangles
from foldmesh.tol import Tolerance

__all__ = ["side_components", "seed_sides", "check_seeds"]


def side_components(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Label of each side of each triangle: its compartment boundary; shape (t, 2) (front = along the normal).

    Parameters
    ----------
    vertices : (n, 3) float
    triangles : (t, 3) int
    """
    t = len(triangles)
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    # Every (edge, triangle) incidence: the edge's sorted end points and the triangle's third vertex.
    corner = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])
    ends = np.sort(np.concatenate([triangles[:, corner[k, :2]] for k in range(3)]), axis=1)
    third = np.concatenate([triangles[:, corner[k, 2]] for k in range(3)])
    owner = np.tile(np.arange(t), 3)
    u, v = vertices[ends[:, 0]], vertices[ends[:, 1]]
    axis = v - u
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    reference = np.where(np.abs(axis[:, [0]]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(axis, reference)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(axis, e1)
    r = vertices[third] - u
    angle = np.arctan2(np.einsum("ij,ij->i", r, e2), np.einsum("ij,ij->i", r, e1))
    # Which side of the triangle faces increasing angle: the front when its normal points along axis x r.
    towards = np.where(np.einsum("ij,ij->i", normals[owner], np.cross(axis, r)) > 0, 0, 1)
    key = ends[:, 0].astype(np.int64) * len(vertices) + ends[:, 1]
    order = np.lexsort((angle, key))
    key, owner, towards = key[order], owner[order], towards[order]
    first = np.r_[True, key[1:] != key[:-1]]
    starts = np.flatnonzero(first)
    group = np.cumsum(first) - 1
    position = np.arange(len(key))
    following = position + 1
    last = np.r_[key[1:] != key[:-1], True]
    following[last] = starts[group[last]]
    # The wedge from one triangle to the next around the edge: side facing up of the first, down of the next.
    side_up = 2 * owner + towards
    side_down = 2 * owner[following] + (1 - towards[following])
    graph = coo_matrix((np.ones(len(key)), (side_up, side_down)), shape=(2 * t, 2 * t))
    _, labels = connected_components(graph, directed=False)
    return labels.reshape(t, 2)


def seed_sides(vertices: np.ndarray, triangles: np.ndarray, seeds: np.ndarray, nearest: np.ndarray) -> np.ndarray:
    """For each seed, the (triangle, side) first met by a ray from it to its nearest triangle's centroid; (q, 2).

    The ray meets the PLC first at a side that faces the seed's compartment.
    Side 0 is the front (the normal's side).  -1 where the ray met nothing
    (cannot happen for a seed off the PLC; kept for robustness).  ``nearest``
    (q,) is each seed's nearest triangle (:func:`closest_on_triangles`).
    """
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    normals = np.cross(e1, e2)
    out = np.full((len(seeds), 2), -1, dtype=np.int64)
    for k, (seed, target) in enumerate(zip(seeds, nearest)):  # a handful of seeds, each vectorised over triangles
        direction = (a[target] + b[target] + c[target]) / 3.0 - seed
        p = np.cross(direction, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = seed - a
        bu = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        bv = (q @ direction) * inv
        hit = np.einsum("ij,ij->i", e2, q) * inv
        slack = 1e-9
        valid = ok & (bu >= -slack) & (bv >= -slack) & (bu + bv <= 1 + slack) & (hit > 0) & (hit <= 1 + slack)
        valid[target] = True  # the target is met at its centroid (hit = 1) at the latest
        hit = np.where(valid, hit, np.inf)
        hit[target] = min(hit[target], 1.0)
        first = int(np.argmin(hit))
        out[k] = first, 0 if normals[first] @ direction < 0 else 1
    return out


def check_seeds(plc: PLC, units, names: dict, *, tol: Tolerance, origin) -> None:
    """Refuse unit seeds that lie on a PLC surface, or that share a compartment with another unit's seed.

    Parameters
    ----------
    plc : PLC
        Local coordinates.
    units : sequence of UnitSpec
        Seeds in the same local coordinates.
    names : dict
        Facet marker -> surface name.
    tol : Tolerance
    origin : (3,) float
        The local frame's origin in the user's frame (messages give user coordinates).

    Raises
    ------
    ModelError
        Naming the unit(s), the seed in user coordinates, and the fix.
    """
    owners = [(unit.name, np.asarray(seed, dtype=float)) for unit in units for seed in unit.seeds]
    if not owners or len(plc.triangles) == 0:
        return
    origin = np.asarray(origin, dtype=float)
    seeds = np.array([seed for _, seed in owners])
    distance, nearest = closest_on_triangles(plc.vertices, plc.triangles, seeds)
    on = np.flatnonzero(distance <= tol.snap_distance)
    if on.size:
        k = int(on[0])
        surface = names.get(int(plc.markers[nearest[k]]), "?")
        raise ModelError(f"unit {owners[k][0]!r}: seed {_user(seeds[k], origin)} lies on the surface {surface!r} "
                         f"(within {distance[k]:.3g}); a seed must lie inside the compartment it names — move it off "
                         "the surface, into the unit")
    labels = side_components(plc.vertices, plc.triangles)
    sides = seed_sides(plc.vertices, plc.triangles, seeds, nearest)
    seen: dict[int, int] = {}
    for k, (triangle, side) in enumerate(sides.tolist()):
        label = int(labels[triangle, side])
        other = seen.setdefault(label, k)
        if owners[other][0] != owners[k][0]:
            raise ModelError(f"units {owners[other][0]!r} and {owners[k][0]!r} have seeds in the same compartment "
                             f"(seeds {_user(seeds[other], origin)} and {_user(seeds[k], origin)}, found from the "
                             "PLC before meshing); move one seed across the surface that separates the units")


def _user(point: np.ndarray, origin: np.ndarray) -> list[float]:
    """A local point in the user's frame, as plain numbers."""
    return [float(f"{c:.10g}") for c in np.asarray(point, dtype=float) + origin]
