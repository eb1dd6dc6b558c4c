"""Exodus II writer (``mesh.exo``) through netCDF4, as MOOSE and ParaView read it.

meshio's Exodus writer drops cell data and writes no side sets, so foldmesh
writes the netCDF variables of the Exodus II format itself (the Exodus II
manual, "Implementation of EXODUS II with netCDF"):

* one element block per material (``connect<b>``, ``elem_type = "TETRA"``
  with 4 nodes per element: Exodus's TETRA4; meshio 5.3 cannot read the
  spelling "TETRA4", libMesh/MOOSE, VTK and SEACAS read both),
  block id (``eb_prop1``) = material id, name (``eb_names``) = unit name;
  elements are numbered block by block, and ``elem_num_map`` gives each one's
  cell index in ``mesh.vtu`` plus one;
* one side set per model surface (``elem_ss<s>``, ``side_ss<s>``), id
  (``ss_prop1``) = facet marker, name (``ss_names``) = surface name; the element
  of an internal surface's side is the one chosen by :mod:`foldmesh.io.sides`;
* one node set per well (``node_ns<w>``, ``ns_names``), ids 1, 2, ...

The file is netCDF 64-bit offset ("large model", separate ``coordx/y/z``),
the format every Exodus reader opens; integers are 32-bit.
"""

from __future__ import annotations

import logging

import numpy as np

from foldmesh.errors import InputError

__all__ = ["write_exodus", "EXODUS_VERSION"]

log = logging.getLogger(__name__)

EXODUS_VERSION = np.float32(8.03)
_MAX_NAME = 255  # Exodus names are at most 255 characters (len_name = 256)
_INT32_MAX = np.iinfo(np.int32).max
_LEN_NAME = 256  # the len_name dimension: names of up to 255 bytes and a terminator


def write_exodus(path, points: np.ndarray, tets: np.ndarray, material_ids: np.ndarray,
                 block_names: dict[int, str], side_sets: list[tuple[int, str, np.ndarray, np.ndarray]],
                 node_sets: list[tuple[str, np.ndarray]] = (), *, title: str = "foldmesh") -> None:
    """Write a tetrahedral mesh with element blocks, side sets and node sets.

    Parameters
    ----------
    path : path-like
    points : (n, 3) float
    tets : (m, 4) int
        0-based, positively oriented.
    material_ids : (m,) int
        Material of each tet; one element block per distinct value.
    block_names : dict
        Material id -> block name.
    side_sets : list of (id, name, tets (j,) int, sides (j,) int)
        0-based tet indices (into ``tets``) and Exodus side numbers 1..4.
    node_sets : list of (name, nodes (j,) int)
        0-based node indices.
    title : str

    Raises
    ------
    InputError
        The mesh is too large for 32-bit Exodus indices.
    """
    import netCDF4

    points = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    material_ids = np.asarray(material_ids)
    if len(points) >= _INT32_MAX or len(tets) >= _INT32_MAX:
        raise InputError(f"{path}: {len(points)} nodes / {len(tets)} elements exceed the 32-bit Exodus indices; "
                         "write VTU or Gmsh instead, or mesh coarser")
    blocks = np.unique(material_ids)
    order = np.argsort(material_ids, kind="stable")  # Exodus numbers elements block by block
    position = np.empty(len(tets), dtype=np.int64)
    position[order] = np.arange(len(tets))
    names = ([block_names.get(int(b), f"block_{int(b)}") for b in blocks] + [s[1] for s in side_sets]
             + [n[0] for n in node_sets])
    longest = max([len(n.encode("utf-8")) for n in names] + [32])
    with netCDF4.Dataset(str(path), "w", format="NETCDF3_64BIT_OFFSET") as nc:
        # netCDF-3 rewrites the file whenever it goes back from data to define
        # mode, so every dimension and variable is defined before any is written.
        nc.set_fill_off()
        nc.setncatts({
            "api_version": EXODUS_VERSION, "version": EXODUS_VERSION,
            "floating_point_word_size": np.int32(8), "file_size": np.int32(1),
            "maximum_name_length": np.int32(min(longest, _MAX_NAME)), "int64_status": np.int32(0),
            "title": title[:80],
        })
        dims = {
            "len_string": 33, "len_line": 81, "four": 4, "len_name": _LEN_NAME, "time_step": None,
            "num_dim": 3, "num_nodes": len(points), "num_elem": len(tets), "num_el_blk": len(blocks),
        }
        if side_sets:
            dims["num_side_sets"] = len(side_sets)
        if node_sets:
            dims["num_node_sets"] = len(node_sets)
        for name, size in dims.items():
            nc.createDimension(name, size)
        out = _Definitions(nc)
        nc.createVariable("time_whole", "f8", ("time_step",))
        out.text("coor_names", "num_dim", ["X", "Y", "Z"])
        for axis, key in enumerate(("coordx", "coordy", "coordz")):
            out.var(key, "f8", ("num_nodes",), points[:, axis])
        out.var("elem_num_map", "i4", ("num_elem",), (order + 1).astype(np.int32))
        _define_blocks(out, tets, material_ids, blocks, order, names[: len(blocks)])
        if side_sets:
            _define_side_sets(out, side_sets, position)
        if node_sets:
            _define_node_sets(out, node_sets)
        out.write()


