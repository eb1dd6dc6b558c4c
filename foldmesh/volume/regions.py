"""Compartments of a tetrahedral mesh and their materials."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from foldmesh.errors import ModelError
from foldmesh.geometry.locate import locate_points

__all__ = ["locate_points", "assign_materials", "Regions", "find_regions", "bounding_surfaces"]

log = logging.getLogger(__name__)


def assign_materials(
    points: np.ndarray,
    tets: np.ndarray,
    compartments: np.ndarray,
    units,
    *,
    neighbours: dict[int, list[str]],
    origin=(0.0, 0.0, 0.0),
) -> tuple[np.ndarray, list[dict], list[str]]:
    """Give every compartment a material.

    Parameters
    ----------
    points : (n, 3) float
    tets : (m, 4) int
    compartments : (m,) int
        Compartment of each tetrahedron.
    units : sequence of UnitSpec
        Units with their material ids and seed points.
    neighbours : dict
        Names of the surfaces bounding each compartment, for naming unseeded ones.
    origin : (3,) float
        Origin of the points' frame in the user's frame: messages give seeds there.

    Returns
    -------
    material_ids : (m,) int
    materials : list of dict
        ``material_id``, ``name``, ``compartments``, ``seeded``.
    warnings : list of str
    """
    labels = np.unique(compartments)
    owner: dict[int, tuple[str, int]] = {}
    seeds = [(unit, seed) for unit in units for seed in unit.seeds]
    # All seeds in one search: the tets' bounding boxes are computed once.
    found = locate_points(points, tets, np.array([seed for _, seed in seeds], dtype=float).reshape(-1, 3))
    for (unit, local), tet in zip(seeds, found):
        seed = [float(f"{c:.10g}") for c in np.add(local, origin)]
        if tet < 0:
            raise ModelError(f"unit {unit.name!r}: seed {seed} lies outside the meshed domain; "
                             "move it inside the unit it names")
        comp = int(compartments[tet])
        if comp in owner and owner[comp][0] != unit.name:
            raise ModelError(f"units {owner[comp][0]!r} and {unit.name!r} have seeds in the same compartment "
                             f"(seed {seed}); move one seed across the surface that separates them")
        owner[comp] = (unit.name, unit.material_id)
    materials: dict[int, dict] = {}
    for unit in units:
        comps = sorted(c for c, (name, _) in owner.items() if name == unit.name)
        if comps:
            materials[unit.material_id] = {"material_id": unit.material_id, "name": unit.name,
                                           "compartments": comps, "seeded": True}
        else:
            log.warning("unit %r has no seed inside the mesh; it gets no tetrahedra", unit.name)
    next_id = max([u.material_id for u in units], default=-1) + 1
    warnings = []
    comp_material = {}
    owned = {u.name for u in units}
    for comp in labels.tolist():
        if comp in owner:
            comp_material[comp] = owner[comp][1]
            continue
        # The name becomes an Exodus block and a Gmsh physical name: a plain identifier. What bounds the
        # compartment goes to summary.json as its description.
        name = f"unit_{next_id}" if f"unit_{next_id}" not in owned else f"unit_{next_id}_unseeded"
        description = f"bounded by {', '.join(neighbours.get(comp, [])) or 'nothing marked'}"
        materials[next_id] = {"material_id": next_id, "name": name, "description": description,
                              "compartments": [comp], "seeded": False}
        comp_material[comp] = next_id
        if units:
            warnings.append(f"compartment {comp} is reached by no unit seed; it gets material {next_id} "
                            f"({name}, {description})")
        next_id += 1
    keys = np.array(sorted(comp_material), dtype=np.int64)
    values = np.array([comp_material[k] for k in keys.tolist()], dtype=np.int64)
    material_ids = values[np.searchsorted(keys, compartments)] if len(compartments) else np.zeros(0, np.int64)
    for w in warnings:
        log.warning(w)
    return material_ids, sorted(materials.values(), key=lambda m: m["material_id"]), warnings


@dataclass(frozen=True, eq=False)
class Regions:
    """The compartments of a tetrahedral mesh, its marked faces, and the material of every tetrahedron.

    Attributes
    ----------
    compartments : (m,) int
        Compartment (TetGen region attribute) of each tetrahedron.
    material_ids : (m,) int
    materials : list of dict
        ``material_id``, ``name``, ``compartments``, ``seeded``.
    warnings : list of str
    faces : (k, 3) int
        Mesh triangles on PLC facets.
    facet_markers : (k,) int
    face_tets : (k, 2) int
        Tetrahedra on both sides of each face (-1: none).
    """

    compartments: np.ndarray
    material_ids: np.ndarray
    materials: list
    warnings: list
    faces: np.ndarray
    facet_markers: np.ndarray
    face_tets: np.ndarray


def find_regions(volume_mesh, units, names: dict[int, str], *, origin=(0.0, 0.0, 0.0)) -> Regions:
    """Compartments, marked faces and materials of a meshed PLC.

    Parameters
    ----------
    volume_mesh : VolumeMesh
        From :func:`foldmesh.volume.mesh.mesh_volume`.
    units : sequence of UnitSpec
        Seeds in the mesh's coordinates.
    names : dict
        Facet marker -> surface name (to name unseeded compartments).
    origin : (3,) float
        Origin of the mesh's frame in the user's frame, for messages.
    """
    compartments = np.round(volume_mesh.attributes).astype(np.int64)
    marked = volume_mesh.face_markers > 0
    faces = volume_mesh.faces[marked]
    markers = volume_mesh.face_markers[marked]
    face_tets = volume_mesh.face_tets[marked]
    neighbours = bounding_surfaces(compartments, markers, face_tets, names)
    material_ids, materials, warnings = assign_materials(volume_mesh.points, volume_mesh.tets, compartments, units,
                                                         neighbours=neighbours, origin=origin)
    return Regions(compartments, material_ids, materials, warnings, faces, markers, face_tets)


def bounding_surfaces(compartments: np.ndarray, markers: np.ndarray, face_tets: np.ndarray,
                      names: dict[int, str]) -> dict[int, list[str]]:
    """Compartment -> sorted names of the surfaces on its boundary."""
    out: dict[int, set] = {}
    for side in (0, 1):
        has = face_tets[:, side] >= 0
        comps = compartments[face_tets[has, side]]
        for comp, marker in set(zip(comps.tolist(), markers[has].tolist())):
            out.setdefault(comp, set()).add(names.get(marker, str(marker)))
    return {c: sorted(v) for c, v in out.items()}
