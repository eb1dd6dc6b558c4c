"""Convex hull and alpha-shape boundary loops of 2D point sets."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from foldmesh.boundary import alpha_loop, convex_loop, corners, loop_area, points_in_loop, spacing
from foldmesh.errors import InputError, SurfaceError
from helpers import UTM as UTM_XYZ

UTM = np.array(UTM_XYZ[:2])  # (5.5e5, 7.8e6)

# Shapes as unions of axis-aligned rectangles (x0, y0, x1, y1), with their
# outline (CCW), their convex corners and the centre of their concave bay.
SQUARE = dict(rects=[(0, 0, 1, 1)], outline=[(0, 0), (1, 0), (1, 1), (0, 1)], area=1.0, reflex=[], bay=None)
L_SHAPE = dict(
    rects=[(0, 0, 1, 0.4), (0, 0, 0.4, 1)],
    outline=[(0, 0), (1, 0), (1, 0.4), (0.4, 0.4), (0.4, 1), (0, 1)],
    area=0.64,
    reflex=[3],
    bay=(0.6, 0.6),  # centroid of the part of the bay inside the convex hull
)
C_SHAPE = dict(
    rects=[(0, 0, 1, 0.3), (0, 0, 0.3, 1), (0, 0.7, 1, 1)],
    outline=[(0, 0), (1, 0), (1, 0.3), (0.3, 0.3), (0.3, 0.7), (1, 0.7), (1, 1), (0, 1)],
    area=0.72,
    reflex=[3, 4],
    bay=(0.65, 0.5),
)


def _project(points, rects):
    """Nearest point of the union of rectangles, and the distance to it."""
    best, dist = None, None
    for x0, y0, x1, y1 in rects:
        q = np.clip(points, [x0, y0], [x1, y1])
        d = np.linalg.norm(q - points, axis=1)
        if best is None:
            best, dist = q, d
        else:
            closer = d < dist
            best[closer], dist[closer] = q[closer], d[closer]
    return best, dist


def jittered(shape, step, seed, *, jitter=0.3, noise=0.05):
    """Grid of the given step over the shape (grid lines on its edges), jittered, noisy, kept inside."""
    rng = np.random.default_rng(seed)
    counts = np.round(1.0 / step).astype(int) + 1
    x, y = np.meshgrid(np.linspace(0, 1, counts), np.linspace(0, 1, counts))
    grid = np.column_stack([x.ravel(), y.ravel()])
    grid = grid[_project(grid, shape["rects"])[1] <= 1e-12]
    grid = grid + rng.uniform(-jitter, jitter, grid.shape) * step + rng.normal(0, noise * step, grid.shape)
    return _project(grid, shape["rects"])[0]


def random_disc(n, radius, seed):
    """Uniformly random (Poisson-like) points in a disc."""
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    t = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def outline_samples(outline, step):
    outline = np.asarray(outline, float)
    pieces = []
    for a, b in zip(outline, np.roll(outline, -1, axis=0)):
        m = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pieces.append(a + (np.arange(m) / m)[:, None] * (b - a))
    return np.vstack(pieces)


def edge_distances(points, loop):
    """Distance ``(n, k)`` of each point to each edge of the closed polyline ``loop``."""
    a = loop
    ab = np.roll(loop, -1, axis=0) - a
    q = points[:, None, :]
    t = np.clip(np.sum((q - a) * ab, axis=2) / np.sum(ab * ab, axis=1), 0, 1)
    return np.linalg.norm(q - (a + t[..., None] * ab), axis=2)


def distance_to_loop(points, loop):
    """Distance of each point to the closed polyline ``loop``."""
    return np.concatenate([edge_distances(points[s : s + 512], loop).min(axis=1) for s in range(0, len(points), 512)])


def assert_simple(loop):
    """No repeated vertex, and no two non-adjacent edges of the closed loop touch or cross."""
    k = len(loop)
    assert len(np.unique(loop, axis=0)) == k, "loop repeats a vertex"
    loop = loop - loop.mean(axis=0)
    a, b = loop, np.roll(loop, -1, axis=0)
    i, j = np.triu_indices(k, 2)
    keep = ~((i == 0) & (j == k - 1))
    i, j = i[keep], j[keep]

    def orient(p, q, r):
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    def on_segment(p, q, r):  # r collinear with p-q: is it within the segment's box?
        return np.all((np.minimum(p, q) <= r) & (r <= np.maximum(p, q)), axis=1)

    o1, o2 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
    o3, o4 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    touching = (
        ((o1 == 0) & on_segment(a[i], b[i], a[j]))
        | ((o2 == 0) & on_segment(a[i], b[i], b[j]))
        | ((o3 == 0) & on_segment(a[j], b[j], a[i]))
        | ((o4 == 0) & on_segment(a[j], b[j], b[i]))
    )
    bad = crossing | touching
    assert not bad.any(), f"edges {i[bad][:3]} and {j[bad][:3]} intersect"


def assert_inside_left(loop):
    """Points just left of every edge midpoint are inside the loop, just right are outside."""
    a, b = loop, np.roll(loop, -1, axis=0)
    mid = 0.5 * (a + b)
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    left = np.column_stack([-edge[:, 1], edge[:, 0]]) / length[:, None]
    # Offset well below the distance from the midpoint to any other edge.
    others = edge_distances(mid, loop)
    np.fill_diagonal(others, np.inf)
    offset = 0.25 * np.minimum(others.min(axis=1), length)[:, None]
    assert points_in_loop(mid + offset * left, loop).all()
    assert not points_in_loop(mid - offset * left, loop).any()


# --- convex_loop -------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_convex_loop_contains_all_points_and_is_ccw(seed):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(300, 2)) * [3.0, 1.0]
    loop = convex_loop(points)
    hull = points[loop]
    assert loop.dtype == np.int64 and loop[0] == loop.min()
    assert loop_area(hull) > 0
    edge = np.roll(hull, -1, axis=0) - hull
    # Every point is left of (or on) every hull edge.
    side = edge[:, 0] * (points[:, None, 1] - hull[:, 1]) - edge[:, 1] * (points[:, None, 0] - hull[:, 0])
    assert side.min() >= -1e-12
    assert_simple(hull)


def test_convex_loop_of_a_square_with_interior_and_duplicate_points():
    points = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [1, 1], [0.2, 0.7]], float)
    assert convex_loop(points).tolist() == [0, 1, 2, 3]


def test_convex_loop_is_translation_invariant():
    points = np.random.default_rng(7).uniform(0, 2000, (500, 2))
    assert np.array_equal(convex_loop(points), convex_loop(points + UTM))


# --- spacing ------------------------------------------------------------------


def test_spacing_of_a_grid_ignores_duplicates():
    x, y = np.meshgrid(np.arange(10.0), np.arange(5.0))
    grid = np.column_stack([x.ravel(), y.ravel()]) * 2.5
    assert spacing(grid) == pytest.approx(2.5)
    assert spacing(np.vstack([grid, grid[:20]])) == pytest.approx(2.5)


def test_spacing_needs_two_distinct_points():
    with pytest.raises(SurfaceError, match="2 distinct points, got 1 distinct of 3"):
        spacing(np.ones((3, 2)))


# --- alpha_loop: shapes ----------------------------------------------------------


@pytest.mark.parametrize("seed", range(3))
def test_alpha_loop_of_a_square_is_the_square_with_four_corners(seed):
    points = jittered(SQUARE, 0.02, seed)
    loop = alpha_loop(points)
    loop_uv = points[loop]
    h = spacing(points)
    assert abs(loop_area(loop_uv) - 1.0) < 0.02
    assert_simple(loop_uv)
    found = loop_uv[corners(loop_uv)]
    assert len(found) == 4
    true = np.asarray(SQUARE["outline"], float)
    assert np.linalg.norm(found[:, None] - true[None], axis=2).min(axis=0).max() < 2 * h
    assert distance_to_loop(outline_samples(true, h / 4), loop_uv).max() < 2 * h


@pytest.mark.parametrize("shape", [L_SHAPE, C_SHAPE], ids=["L", "C"])
@pytest.mark.parametrize("step, seed", [(0.01, 0), (0.02, 1), (0.02, 2)])
def test_alpha_loop_keeps_the_concave_bay(shape, step, seed):
    points = jittered(shape, step, seed)
    loop_uv = points[alpha_loop(points)]
    h = spacing(points)
    assert loop_uv.shape[0] > 20
    assert abs(loop_area(loop_uv) / shape["area"] - 1) < 0.03
    assert_simple(loop_uv)

    bay = np.array([shape["bay"]])
    assert not points_in_loop(bay, loop_uv)[0]
    assert points_in_loop(bay, points[convex_loop(points)])[0]

    # The true outline is traced within 2 spacings, except that the alpha
    # shape rounds reflex corners off by up to about alpha / sqrt(2) (here
    # 1.6 grid steps, 2.1 spacings).
    outline = np.asarray(shape["outline"], float)
    samples = outline_samples(outline, h / 4)
    dist = distance_to_loop(samples, loop_uv)
    near_reflex = np.zeros(len(samples), bool)
    for r in shape["reflex"]:
        near_reflex |= np.linalg.norm(samples - outline[r], axis=1) < 3 * step
    assert dist[~near_reflex].max() < 2 * h
    assert dist[near_reflex].max() < 2 * step
    # ... and the loop does not stray from it: its vertices are data points near the outline.
    assert distance_to_loop(loop_uv, outline).max() < 2 * h

    # Every convex corner of the outline is found once, nothing else (reflex ones are not corners).
    found = loop_uv[corners(loop_uv)]
    convex = np.delete(outline, shape["reflex"], axis=0)
    assert len(found) == len(convex)
    assert np.linalg.norm(found[:, None] - convex[None], axis=2).min(axis=0).max() < 2 * h


@pytest.mark.parametrize("seed", range(3))
def test_alpha_loop_of_a_random_disc_is_round(seed):
    radius = 250.0
    points = random_disc(10_000, radius, seed)
    loop_uv = points[alpha_loop(points)]
    assert abs(loop_area(loop_uv) / (np.pi * radius**2) - 1) < 0.03
    assert len(corners(loop_uv)) == 0
    assert_simple(loop_uv)
    r = np.linalg.norm(loop_uv, axis=1)
    assert r.min() > 0.9 * radius


def test_alpha_loop_drops_a_far_cluster_and_fills_holes():
    main = jittered(SQUARE, 0.02, 3)
    # A hole of 5 x 5 grid steps, narrower than 2 alpha: filled, not a second loop.
    main = main[np.max(np.abs(main - 0.5), axis=1) > 0.05]
    island = jittered(SQUARE, 0.02, 4)[:200] * 0.1 + 3.0
    points = np.vstack([main, island])
    loop = alpha_loop(points)
    assert loop.max() < len(main)
    assert points_in_loop(np.array([[0.5, 0.5]]), points[loop])[0]
    assert abs(loop_area(points[loop]) - 1.0) < 0.02


@pytest.mark.parametrize("jitter", [0.0, 0.3])
def test_alpha_loop_of_squares_touching_at_a_corner_is_one_simple_loop(jitter):
    # The two squares share the point (1, 1): a pinch the loop must not pass twice.
    first = jittered(SQUARE, 0.05, 6, jitter=jitter, noise=0.0)
    second = jittered(SQUARE, 0.05, 7, jitter=jitter, noise=0.0) + 1.0
    points = np.vstack([first, second, [[1.0, 1.0]]])
    for alpha in (None, 0.04, 0.06, 0.2):
        loop_uv = points[alpha_loop(points, alpha=alpha)]
        assert loop_area(loop_uv) > 0
        assert_simple(loop_uv)
        assert_inside_left(loop_uv)


def test_alpha_loop_with_infinite_alpha_is_the_convex_hull():
    points = np.random.default_rng(3).uniform(0, 1, (400, 2))
    assert np.array_equal(alpha_loop(points, alpha=np.inf), convex_loop(points))


def test_alpha_loop_is_identical_at_utm_offsets():
    points = jittered(C_SHAPE, 0.02, 5) * 1000.0  # metres
    loop = alpha_loop(points)
    assert np.array_equal(alpha_loop(points + UTM), loop)
    assert np.array_equal(alpha_loop(points / 1000.0), loop)
    assert np.array_equal(convex_loop(points + UTM), convex_loop(points))


def test_alpha_loop_of_an_exact_grid_keeps_collinear_boundary_points():
    x, y = np.meshgrid(np.arange(11.0), np.arange(7.0))
    grid = np.column_stack([x.ravel(), y.ravel()])
    loop_uv = grid[alpha_loop(grid)]
    assert len(loop_uv) == 2 * (10 + 6)
    assert loop_area(loop_uv) == pytest.approx(60.0)
    assert_simple(loop_uv)


def test_alpha_loop_does_not_mutate_its_input():
    points = jittered(L_SHAPE, 0.02, 0)
    points.setflags(write=False)
    before = points.copy()
    alpha_loop(points)
    convex_loop(points)
    assert np.array_equal(points, before)


# --- alpha_loop: errors -----------------------------------------------------------


def test_alpha_loop_needs_three_points():
    with pytest.raises(SurfaceError, match=r"at least 3 distinct points, got 2 distinct of 2 given"):
        alpha_loop(np.array([[0.0, 0.0], [1.0, 1.0]]))
    with pytest.raises(SurfaceError, match=r"got 2 distinct of 5 given"):
        alpha_loop(np.array([[0.0, 0.0], [1.0, 1.0]] * 2 + [[0.0, 0.0]]))


@pytest.mark.parametrize("func", [alpha_loop, convex_loop])
def test_collinear_points_are_refused(func):
    t = np.linspace(0, 1, 50)[:, None]
    line = UTM + t * [300.0, 400.0]
    with pytest.raises(SurfaceError, match=r"collinear .* treat the data as a polyline"):
        func(line)


def test_alpha_loop_too_small_alpha():
    points = jittered(SQUARE, 0.1, 0)
    with pytest.raises(SurfaceError, match=r"alpha=0.001 keeps none of the .* pass a larger alpha"):
        alpha_loop(points, alpha=1e-3)
    with pytest.raises(InputError, match="alpha must be a positive length"):
        alpha_loop(points, alpha=-1.0)


@pytest.mark.parametrize(
    "bad, match",
    [(np.zeros((5, 3)), r"shape \(n, 2\), got \(5, 3\)"), ([[0, 0], [1, np.nan], [0, 1]], "1 rows with NaN")],
)
def test_alpha_loop_refuses_malformed_input(bad, match):
    with pytest.raises(InputError, match=match):
        alpha_loop(bad)


# --- alpha_loop: properties ---------------------------------------------------------


@st.composite
def point_sets(draw):
    n = draw(st.integers(10, 150))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["uniform", "snapped", "clusters", "offset"]))
    points = rng.uniform(0, 1, (n, 2)) * [1.0, draw(st.floats(0.1, 1.0))]
    if kind == "snapped":  # duplicates, collinear runs, cocircular quadruples
        m = draw(st.integers(2, 8))
        points = np.round(points * m) / m
    elif kind == "clusters":
        centres = rng.uniform(0, 10, (draw(st.integers(2, 4)), 2))
        points = centres[rng.integers(0, len(centres), n)] + points
    elif kind == "offset":
        points = points * 1000.0 + UTM
    centred = points - points.mean(axis=0)
    assume(np.linalg.svd(centred, compute_uv=False)[-1] > 1e-6 * np.abs(centred).max())
    return points


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_sets())
def test_alpha_loop_is_a_simple_ccw_loop_of_input_points(points):
    loop = alpha_loop(points)
    assert loop.dtype == np.int64 and loop.ndim == 1 and len(loop) >= 3
    assert len(np.unique(loop)) == len(loop)
    assert loop.min() >= 0 and loop.max() < len(points)
    loop_uv = points[loop]
    assert loop_area(loop_uv) > 0
    assert_simple(loop_uv)
    assert_inside_left(loop_uv)