class _Definitions:
    """netCDF variables defined now and written all at once at the end (see :func:`write_exodus`)."""

    def __init__(self, nc):
        self.nc = nc
        self.pending: list[tuple] = []

    def var(self, key, dtype, dimensions, values, **attrs):
        v = self.nc.createVariable(key, dtype, dimensions)
        for attr, value in attrs.items():
            v.setncattr(attr, value)
        self.pending.append((v, values))

    def ids(self, prefix, dim, values):
        self.var(f"{prefix}_status", "i4", (dim,), np.ones(len(values), dtype=np.int32))
        self.var(f"{prefix}_prop1", "i4", (dim,), np.asarray(values, dtype=np.int32), name="ID")

    def text(self, key, dim, strings):
        self.var(key, "S1", (dim, "len_name"), _chars(strings, _LEN_NAME))

    def write(self):
        for v, values in self.pending:
            v[:] = values


def _define_blocks(out: _Definitions, tets, material_ids, blocks, order, names) -> None:
    """One element block per material, elements in block order."""
    out.ids("eb", "num_el_blk", blocks)
    out.text("eb_names", "num_el_blk", names)
    start = 0
    for b, block in enumerate(blocks, start=1):
        count = int(np.count_nonzero(material_ids == block))
        out.nc.createDimension(f"num_el_in_blk{b}", count)
        out.nc.createDimension(f"num_nod_per_el{b}", 4)
        out.var(f"connect{b}", "i4", (f"num_el_in_blk{b}", f"num_nod_per_el{b}"),
                (tets[order[start:start + count]] + 1).astype(np.int32), elem_type="TETRA")
        start += count


def _define_side_sets(out: _Definitions, side_sets, position) -> None:
    """One side set per surface: Exodus element numbers (block order) and local side numbers."""
    out.ids("ss", "num_side_sets", [s[0] for s in side_sets])
    out.text("ss_names", "num_side_sets", [s[1] for s in side_sets])
    for s, (_, _, elems, sides) in enumerate(side_sets, start=1):
        out.nc.createDimension(f"num_side_ss{s}", len(elems))
        out.var(f"elem_ss{s}", "i4", (f"num_side_ss{s}",),
                (position[np.asarray(elems, dtype=np.int64)] + 1).astype(np.int32))
        out.var(f"side_ss{s}", "i4", (f"num_side_ss{s}",), np.asarray(sides, dtype=np.int32))


def _define_node_sets(out: _Definitions, node_sets) -> None:
    """One node set per well, ids 1, 2, ..."""
    out.ids("ns", "num_node_sets", np.arange(1, len(node_sets) + 1))
    out.text("ns_names", "num_node_sets", [n[0] for n in node_sets])
    for w, (_, nodes) in enumerate(node_sets, start=1):
        out.nc.createDimension(f"num_nod_ns{w}", len(nodes))
        out.var(f"node_ns{w}", "i4", (f"num_nod_ns{w}",), (np.asarray(nodes, dtype=np.int64) + 1).astype(np.int32))


def _chars(names: list[str], width: int) -> np.ndarray:
    """Names as a (len(names), width) array of single bytes, NUL-padded (the Exodus name layout)."""
    import netCDF4

    encoded = []
    for name in names:
        raw = name.encode("utf-8")
        if len(raw) > _MAX_NAME:
            log.warning("Exodus name %r is longer than %d bytes and was cut", name, _MAX_NAME)
        encoded.append(raw[:_MAX_NAME])
    return netCDF4.stringtochar(np.array(encoded, dtype=f"S{width}"))
