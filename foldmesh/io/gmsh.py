"""Gmsh MSH 4.1 writer (``mesh.msh``, ASCII) with named physical groups.

* one volume entity and one 3D physical group per material: physical tag
  ``material_id + 1`` (Gmsh tags must be positive; the name says which unit);
* one surface entity and one 2D physical group per model surface: physical
  tag = facet marker, name = surface name;
* one curve entity and one 1D physical group per well: physical tag = the
  well's position in the model + 1 (its ``WellIDs`` value in ``wells.vtu``
  plus one), name = well name; its elements are 2-node lines on the mesh
  nodes (each segment is an edge of the tetrahedra);
* every element block belongs to exactly one entity and one physical group,
  so meshio reads one cell block per group with ``gmsh:physical`` and
  ``gmsh:geometrical`` cell data; all nodes are one block of the first
  volume entity (meshio's ``gmsh:dim_tags``).

Tetrahedra are numbered 1..m material by material (stable in ``mesh.vtu``'s
order), triangles follow, surface by surface, then the well segments, well by
well.
"""

from __future__ import annotations

import numpy as np

from foldmesh.io.text import format_rows as _block

__all__ = ["write_gmsh", "GMSH_TET", "GMSH_TRIANGLE", "GMSH_LINE"]

GMSH_LINE = 1
GMSH_TRIANGLE = 2
GMSH_TET = 4


def _name(text: str) -> str:
    return '"' + text.replace('"', "'") + '"'


def write_gmsh(path, points: np.ndarray, tets: np.ndarray, material_ids: np.ndarray,
               material_names: dict[int, str], faces: np.ndarray, facet_markers: np.ndarray,
               surface_names: dict[int, str], wells: dict[str, np.ndarray] | None = None) -> None:
    """Write tetrahedra, marked triangles and well segments as MSH 4.1 with physical names.

    Parameters
    ----------
    path : path-like
    points : (n, 3) float
    tets : (m, 4) int
        0-based.
    material_ids : (m,) int
    material_names : dict
        Material id -> name.
    faces : (k, 3) int
        0-based marked triangles.
    facet_markers : (k,) int
        Positive surface ids.
    surface_names : dict
        Facet marker -> name.
    wells : dict, optional
        Well name -> (s, 2) 0-based node ids of its segments, in model order.
    """
    points = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    faces = np.asarray(faces, dtype=np.int64)
    materials = np.unique(material_ids)
    markers = np.unique(facet_markers)
    curves = [(k, name, np.asarray(seg, dtype=np.int64).reshape(-1, 2)) for k, (name, seg)
              in enumerate((wells or {}).items(), start=1)]
    parts = ["$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"]
    physical = [f"1 {k} {_name(name)}\n" for k, name, _ in curves]
    physical += [f"3 {int(m) + 1} {_name(material_names.get(int(m), f'material_{int(m)}'))}\n" for m in materials]
    physical += [f"2 {int(s)} {_name(surface_names.get(int(s), f'surface_{int(s)}'))}\n" for s in markers]
    parts.append(f"$PhysicalNames\n{len(physical)}\n{''.join(physical)}$EndPhysicalNames\n")
    # Entities: curves 1..W (wells), surfaces tagged by their marker, volumes 1..M; bounding boxes of their
    # elements. A curve's entry ends with its (zero) bounding points.
    lines = [f"0 {len(curves)} {len(markers)} {len(materials)}\n"]
    for k, _, seg in curves:
        lo, hi = _bounds(points, seg)
        lines.append(f"{k} {_coords(lo)} {_coords(hi)} 1 {k} 0\n")
    for s in markers:
        lo, hi = _bounds(points, faces[facet_markers == s])
        lines.append(f"{int(s)} {_coords(lo)} {_coords(hi)} 1 {int(s)} 0\n")
    for v, m in enumerate(materials, start=1):
        lo, hi = _bounds(points, tets[material_ids == m])
        lines.append(f"{v} {_coords(lo)} {_coords(hi)} 1 {int(m) + 1} 0\n")
    parts.append("$Entities\n" + "".join(lines) + "$EndEntities\n")
    n = len(points)
    tags = np.arange(1, n + 1)
    parts.append(f"$Nodes\n1 {n} 1 {n}\n3 1 0 {n}\n")
    parts.append(_block("%d\n", tags[:, None]))
    parts.append(_block("%.17g %.17g %.17g\n", points))
    parts.append("$EndNodes\n")
    blocks = len(materials) + len(markers) + len(curves)
    total = len(tets) + len(faces) + sum(len(seg) for _, _, seg in curves)
    parts.append(f"$Elements\n{blocks} {total} 1 {total}\n")
    next_tag = 1
    for v, m in enumerate(materials, start=1):
        sel = tets[material_ids == m] + 1
        parts.append(f"3 {v} {GMSH_TET} {len(sel)}\n")
        ids = np.arange(next_tag, next_tag + len(sel))[:, None]
        parts.append(_block("%d %d %d %d %d\n", np.hstack([ids, sel])))
        next_tag += len(sel)
    for s in markers:
        sel = faces[facet_markers == s] + 1
        parts.append(f"2 {int(s)} {GMSH_TRIANGLE} {len(sel)}\n")
        ids = np.arange(next_tag, next_tag + len(sel))[:, None]
        parts.append(_block("%d %d %d %d\n", np.hstack([ids, sel])))
        next_tag += len(sel)
    for k, _, seg in curves:
        parts.append(f"1 {k} {GMSH_LINE} {len(seg)}\n")
        ids = np.arange(next_tag, next_tag + len(seg))[:, None]
        parts.append(_block("%d %d %d\n", np.hstack([ids, seg + 1])))
        next_tag += len(seg)
    parts.append("$EndElements\n")
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.writelines(parts)


def _bounds(points: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    used = points[np.unique(cells)] if cells.size else np.zeros((1, 3))
    return used.min(axis=0), used.max(axis=0)


def _coords(xyz: np.ndarray) -> str:
    return " ".join(f"{float(v):.17g}" for v in xyz)
