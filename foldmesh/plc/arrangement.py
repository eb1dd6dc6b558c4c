"""One consistent planar arrangement of every surface's constraints, over one node table shared by all surfaces.

Each surface is triangulated in its own parameter plane with all its
constraint lines: its intersection lines with the other surfaces and the
walls, its own boundary loops (a finite surface) and, for a triangulated
source, its input edges.  Triangle keeps them only if they form a planar
straight-line graph: no two segments crossing away from a shared vertex, no
vertex on (or within a sliver of) a segment it does not end, no two vertices
a sliver apart.  Real fault networks break all three -- wavy tip lines run
along the loop that ends them, splays cross a main strand near a wall, lines
of three faults meet at triple points the resampling stepped over.

:func:`arrange_lines` makes them a planar arrangement on every surface at
once.  The nodes of all lines live in one table, so a node is the same 3D
point in every line (and every surface) it belongs to.  On each surface, in
its parameter plane, with ``eps`` = :data:`~foldmesh.tol.LOOP_SNAP` of its
refine length:

1. nodes closer than :data:`WELD_REACH` ``eps`` are welded (union-find over the whole table:
   the node moves for every surface it lies on; it takes the place of the
   node on a wall line, else on an intersection line, else on a loop) --
   except that an intersection line shorter than that keeps two nodes (its
   surfaces do cross there), and that a node stays where the weld would take
   it, or a chord of its lines, off a surface its lines lie on exactly (a
   triangulated source's input, a wall) by more than the network's snap
   distance: two nodes of a line a few metres apart across a bend of the
   input both stay (the conform stage flips away the slivers Triangle can
   leave along such a bend, :func:`foldmesh.plc.conform.unfold_line_slivers`);
2. a node within ``eps`` of a segment it does not end (a T-junction; its
   foot may lie anywhere along the segment) is inserted into that segment (a loop node moves onto the line's chord: a
   free edge gives way, an intersection line keeps its place) -- but a loop is not pinched where it passes near
   itself (a narrow finger of the surface), and a line of an exact surface takes no node off it;
3. two segments that cross get a new node at the crossing in both (on the
   line for a line and a loop, the mean of both chords' points for two
   lines: a triple point the resampling stepped over);
4. on a triangulated source, a line crossing an input edge (at the point
   where the edge pierces the line's other surface: on both), or passing
   within ``eps`` of an input vertex, gets a node there (the conform stage
   keeps the input edges, split at the line nodes on them) -- unless that is
   within the weld reach of a line node, which the conform stage uses
   instead (a node there would be welded back: the rules would cycle).

A change on one surface can create a conflict on another (a new node on a
line shared with a steep partner), so the steps repeat over all surfaces
until one whole pass changes nothing: the result is a fixed point of the
rules, and a second call returns it unchanged.  Everything is in the local
frame, ordered by line and node order, so it is deterministic and the same
for a model moved anywhere.  Lines are then cut at the loops of finite
surfaces (parts outside dropped), at nodes the arrangement put there.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from foldmesh.boundary import points_in_loop
from foldmesh.geometry.pieces import interior_edges
from foldmesh.geometry.segments import points_on_segments, polyline_segments, segment_crossings, self_crossings
from foldmesh.plc.network import Line
from foldmesh.surface import MeshSheet
from foldmesh.tol import ARRANGEMENT_PASSES, LOOP_SNAP

#: Nodes closer than this many snap distances (``LOOP_SNAP`` refine lengths) are welded.  A node within one snap
#: distance of a segment is inserted into it; one a little more than a snap distance from a segment's end, with
#: its foot near that end, leaves a sliver triangle a centimetre thick that the tetrahedral mesher's snapping
#: folds (seen on the SCEC Newport-Inglewood pieces at 1 km): welded at two, it is that end.  An input vertex of a
#: triangulated source this close to a constraint node is that node in the conform stage
#: (:func:`foldmesh.plc.conform.with_input_edges`).
WELD_REACH = 2.0
#: Line kinds, in the order a welded node takes its place from: a wall line (it stays on the wall's plane), an
#: intersection line (on both its surfaces), a boundary loop (a free edge).
WALL, LINE, LOOP = 0, 1, 2

__all__ = ["arrange_lines", "WELD_REACH"]

log = logging.getLogger(__name__)


@dataclass
class _Table:
    """The lines as chains of ids into one node table (mutable while arranging)."""

    nodes: np.ndarray
    fixed: np.ndarray
    chains: list
    closed: list
    pairs: list
    kinds: np.ndarray

    @classmethod
    def of(cls, lines: list[Line], walls) -> "_Table":
        points = np.vstack([line.points for line in lines])
        # Nodes with identical coordinates (triple points, line ends on loops) are one node, in first-seen order.
        _, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        ids = rank[inverse.ravel()]
        fixed = np.zeros(len(order), dtype=bool)
        starts = np.concatenate([[0], np.cumsum([len(line.points) for line in lines])])
        chains = [ids[starts[q]:starts[q + 1]] for q in range(len(lines))]
        for chain, line in zip(chains, lines):
            fixed[chain[line.fixed]] = True
        # A node of several lines (or visited twice) is where they meet: fixed.
        fixed[np.flatnonzero(np.bincount(ids, minlength=len(order)) > 1)] = True
        kinds = np.array([LOOP if line.pair[0] == line.pair[1] else WALL if set(line.pair) & walls else LINE
                          for line in lines])
        return cls(points[first[order]].copy(), fixed, chains, [line.closed for line in lines],
                   [line.pair for line in lines], kinds)

    def add(self, points: np.ndarray) -> np.ndarray:
        """Append fixed nodes; returns their ids."""
        ids = len(self.nodes) + np.arange(len(points))
        self.nodes = np.vstack([self.nodes, points])
        self.fixed = np.concatenate([self.fixed, np.ones(len(points), dtype=bool)])
        return ids

    def rank(self) -> np.ndarray:
        """Per node, the best (lowest) kind of the lines through it; unused nodes get LOOP + 1."""
        best = np.full(len(self.nodes), LOOP + 1)
        for chain, kind in zip(self.chains, self.kinds):
            np.minimum.at(best, chain, kind)
        return best

    def lines(self) -> list[Line]:
        out = []
        for chain, closed, pair in zip(self.chains, self.closed, self.pairs):
            fixed = np.flatnonzero(self.fixed[chain]).astype(np.int64)
            if not closed:
                fixed = np.union1d(fixed, [0, len(chain) - 1]).astype(np.int64)
            out.append(Line(pair, self.nodes[chain].copy(), closed, fixed))
        return out


def arrange_lines(lines: list[Line], loops: list[Line], sheets, *,
                  tol: float) -> tuple[list[Line], list[Line], dict]:
    """Every surface's lines made one planar arrangement in its parameter plane, nodes shared across surfaces.

    Parameters
    ----------
    lines : list of Line
        Intersection lines (each between two different sheets, walls included), resampled.
    loops : list of Line
        Boundary loops of finite sheets (``pair == (k, k)``), resampled.
    sheets : list
        For each sheet's parameter map (``to_uv``), refine length and finiteness.
    tol : float
        Absolute distance within which a line segment lies on a loop when lines are cut at the loops (the
        network's snap distance).

    Returns
    -------
    lines, loops : list of Line
        In their order (a line that collapsed to a point is dropped), lines split where they left a loop (the
        outside pieces dropped); nodes shared by several lines, crossings and welded nodes marked fixed.
        Unchanged inputs are returned as the same objects.
    cuts : dict
        Sheet index -> number of line segments dropped outside its loops.
    """
    every = lines + loops
    if not every:
        return lines, loops, {}
    walls = frozenset(k for k, sheet in enumerate(sheets) if sheet.role == "boundary")
    table = _Table.of(every, walls)
    inputs = {k: _input_geometry(sheet) for k, sheet in enumerate(sheets)
              if isinstance(sheet, MeshSheet) and sheet.keeps_input}
    # The surfaces the lines lie on exactly (a triangulated source's input triangles, a wall's plane): a weld keeps
    # every node and chord on them.  Lines on a fitted sheet were cut from its working mesh, off it already.
    exact = {k: (sheets[k], sheets[k].to_uv(edges.reshape(-1, 3)).reshape(-1, 2, 2))
             for k, (_, edges) in inputs.items()} | {k: (sheets[k], None) for k in walls}
    changed_any = False
    for _ in range(ARRANGEMENT_PASSES):
        changed = False
        changed |= _along_walls(table, sheets)
        for k, sheet in enumerate(sheets):
            changed |= _arrange_sheet(table, k, sheet, inputs.get(k), exact, tol)
        changed_any |= changed
        if not changed:
            break
    else:
        # Left as it is: the conform stage names the surface and place of a constraint it cannot keep.
        log.warning("the constraint arrangement still changed after %d passes", ARRANGEMENT_PASSES)
    if changed_any:
        keep = [q for q, chain in enumerate(table.chains) if len(chain) >= (3 if table.closed[q] else 2)]
        out, count = table.lines(), len(lines)
        lines = [out[q] for q in keep if q < count]
        loops = [out[q] for q in keep if q >= count]
    cuts: dict[int, int] = {}
    for k, sheet in enumerate(sheets):
        mine = [loop for loop in loops if loop.pair == (k, k)]
        if sheet.finite and mine:
            lines, cut = _cut_outside(lines, k, mine, sheet, tol)
            if cut:
                cuts[k] = cut
    return lines, loops, cuts


def _along_walls(table: _Table, sheets) -> bool:
    """A finite sheet's loop running along a wall (within its snap distance) past the end of its wall line joins it.

    The wall line of a sheet that pokes out of the box ends on the sheet's
    loop; where the loop then stays within ``eps`` of the wall (a fault's
    wavy top edge a few millimetres under the box top), the wall and the
    sheet would leave a sliver between them that no tetrahedron fits in.
    Those loop nodes move onto the wall's plane and become nodes of the wall
    line, so the wall shares the stretch as edges.
    """
    changed = False
    for q in np.flatnonzero(table.kinds == WALL):
        chain, pair = table.chains[q], table.pairs[q]
        walls = [k for k in pair if sheets[k].role == "boundary"]
        if table.closed[q] or len(walls) != 1 or len(chain) < 2:
            continue
        wall = sheets[walls[0]]
        sheet = pair[1] if pair[0] == walls[0] else pair[0]
        eps = LOOP_SNAP * sheets[sheet].length
        for at_start in (True, False):
            while True:
                chain = table.chains[q]
                end = chain[0] if at_start else chain[-1]
                step = _loop_neighbour(table, sheet, end, chain, wall, eps)
                if step is None:
                    break
                table.nodes[step] -= wall.offset(table.nodes[step][None])[0] * wall.frame.axes[2]
                table.fixed[step] = True
                table.chains[q] = np.concatenate([[step], chain]) if at_start else np.concatenate([chain, [step]])
                changed = True
    return changed


def _loop_neighbour(table: _Table, sheet: int, node: int, chain: np.ndarray, wall, eps: float):
    """A neighbour of ``node`` along a loop of ``sheet``, not on ``chain``, within ``eps`` of ``wall``; or None.

    A node that is also on an intersection line (where the line ends on the loop) is not one: moved onto the
    wall, it would leave the line's other surface.
    """
    on_lines = np.zeros(len(table.nodes), dtype=bool)
    for q in np.flatnonzero(table.kinds == LINE):
        on_lines[table.chains[q]] = True
    for q in np.flatnonzero(table.kinds == LOOP):
        loop = table.chains[q]
        if table.pairs[q][0] != sheet:
            continue
        for at in np.flatnonzero(loop == node):
            for nxt in (loop[(at + 1) % len(loop)], loop[at - 1]):
                if (not np.isin(nxt, chain) and not on_lines[nxt]
                        and abs(wall.offset(table.nodes[nxt][None])[0]) <= eps):
                    return int(nxt)
    return None


def _input_geometry(sheet) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated source's interior input vertices (not on its boundary) and interior edges, as (n, 3), (e, 2, 3)."""
    vertices = np.asarray(sheet.vertices, dtype=float)
    edges = interior_edges(sheet.faces)
    used = np.unique(sheet.faces)
    inner = used[~sheet.is_boundary_vertex(vertices[used])]
    return vertices[inner], vertices[edges]


def _arrange_sheet(table: _Table, k: int, sheet, inputs, exact: dict, tol: float) -> bool:
    """One pass of the rules on sheet ``k`` (welds, T-junctions, crossings, input edges); whether anything changed."""
    members = [q for q, pair in enumerate(table.pairs) if k in pair and len(table.chains[q]) >= 2]
    if not members or (len(members) < 2 and inputs is None):
        return False
    eps = LOOP_SNAP * sheet.length
    steps = [_weld(table, members, sheet, WELD_REACH * eps, exact, tol),
             _t_junctions(table, members, sheet, eps, exact, tol), _crossings(table, members, sheet),
             inputs is not None and _input_conflicts(table, members, sheet, inputs, eps, exact, k)]
    return any(steps)


def _segments(table: _Table, members: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The members' segments as node-id pairs (s, 2), with their line (s,) and index along it (s,)."""
    blocks, owners, index = [], [], []
    for q in members:
        chain = table.chains[q]
        ends = np.roll(chain, -1) if table.closed[q] else chain[1:]
        blocks.append(np.column_stack([chain[: len(ends)], ends]))
        owners.append(np.full(len(ends), q))
        index.append(np.arange(len(ends)))
    return np.vstack(blocks), np.concatenate(owners), np.concatenate(index)


def _weld(table: _Table, members: list[int], sheet, eps: float, exact: dict, tol: float) -> bool:
    """Weld the members' nodes closer than ``eps`` in the sheet's parameter plane (for every line they are on).

    A node is welded only where it and its chords to its neighbours along
    every line it is on stay within ``tol`` of the ``exact`` surfaces of
    those lines (:func:`_stays_on`): a weld that would take
    a line's node off one of its surfaces -- onto another line's node near a
    triple point that is not there -- or join two nodes of a line whose chord
    would cut across a bend of the input triangles is left out, and the nodes
    stay apart.
    """
    from scipy.spatial import cKDTree

    ids = np.unique(np.concatenate([table.chains[q] for q in members]))
    pairs = cKDTree(sheet.to_uv(table.nodes[ids])).query_pairs(eps, output_type="ndarray")
    if len(pairs) == 0:
        return False
    n = len(table.nodes)
    pairs = ids[pairs]
    label = _clusters(pairs, n)
    # An intersection line shorter than the weld reach is where its surfaces cross: it keeps two nodes.
    for q in members:
        chain = table.chains[q]
        if table.kinds[q] != LOOP and len(chain) >= 2 and np.all(label[chain] == label[chain[0]]):
            inside = np.isin(pairs, chain).all(axis=1)
            if inside.any():
                pairs = pairs[~inside]
                label = _clusters(pairs, n)
    if len(pairs) == 0:
        return False
    moved = np.unique(pairs)
    # Each cluster takes its best node's place: the lowest kind, then a fixed node, then the first id.
    key = (table.rank() * 2 + (~table.fixed)) * n + np.arange(n)
    best = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(best, label[moved], key[moved])
    target = np.arange(n)
    target[moved] = best[label[moved]] % n
    if exact:
        # A node that stays changes the chords of its neighbours that would move: check again until none fails.
        while True:
            going = moved[target[moved] != moved]
            stay = going[~_stays_on(table, going, target, exact, tol)]
            if len(stay) == 0:
                break
            target[stay] = stay
        moved = moved[target[moved] != moved]
        moved = np.union1d(moved, target[moved])
        if len(moved) == 0:
            return False
    table.fixed[target[moved]] = True
    table.chains = [_squeeze(target[chain], closed) if np.isin(chain, moved).any() else chain
                    for chain, closed in zip(table.chains, table.closed)]
    return True


def _stays_on(table: _Table, moved: np.ndarray, target: np.ndarray, exact: dict, tol: float) -> np.ndarray:
    """Which ``moved`` nodes, put at their ``target`` nodes' places, stay on the exact surfaces of their lines.

    For each line through a node and each of its surfaces in ``exact``
    (sheet index -> ``(sheet, its interior input edges in its parameter
    plane or None)``), the node at its new place may lie no farther than
    ``tol`` from the surface (or than it does now), and its chords to its
    neighbours along the line (those at their new places too) no farther
    than ``tol`` either (or than the nodes do now): the nodes and segments
    of a line stay on both its surfaces.  A chord between two points of a triangulated
    surface leaves it most where it crosses an input edge (between those
    crossings surface and chord are both straight), so that is where it is
    measured; a wall is a plane, its chords stay on it.  Shape (len(moved),).
    """
    ok = np.ones(len(moved), dtype=bool)
    where = np.full(len(table.nodes), -1)
    where[moved] = np.arange(len(moved))
    old, new = table.nodes, table.nodes[target]
    for chain, closed, pair in zip(table.chains, table.closed, table.pairs):
        surfaces = [exact[k] for k in sorted(set(pair)) if k in exact]
        at = np.flatnonzero(where[chain] >= 0) if surfaces else ()
        if len(at) == 0:
            continue
        node = chain[at]
        ends = []
        for step in (-1, 1):
            nb = at + step
            valid = np.ones(len(at), dtype=bool) if closed else (nb >= 0) & (nb < len(chain))
            ends.append(np.column_stack([node[valid], chain[nb[valid] % len(chain)]]))
        ends = np.vstack(ends)
        ends = ends[ends[:, 1] != ends[:, 0]]
        for sheet, edges in surfaces:
            before = np.abs(sheet.offset(old[node]))
            bad = np.abs(sheet.offset(new[node])) > np.maximum(before, tol)
            if edges is not None and len(ends):
                chords = sheet.to_uv(new[ends].reshape(-1, 3)).reshape(-1, 2, 2)
                hits = segment_crossings(chords, edges, eps=0.0)
                if len(hits):
                    c, u = hits[:, 0].astype(np.int64), hits[:, 2]
                    a, b = new[ends[c, 0]], new[ends[c, 1]]
                    allowed = np.maximum(np.abs(sheet.offset(old[ends[c, 0]])),
                                         np.abs(sheet.offset(old[ends[c, 1]])))
                    off = np.abs(sheet.offset(a + u[:, None] * (b - a))) > np.maximum(allowed, tol)
                    ok[where[ends[c[off], 0]]] = False
            ok[where[node[bad]]] = False
    return ok


def _clusters(pairs: np.ndarray, n: int) -> np.ndarray:
    """Connected component of each of ``n`` nodes under the (k, 2) ``pairs``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _squeeze(chain: np.ndarray, closed: bool) -> np.ndarray:
    """A chain without repeated consecutive nodes and without spikes (``a b a`` back-tracks) welding left."""
    while True:
        keep = np.ones(len(chain), dtype=bool)
        keep[1:] = chain[1:] != chain[:-1]
        if closed and len(chain) > 1 and chain[-1] == chain[0]:
            keep[-1] = False
        chain = chain[keep]
        spike = np.flatnonzero(chain[2:] == chain[:-2]) if len(chain) > 2 else np.zeros(0, dtype=np.int64)
        if len(spike) == 0 or (closed and len(chain) <= 3):
            return chain
        drop = np.zeros(len(chain), dtype=bool)
        drop[spike[0] + 1: spike[0] + 3] = True
        chain = chain[~drop]


def _insert(table: _Table, rows: list) -> None:
    """Insert nodes into chains: ``rows`` of ``(line, segment, parameter, node id)`` (several per segment sorted)."""
    by_line: dict[int, list] = {}
    for q, i, t, node in rows:
        by_line.setdefault(int(q), []).append((int(i) + float(t), int(node)))
    for q, items in by_line.items():
        chain = table.chains[q]
        position = np.concatenate([np.arange(len(chain), dtype=float), [p for p, _ in items]])
        ids = np.concatenate([chain, [node for _, node in items]])
        table.chains[q] = _squeeze(ids[np.argsort(position, kind="stable")], table.closed[q])


def _t_junctions(table: _Table, members: list[int], sheet, eps: float, exact: dict, tol: float) -> bool:
    """Nodes within ``eps`` of a member segment they do not end become nodes of it (loop nodes move onto lines).

    Not where the node, which keeps its place, lies farther than ``tol`` off an ``exact`` surface of the segment's
    line (a line of two other surfaces passing near its end): the line would leave that surface there.
    """
    segs, owner, index = _segments(table, members)
    ids = np.unique(segs)
    uv = sheet.to_uv(table.nodes[ids])
    local = np.searchsorted(ids, segs)
    # Near the segment's ends too: a node within eps of an end was welded to it, but one a little farther (up to
    # sqrt(2) eps) with its foot within eps of that end is still within eps of the segment.
    hits = points_on_segments(uv[local], uv, eps=eps, near_ends=True)
    if len(hits) == 0:
        return False
    j, p, t = hits[:, 0].astype(np.int64), ids[hits[:, 1].astype(np.int64)], hits[:, 2]
    away = (segs[j, 0] != p) & (segs[j, 1] != p) & (t > 0.0) & (t < 1.0)
    # A loop passing near itself (a narrow finger of the surface, thinner still in a curved sheet's map) is not
    # pinched: that would cut the finger off the surface.
    for q in np.unique(owner[j[away]]):
        if table.kinds[q] == LOOP:
            away &= ~((owner[j] == q) & np.isin(p, table.chains[q]))
    j, p, t = j[away], p[away], t[away]
    rank = table.rank()
    onto = (rank[p] == LOOP) & (table.kinds[owner[j]] != LOOP)
    # A node that keeps its place joins no line of an exact surface it does not lie on.
    off = np.zeros(len(j), dtype=bool)
    for q in np.unique(owner[j]) if exact else ():
        at = np.flatnonzero((owner[j] == q) & ~onto)
        for k in sorted(set(table.pairs[q]) & set(exact)):
            off[at[np.abs(exact[k][0].offset(table.nodes[p[at]])) > tol]] = True
    j, p, t, onto = j[~off], p[~off], t[~off], onto[~off]
    if len(j) == 0:
        return False
    # A node only on loops that lies on an intersection line moves onto it (first such segment).
    first = np.unique(p[onto], return_index=True)[1]
    for x in np.flatnonzero(onto)[first]:
        a, b = table.nodes[segs[j[x]]]
        table.nodes[p[x]] = a + t[x] * (b - a)
        table.fixed[p[x]] = True
    table.fixed[p] = True
    _insert(table, list(zip(owner[j], index[j], t, p)))
    return True


def _crossings(table: _Table, members: list[int], sheet) -> bool:
    """Member segments that cross away from a shared node get a new node there, in both."""
    segs, owner, index = _segments(table, members)
    xyz = table.nodes[segs]
    uv = sheet.to_uv(xyz.reshape(-1, 3)).reshape(-1, 2, 2)
    hits = self_crossings(uv, eps=0.0)
    if len(hits) == 0:
        return False
    i, j, s, t = hits[:, 0].astype(np.int64), hits[:, 1].astype(np.int64), hits[:, 2], hits[:, 3]
    shared = (segs[i][:, :, None] == segs[j][:, None, :]).any(axis=(1, 2))
    inner = (s > 0.0) & (s < 1.0) & (t > 0.0) & (t < 1.0)
    keep = ~shared & inner
    if not keep.any():
        return False
    i, j, s, t = i[keep], j[keep], s[keep], t[keep]
    on_i = xyz[i, 0] + s[:, None] * (xyz[i, 1] - xyz[i, 0])
    on_j = xyz[j, 0] + t[:, None] * (xyz[j, 1] - xyz[j, 0])
    loop_i, loop_j = table.kinds[owner[i]] == LOOP, table.kinds[owner[j]] == LOOP
    # On the line for a line and a loop (the free edge gives way); between both chords for two lines.
    point = np.where(loop_i[:, None] & ~loop_j[:, None], on_j,
                     np.where(loop_j[:, None] & ~loop_i[:, None], on_i, 0.5 * (on_i + on_j)))
    nodes = table.add(point)
    _insert(table, list(zip(owner[i], index[i], s, nodes)) + list(zip(owner[j], index[j], t, nodes)))
    return True


def _input_conflicts(table: _Table, members: list[int], sheet, inputs, eps: float, exact: dict,
                     k: int) -> bool:
    """Line nodes where a triangulated sheet's input edges cross its lines, or its input vertices touch them.

    The conform stage keeps the input edges as constraints, split at the
    line nodes on them, and makes an input vertex within
    :data:`WELD_REACH` snap distances of a line node that node; an edge that
    still crossed a line would be dropped there.
    """
    lines = [q for q in members if table.kinds[q] != LOOP]
    if not lines:
        return False
    vertices, edges = inputs
    # No node within the weld reach of another: the next pass would weld it back, and the rules would cycle.
    reach = WELD_REACH * eps
    segs, owner, index = _segments(table, lines)
    xyz = table.nodes[segs]
    uv = sheet.to_uv(xyz.reshape(-1, 3)).reshape(-1, 2, 2)
    length = np.linalg.norm(uv[:, 1] - uv[:, 0], axis=1)
    rows, points = [], []
    if len(vertices):
        hits = points_on_segments(uv, sheet.to_uv(vertices), eps=eps)
        if len(hits):
            j, t = hits[:, 0].astype(np.int64), hits[:, 2]
            # A foot within the weld reach of a line node would be welded to it: the vertex is that node's.
            away = np.minimum(t, 1 - t) * length[j] > reach
            rows.append((j[away], t[away]))
            points.append(xyz[j[away], 0] + t[away, None] * (xyz[j[away], 1] - xyz[j[away], 0]))
    if len(edges):
        edge_uv = sheet.to_uv(edges.reshape(-1, 3)).reshape(-1, 2, 2)
        edge_length = np.linalg.norm(edge_uv[:, 1] - edge_uv[:, 0], axis=1)
        hits = segment_crossings(uv, edge_uv, eps=0.0)
        if len(hits):
            j, e, s, t = hits[:, 0].astype(np.int64), hits[:, 1].astype(np.int64), hits[:, 2], hits[:, 3]
            # Near a line node the conform stage splits the edge there; near an input vertex the vertex rule acts.
            away = (np.minimum(s, 1 - s) * length[j] > reach) & (np.minimum(t, 1 - t) * edge_length[e] > eps)
            j, e, s, t = j[away], e[away], s[away], t[away]
            rows.append((j, s))
            point = xyz[j, 0] + s[:, None] * (xyz[j, 1] - xyz[j, 0])
            # On the input edge where it pierces the line's other surface: on both (the chord, which a weld may
            # have bent off the input by up to the snap distance, may not be).
            others = np.array([_other(table.pairs[q], k) for q in owner[j]], dtype=np.int64)
            for other in np.unique(others):
                if other not in exact:
                    continue
                at = np.flatnonzero(others == other)
                width = np.minimum(4.0 * reach / np.maximum(edge_length[e[at]], 1e-300), 1.0)
                pierce = _pierce(edges[e[at]], t[at], width, exact[other][0])
                found = np.isfinite(pierce[:, 0])
                point[at[found]] = pierce[found]
            points.append(point)
    if not rows or sum(len(j) for j, _ in rows) == 0:
        return False
    j = np.concatenate([r[0] for r in rows])
    t = np.concatenate([r[1] for r in rows])
    nodes = table.add(np.vstack(points))
    _insert(table, list(zip(owner[j], index[j], t, nodes)))
    return True


def _other(pair, k: int) -> int:
    """The surface of a line's ``pair`` that is not sheet ``k``."""
    return pair[1] if pair[0] == k else pair[0]


#: Bisection steps that find where an input edge pierces a surface: the bracket (a few snap distances) shrinks to
#: round-off of the coordinates (2^-60 of it).
PIERCE_STEPS = 60


def _pierce(edges: np.ndarray, t: np.ndarray, width: np.ndarray, surface) -> np.ndarray:
    """Where each of the (m, 2, 3) ``edges`` crosses ``surface`` near its parameter ``t`` (within ``width``).

    Bisection on the surface's signed offset along the edge, in the bracket
    ``t - width ... t + width`` (clipped to the edge); rows without a sign
    change there are NaN.  Shape (m, 3).
    """
    a, d = edges[:, 0], edges[:, 1] - edges[:, 0]
    lo, hi = np.clip(t - width, 0.0, 1.0), np.clip(t + width, 0.0, 1.0)
    f_lo = surface.offset(a + lo[:, None] * d)
    f_hi = surface.offset(a + hi[:, None] * d)
    ok = np.sign(f_lo) != np.sign(f_hi)
    for _ in range(PIERCE_STEPS):
        mid = 0.5 * (lo + hi)
        f_mid = surface.offset(a + mid[:, None] * d)
        left = np.sign(f_mid) == np.sign(f_lo)
        lo, f_lo = np.where(left, mid, lo), np.where(left, f_mid, f_lo)
        hi = np.where(left, hi, mid)
    out = a + (0.5 * (lo + hi))[:, None] * d
    out[~ok] = np.nan
    return out


def _cut_outside(lines: list[Line], k: int, loops: list[Line], sheet, eps: float) -> tuple[list[Line], int]:
    """The lines, those on finite sheet ``k`` without their segments outside its loops (in its parameter plane).

    A segment is outside when its midpoint lies outside the outer loop or
    inside a hole, farther than ``eps`` from every loop (a segment on the
    loop -- a wall line where the surface's edge lies on the wall, sharing
    the loop's nodes -- is kept).
    Returns the lines in their order, each of ``k``'s split into the runs of
    its kept segments, and how many segments were dropped.
    """
    outer = sheet.to_uv(loops[0].points)
    holes = [sheet.to_uv(loop.points) for loop in loops[1:]]
    ring = np.vstack([polyline_segments(sheet.to_uv(loop.points), True) for loop in loops])
    out, dropped = [], 0
    for line in lines:
        if k not in line.pair:
            out.append(line)
            continue
        segs = polyline_segments(line.points, line.closed)
        middle = sheet.to_uv(0.5 * (segs[:, 0] + segs[:, 1]))
        inside = points_in_loop(middle, outer)
        for hole in holes:
            inside &= ~points_in_loop(middle, hole)
        if not inside.all():
            inside |= _distance_to_segments(middle, ring) <= eps
        if inside.all():
            out.append(line)
            continue
        dropped += int((~inside).sum())
        out.extend(_runs(line, inside))
    return out, dropped


def _distance_to_segments(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance from (n, 2) points to the nearest of (m, 2, 2) segments, shape (n,)."""
    a, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    t = np.clip(np.einsum("nmk,mk->nm", points[:, None] - a[None], d) / np.maximum(np.einsum("mk,mk->m", d, d),
                                                                               1e-300), 0.0, 1.0)
    return np.linalg.norm(a[None] + t[..., None] * d[None] - points[:, None], axis=2).min(axis=1)


def _runs(line: Line, keep: np.ndarray) -> list[Line]:
    """Open lines made of the runs of consecutive kept segments (``keep`` per segment) of ``line``."""
    n = len(line.points)
    keep = np.asarray(keep, dtype=bool)
    if line.closed and keep.any():
        start = int(np.flatnonzero(~keep)[0]) + 1  # open the ring after a dropped segment
        order = (np.arange(n + 1) + start) % n
        keep = np.roll(keep, -start)
    else:
        order = np.arange(n)
    fixed = set(int(f) for f in line.fixed)
    pieces, k = [], 0
    while k < len(keep):
        if not keep[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(keep) and keep[j + 1]:
            j += 1
        idx = order[k:j + 2]
        piece_fixed = [i for i, v in enumerate(idx) if int(v) in fixed or i in (0, len(idx) - 1)]
        pieces.append(Line(line.pair, line.points[idx].copy(), False, np.array(piece_fixed, dtype=np.int64)))
        k = j + 1
    return pieces
