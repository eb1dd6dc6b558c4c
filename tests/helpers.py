"""Small helpers shared by the tests (importable as ``helpers``)."""

from __future__ import annotations

import os
import shutil

import numpy as np

UTM = (5.5e5, 7.8e6, -1e4)


def joined(parts) -> tuple[np.ndarray, np.ndarray]:
    """One vertex/face set of several (vertices, faces) meshes, face indices shifted."""
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    return np.vstack([v for v, _ in parts]), np.vstack([f + n for (_, f), n in zip(parts, offsets)])


def tet_face_keys(tets: np.ndarray) -> np.ndarray:
    """Sorted vertex triples of every face of every tet, shape (4m, 3)."""
    faces = np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]])
    return np.sort(faces, axis=1)


def _segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(p, t) distances from (p, 3) points to the (t, 3) -> (t, 3) segments."""
    d = b - a
    t = np.einsum("ptk,tk->pt", points[:, None, :] - a[None], d) / np.maximum(np.einsum("tk,tk->t", d, d), 1e-300)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(a[None] + t[..., None] * d[None] - points[:, None, :], axis=2)


def distance_to_triangles(points, vertices, faces, *, chunk: int = 200) -> np.ndarray:
    """Exact (float64) distance from each of the (p, 3) points to a triangle set, shape (p,).

    Brute force over all triangles: the distance to the plane where the
    projection falls inside the triangle, else the distance to its edges.
    Coordinates are centred first, so UTM models keep their precision.
    """
    points, vertices = np.asarray(points, float), np.asarray(vertices, float)
    centre = vertices.mean(axis=0)
    a, b, c = (vertices[faces[:, k]] - centre for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    out = np.empty(len(points))
    for start in range(0, len(points), chunk):
        p = points[start:start + chunk] - centre
        height = np.einsum("ptk,tk->pt", p[:, None, :] - a[None], n)
        foot = p[:, None, :] - height[..., None] * n[None]
        inside = np.ones(height.shape, dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("ptk,tk->pt", np.cross(v - u, foot - u[None]), n) >= 0
        edges = np.minimum(np.minimum(_segment_distances(p, a, b), _segment_distances(p, b, c)),
                           _segment_distances(p, c, a))
        out[start:start + chunk] = np.where(inside, np.abs(height), edges).min(axis=1)
    return out


def distance_to_polylines(points, loops) -> np.ndarray:
    """Distance from each of the (p, 3) points to the nearest edge of closed (k, 3) loops, shape (p,)."""
    a = np.vstack([loop for loop in loops])
    b = np.vstack([np.roll(loop, -1, axis=0) for loop in loops])
    centre = a.mean(axis=0)
    return _segment_distances(np.asarray(points, float) - centre, a - centre, b - centre).min(axis=1)


def l_patch(length: float = 80.0, *, offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """A curved L-shaped patch (1000 x 1000, arms 400 wide) with a square cut-out, triangulated.

    Returns ``(vertices (n, 3), faces (m, 3))``: Triangle's quality mesh of the
    L with its hole at target edge ``length``, lifted onto a smooth surface
    that is a height field over the x-y plane.
    """
    import triangle

    outer = np.array([[0, 0], [1000, 0], [1000, 400], [400, 400], [400, 1000], [0, 1000]], float)
    hole = np.array([[100, 100], [300, 100], [300, 300], [100, 300]], float)
    ring_o, ring_h = np.arange(6), np.arange(4)
    segments = np.vstack([np.column_stack([ring_o, np.roll(ring_o, -1)]),
                          6 + np.column_stack([ring_h, np.roll(ring_h, -1)])])
    result = triangle.triangulate({"vertices": np.vstack([outer, hole]), "segments": segments,
                                   "holes": [[200.0, 200.0]]}, f"pq30a{0.433 * length**2:.6g}Q")
    uv = result["vertices"]
    z = 80 * np.sin(uv[:, 0] / 300) + 50 * np.cos(uv[:, 1] / 250) + 0.2 * uv[:, 0]
    return np.column_stack([uv, z]) + np.asarray(offset, float), np.asarray(result["triangles"], dtype=np.int64)


# --- seeded shapes for the unit tests ---------------------------------------------------------

#: A tilted plane z = PLANE_Z0 + PLANE_SLOPE . (x, y), used by several unit tests.
PLANE_Z0, PLANE_SLOPE = -500.0, np.array([0.1, -0.05])


def plane_height(xy: np.ndarray) -> np.ndarray:
    """Height of the tilted test plane at (n, 2) points, shape (n,)."""
    return PLANE_Z0 + np.asarray(xy, float) @ PLANE_SLOPE


def plane_cloud(n: int = 400, *, size: float = 1000.0, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """``n`` random points (n, 3) on the tilted test plane over ``[0, size]^2``, displaced by ``noise`` in z."""
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * size
    return np.column_stack([xy, plane_height(xy) + noise * rng.standard_normal(n)])


def plane_normal() -> np.ndarray:
    """Unit upward normal (3,) of the tilted test plane."""
    n = np.array([-PLANE_SLOPE[0], -PLANE_SLOPE[1], 1.0])
    return n / np.linalg.norm(n)


def sphere_cap(n: int, half_angle: float, *, radius: float = 1000.0, seed: int = 0) -> np.ndarray:
    """``n`` points (n, 3) uniform by area on a spherical cap of ``half_angle`` (radians) around +z.

    For area-uniform samples ``z / radius`` is uniform on ``[cos(half_angle), 1]``, which gives the PCA
    singular values of the cap in closed form (see :func:`cap_planarity`).
    """
    rng = np.random.default_rng(seed)
    z = rng.uniform(np.cos(half_angle), 1.0, n)
    phi = rng.uniform(0.0, 2 * np.pi, n)
    r = np.sqrt(1 - z**2)
    return radius * np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def cap_planarity(half_angle: float) -> float:
    """Exact s3/s2 of an area-uniform spherical cap: ``sqrt((1 - c) / (2 (2 + c)))``, ``c = cos(half_angle)``.

    Var(z) = (1 - c)^2 / 12 and Var(x) = Var(y) = (1 - c)(2 + c) / 6 for z uniform on [c, 1].
    """
    c = np.cos(half_angle)
    return float(np.sqrt((1 - c) / (2 * (2 + c))))


def grid_points(nx: int, ny: int, *, spacing: float = 1.0) -> np.ndarray:
    """The (nx * ny, 2) nodes of a regular grid, x-major."""
    x, y = np.meshgrid(np.arange(nx) * spacing, np.arange(ny) * spacing, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel()])


#: The six tets of a cube's Kuhn subdivision, as corner indices ``x + 2 y + 4 z``; all positively oriented.
_KUHN = np.array([[0, 1, 3, 7], [0, 3, 2, 7], [0, 2, 6, 7], [0, 6, 4, 7], [0, 4, 5, 7], [0, 5, 1, 7]])


def cube_tets(shape=(4, 4, 4), lower=(0.0, 0.0, 0.0), upper=(1.0, 1.0, 1.0), *, z_levels=None):
    """A conforming tet mesh of a box: every grid cell split into the six tets of its Kuhn subdivision.

    Parameters
    ----------
    shape : (3,) int
        Cells along x, y, z.
    z_levels : (nz + 1,) float, optional
        The z coordinates of the grid planes (default: evenly spaced), so that
        a plane such as z = 0.3 can be a union of tet faces.

    Returns
    -------
    points : (n, 3) float
    tets : (6 * nx * ny * nz, 4) int
        Every tet has positive volume.
    """
    nx, ny, nz = shape
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    xs = np.linspace(lower[0], upper[0], nx + 1)
    ys = np.linspace(lower[1], upper[1], ny + 1)
    zs = np.linspace(lower[2], upper[2], nz + 1) if z_levels is None else np.asarray(z_levels, float)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    points = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    node = lambda i, j, k: (i * (ny + 1) + j) * (nz + 1) + k  # noqa: E731
    i, j, k = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"))
    corners = np.column_stack([node(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)) for c in range(8)])
    return points, corners[:, _KUHN].reshape(-1, 4)


def star_polygon(radii, angles) -> np.ndarray:
    """A simple, star-shaped, counter-clockwise polygon (k, 2) from radii and (unsorted) angles in radians."""
    order = np.argsort(angles)
    angles, radii = np.asarray(angles, float)[order], np.asarray(radii, float)[order]
    return np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])


def ring_segments(start: int, count: int) -> np.ndarray:
    """Segments (count, 2) of a closed ring of vertices ``start .. start + count - 1``."""
    ring = np.arange(start, start + count)
    return np.column_stack([ring, np.roll(ring, -1)])


def signed_areas(uv: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed areas (m,) of triangles in the plane (positive: counter-clockwise)."""
    a, b, c = (uv[triangles[:, k]] for k in range(3))
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def unique_edges(triangles: np.ndarray) -> np.ndarray:
    """Sorted unique edges (e, 2) of a triangle set (computed here, independent of foldmesh)."""
    edges = np.sort(np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0)


def tet_signed_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes (m,) of tets (computed here, independent of foldmesh)."""
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def chromium() -> str:
    """The headless browser for the report tests: skipped when missing, a failure under CI (run.sh installs it)."""
    import pytest

    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing; ./run.sh test installs it (apt-get install chromium)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    return found
