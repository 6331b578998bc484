"""wpsynth.model.support against hand-computed hulls, margins, centroids and support polygons."""

from __future__ import annotations

import numpy as np
import pytest

from wpsynth.model.robot import HEEL_VERTICES, TOE_VERTICES, FootGeometry, Side
from wpsynth.model.support import (
    HEEL,
    TOE,
    ContactMode,
    ConvexPolygon,
    convex_hull,
    heel_edge,
    place_sole,
    sole_vertices,
    support_polygon,
    toe_edge,
)

UNIT_SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


def assert_same_cycle(actual: np.ndarray, expected: list[list[float]], msg: str) -> None:
    """Same vertices in the same cyclic (CCW) order, up to the starting vertex."""
    exp = np.asarray(expected, dtype=float)
    assert actual.shape == exp.shape, f"{msg}: shape {actual.shape} != {exp.shape}"
    for shift in range(len(exp)):
        if np.allclose(np.roll(exp, -shift, axis=0), actual, atol=1e-12):
            return
    raise AssertionError(f"{msg}: {actual.tolist()} is not a rotation of {exp.tolist()}")


def signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# --------------------------------------------------------------------------------------------
# Convex hull
# --------------------------------------------------------------------------------------------


def test_hull_square_with_interior_points() -> None:
    rng = np.random.default_rng(0)
    pts = np.vstack([UNIT_SQUARE, rng.uniform(0.01, 0.99, size=(30, 2))])
    rng.shuffle(pts)
    hull = convex_hull(pts)
    assert_same_cycle(hull.vertices, UNIT_SQUARE, "square + interior points")
    np.testing.assert_array_equal(hull.vertices[0], [0.0, 0.0], err_msg="starts at lex-min")
    assert signed_area(hull.vertices) > 0, "counter-clockwise"


def test_hull_drops_collinear_boundary_points() -> None:
    pts = UNIT_SQUARE + [[0.5, 0.0], [1.0, 0.25], [1.0, 0.75], [0.5, 1.0], [0.0, 0.5]]
    assert_same_cycle(convex_hull(pts).vertices, UNIT_SQUARE, "edge midpoints dropped")


def test_hull_collinear_set_is_segment() -> None:
    hull = convex_hull([[1.0, 1.0], [0.5, 0.5], [2.0, 2.0], [0.0, 0.0], [1.5, 1.5 + 1e-14]])
    np.testing.assert_allclose(
        hull.vertices, [[0.0, 0.0], [2.0, 2.0]], atol=0, err_msg="collinear -> end points"
    )
    assert hull.n_vertices == 2, "segment has 2 vertices"
    # Nearly vertical line with 1e-15 noise: lexicographic order is not the order along it.
    vert = convex_hull([[-1e-15, 1.0], [0.0, 0.0], [1e-15, 2.0]])
    np.testing.assert_allclose(
        sorted(vert.vertices[:, 1]), [0.0, 2.0], atol=0, err_msg="vertical segment end points"
    )


def test_hull_duplicates_and_near_duplicates() -> None:
    pts = UNIT_SQUARE * 3 + [[1.0 + 1e-14, 1.0 - 1e-14], [1e-15, 0.0], [0.0, 1.0 + 3e-15]]
    hull = convex_hull(pts)
    assert hull.n_vertices == 4, "duplicates merged"
    assert_same_cycle(hull.vertices, UNIT_SQUARE, "square from duplicated corners")


def test_hull_single_point_and_two_points() -> None:
    point = convex_hull([[1.0, 2.0], [1.0, 2.0], [1.0 + 1e-15, 2.0]])
    np.testing.assert_allclose(point.vertices, [[1.0, 2.0]], atol=1e-14, err_msg="single point")
    np.testing.assert_allclose(convex_hull([3.0, 4.0]).vertices, [[3.0, 4.0]], err_msg="(2,) input")
    seg = convex_hull([[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_array_equal(seg.vertices, [[0.0, 1.0], [1.0, 0.0]], err_msg="two points")


def test_hull_orients_clockwise_triangle_ccw() -> None:
    hull = convex_hull([[0.0, 0.0], [0.0, 3.0], [4.0, 0.0]])  # clockwise input
    np.testing.assert_array_equal(
        hull.vertices, [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]], err_msg="CCW triangle"
    )


def test_constructor_rejects_invalid_vertices() -> None:
    with pytest.raises(ValueError, match="counter-clockwise"):
        ConvexPolygon(np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]))  # clockwise
    with pytest.raises(ValueError, match="counter-clockwise"):
        ConvexPolygon(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]))  # collinear
    with pytest.raises(ValueError, match="K x 2"):
        ConvexPolygon(np.zeros((3, 3)))
    poly = ConvexPolygon(np.array(UNIT_SQUARE))
    with pytest.raises(ValueError):
        poly.vertices[0, 0] = 5.0  # read-only


# --------------------------------------------------------------------------------------------
# Margins and half-spaces
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("point", "expected", "label"),
    [
        ((0.5, 0.5), 0.5, "centre"),
        ((0.25, 0.5), 0.25, "inside, nearer the left edge"),
        ((0.9, 0.2), 0.1, "inside, nearer the right edge"),
        ((1.0, 0.5), 0.0, "on an edge"),
        ((1.0, 1.0), 0.0, "at a vertex"),
        ((1.3, 0.5), -0.3, "outside an edge"),
        ((0.5, -0.2), -0.2, "outside the bottom edge"),
        ((1.3, 1.4), -0.5, "outside a corner: 3-4-5 Euclidean distance"),
        ((-0.6, -0.8), -1.0, "outside the origin corner"),
    ],
)
def test_square_margins(point: tuple[float, float], expected: float, label: str) -> None:
    sq = convex_hull(UNIT_SQUARE)
    assert sq.margin(point) == pytest.approx(expected, abs=1e-14), label


def test_corner_margin_is_euclidean_not_halfspace() -> None:
    sq = convex_hull(UNIT_SQUARE)
    a_mat, b = sq.halfspaces()
    p = np.array([1.3, 1.4])
    assert np.max(a_mat @ p - b) == pytest.approx(0.4), "largest half-space violation is 0.4"
    assert sq.margin(p) == pytest.approx(-0.5), "Euclidean margin is -0.5"


def test_triangle_inradius() -> None:
    tri = convex_hull([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    # 3-4-5 triangle: inradius (3 + 4 - 5) / 2 = 1 at the incentre (1, 1).
    assert tri.margin([1.0, 1.0]) == pytest.approx(1.0, abs=1e-14), "incentre margin"
    # Outside beyond the hypotenuse, along its normal (3, 4)/5 from (2, 1.5), distance 1.
    assert tri.margin([2.6, 2.3]) == pytest.approx(-1.0, abs=1e-14), "outside hypotenuse"
    assert tri.margin([5.0, -1.0]) == pytest.approx(-np.sqrt(2.0), abs=1e-14), "corner (4, 0)"


def test_margins_vectorised_matches_scalar() -> None:
    rng = np.random.default_rng(1)
    poly = convex_hull(rng.normal(size=(12, 2)))
    pts = rng.normal(size=(200, 2)) * 2.0
    vec = poly.margins(pts)
    assert vec.shape == (200,), "one margin per point"
    np.testing.assert_allclose(
        vec, [poly.margin(p) for p in pts], atol=0, err_msg="margins == [margin]"
    )


def test_margins_brute_force_outside_distance() -> None:
    rng = np.random.default_rng(2)
    poly = convex_hull(rng.normal(size=(10, 2)))
    # Dense boundary sampling: outside distance = min distance to sampled boundary points.
    v = poly.vertices
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    boundary = np.vstack([v[i] + t * (v[(i + 1) % len(v)] - v[i]) for i in range(len(v))])
    pts = rng.normal(size=(100, 2)) * 3.0
    margins = poly.margins(pts)
    a_mat, b = poly.halfspaces()
    for p, mgn in zip(pts, margins, strict=True):
        d = np.min(np.linalg.norm(boundary - p, axis=1))
        inside = bool(np.all(a_mat @ p <= b))
        assert (mgn > 0) == inside, "halfspaces reproduce the margin sign"
        assert abs(abs(mgn) - d) < 2e-3, "|margin| = distance to the boundary (sampled)"


def test_halfspaces_unit_rows_and_margin_shift() -> None:
    rng = np.random.default_rng(3)
    poly = convex_hull(rng.normal(size=(15, 2)))
    a_mat, b = poly.halfspaces()
    assert a_mat.shape == (poly.n_vertices, 2), "one row per edge"
    np.testing.assert_allclose(np.linalg.norm(a_mat, axis=1), 1.0, atol=1e-15, err_msg="unit")
    np.testing.assert_allclose(
        a_mat @ poly.vertices.T - b[:, None] <= 1e-12, True, err_msg="vertices satisfy A v <= b"
    )
    np.testing.assert_allclose(poly.halfspaces(0.1)[1], b - 0.1, atol=0, err_msg="b - margin")
    pts = rng.normal(size=(300, 2))
    for p, mgn in zip(pts, poly.margins(pts), strict=True):
        slack = np.min(b - a_mat @ p)
        if mgn > 0:
            assert slack == pytest.approx(mgn, abs=1e-14), "inside: margin = min slack"
        ok_shrunk = bool(np.all(a_mat @ p <= poly.halfspaces(0.1)[1]))
        assert ok_shrunk == (mgn >= 0.1), "shrunk halfspaces == margin >= 0.1"


def test_degenerate_polygons() -> None:
    seg = convex_hull([[0.0, 0.0], [2.0, 0.0]])
    assert seg.margin([1.0, 0.0]) == 0.0, "on the segment"
    assert seg.margin([1.0, 1.0]) == pytest.approx(-1.0), "above the segment"
    assert seg.margin([3.0, 4.0]) == pytest.approx(-np.sqrt(17.0)), "beyond the end cap"
    a_mat, b = seg.halfspaces()
    assert a_mat.shape == (4, 2), "segment: 4 rows"
    np.testing.assert_allclose(np.linalg.norm(a_mat, axis=1), 1.0, err_msg="unit rows")
    assert np.all(a_mat @ [1.0, 0.0] <= b + 1e-15), "point on the segment satisfies all rows"
    assert not np.all(a_mat @ [1.0, 1e-6] <= b), "point off the line violates a row"
    assert not np.all(a_mat @ [2.1, 0.0] <= b), "point past the end violates a row"

    pt = convex_hull([[1.0, 2.0]])
    assert pt.margin([4.0, 6.0]) == pytest.approx(-5.0), "point: -distance"
    assert pt.margin([1.0, 2.0]) == 0.0, "point: 0 on it"
    a_mat, b = pt.halfspaces()
    np.testing.assert_array_equal(a_mat @ [1.0, 2.0] - b, 0.0, err_msg="point: tight rows")
    assert a_mat.shape == (4, 2), "point: 4 rows"
    assert seg.area == 0.0 and pt.area == 0.0, "degenerate area is 0"


def test_centroid_and_area() -> None:
    rect = convex_hull([[-1.0, 0.0], [3.0, 0.0], [3.0, 2.0], [-1.0, 2.0]])
    np.testing.assert_allclose(rect.centroid(), [1.0, 1.0], atol=1e-15, err_msg="rectangle")
    assert rect.area == pytest.approx(8.0), "rectangle area"
    tri = convex_hull([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])
    np.testing.assert_allclose(tri.centroid(), [4.0 / 3.0, 1.0], atol=1e-15, err_msg="triangle")
    assert tri.area == pytest.approx(6.0), "triangle area"
    # Area centroid differs from the vertex mean for a non-symmetric quadrilateral.
    quad = convex_hull([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 1.0]])
    # Rectangle [0,2]x[0,1] (area 2, centroid (1, .5)) + triangle (0,1),(2,1),(2,2) (area 1,
    # centroid (4/3, 4/3)): centroid = (2 (1, .5) + (4/3, 4/3)) / 3.
    np.testing.assert_allclose(
        quad.centroid(), [10.0 / 9.0, 7.0 / 9.0], atol=1e-15, err_msg="trapezoid"
    )
    np.testing.assert_allclose(
        convex_hull([[0.0, 0.0], [2.0, 4.0]]).centroid(), [1.0, 2.0], err_msg="segment midpoint"
    )
    np.testing.assert_allclose(convex_hull([[5.0, 6.0]]).centroid(), [5.0, 6.0], err_msg="point")


# --------------------------------------------------------------------------------------------
# Soles and contact modes
# --------------------------------------------------------------------------------------------

TOE_L, HEEL_L, INNER, OUTER = 0.15, 0.05, 0.04, 0.06


def test_sole_vertices_layout() -> None:
    left = sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "left")
    right = sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "right")
    np.testing.assert_array_equal(
        left, [[-0.05, -0.04], [0.15, -0.04], [0.15, 0.06], [-0.05, 0.06]], err_msg="left sole"
    )
    np.testing.assert_array_equal(
        right, [[-0.05, -0.06], [0.15, -0.06], [0.15, 0.04], [-0.05, 0.04]], err_msg="right sole"
    )
    assert signed_area(left) == pytest.approx(0.2 * 0.1), "left CCW with area 0.02"
    assert signed_area(right) == pytest.approx(0.2 * 0.1), "right CCW with area 0.02"
    np.testing.assert_array_equal(left[list(TOE), 0], 0.15, err_msg="TOE rows at x = +toe")
    np.testing.assert_array_equal(left[list(HEEL), 0], -0.05, err_msg="HEEL rows at x = -heel")
    np.testing.assert_array_equal(
        toe_edge(TOE_L, HEEL_L, INNER, OUTER, "right"), [[0.15, -0.06], [0.15, 0.04]], "toe"
    )
    np.testing.assert_array_equal(
        heel_edge(TOE_L, HEEL_L, INNER, OUTER, "left"), [[-0.05, 0.06], [-0.05, -0.04]], "heel"
    )
    with pytest.raises(ValueError):
        sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "middle")
    # the robot's FootGeometry is this very definition
    foot = FootGeometry(toe=TOE_L, heel=HEEL_L, inner=INNER, outer=OUTER)
    np.testing.assert_array_equal(foot.vertices(Side.LEFT), left)
    np.testing.assert_array_equal(foot.vertices(Side.RIGHT), right)
    assert (TOE, HEEL) == (TOE_VERTICES, HEEL_VERTICES)


def test_place_sole_yaw() -> None:
    sole = sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "left")
    world = place_sole(sole, [1.0, 2.0], yaw=np.pi / 2)
    # (x, y) -> (-y, x) + (1, 2)
    np.testing.assert_allclose(
        world,
        [[1.04, 1.95], [1.04, 2.15], [0.94, 2.15], [0.94, 1.95]],
        atol=1e-15,
        err_msg="90 deg yaw",
    )


def _feet_side_by_side() -> tuple[np.ndarray, np.ndarray]:
    """Right (stance) sole at (0, -0.1), left (swing) sole at (0, +0.1): 0.2 m apart."""
    right = place_sole(sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "right"), [0.0, -0.1])
    left = place_sole(sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "left"), [0.0, 0.1])
    return right, left


@pytest.mark.parametrize(
    ("mode", "expected"),
    [
        # Both soles: x in [-0.05, 0.15], y in [-0.16, 0.16]; inner corners lie on the edges.
        (ContactMode.DOUBLE, [[-0.05, -0.16], [0.15, -0.16], [0.15, 0.16], [-0.05, 0.16]]),
        # Right sole + left toe (0.15, 0.06), (0.15, 0.16); (0.15, 0.06) lies on x = 0.15.
        (ContactMode.PRE_SWING, [[-0.05, -0.16], [0.15, -0.16], [0.15, 0.16], [-0.05, -0.06]]),
        # Right sole only.
        (ContactMode.SINGLE, [[-0.05, -0.16], [0.15, -0.16], [0.15, -0.06], [-0.05, -0.06]]),
        # Right sole + left heel (-0.05, 0.16), (-0.05, 0.06); (-0.05, 0.06) lies on x = -0.05.
        (ContactMode.POST_SWING, [[-0.05, -0.16], [0.15, -0.16], [0.15, -0.06], [-0.05, 0.16]]),
    ],
)
def test_contact_mode_polygons_side_by_side(mode: ContactMode, expected: list[list[float]]) -> None:
    stance, swing = _feet_side_by_side()
    poly = support_polygon(mode, stance, swing)
    assert_same_cycle(poly.vertices, expected, f"{mode.name} support polygon")


def test_contact_mode_polygon_areas() -> None:
    stance, swing = _feet_side_by_side()
    areas = {m: support_polygon(m, stance, swing).area for m in ContactMode}
    assert areas[ContactMode.DOUBLE] == pytest.approx(0.2 * 0.32), "double: 0.2 x 0.32"
    assert areas[ContactMode.SINGLE] == pytest.approx(0.2 * 0.1), "single: one sole"
    # Trapezoid with parallel sides x = -0.05 (length 0.1) and x = 0.15 (length 0.32), width 0.2.
    assert areas[ContactMode.PRE_SWING] == pytest.approx(0.2 * (0.1 + 0.32) / 2), "pre-swing"
    assert areas[ContactMode.POST_SWING] == pytest.approx(0.2 * (0.1 + 0.32) / 2), "post-swing"


def test_pre_swing_with_step_length() -> None:
    # Stance left sole at (0.3, 0.1), swing right sole behind at (0, -0.1), 0.2 m apart laterally.
    stance = place_sole(sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "left"), [0.3, 0.1])
    swing = place_sole(sole_vertices(TOE_L, HEEL_L, INNER, OUTER, "right"), [0.0, -0.1])
    poly = support_polygon(ContactMode.PRE_SWING, stance, swing)
    # Hull of the left sole [0.25, 0.45] x [0.06, 0.16] and the right toe (0.15, -0.16),
    # (0.15, -0.06); the left heel-inner corner (0.25, 0.06) is interior.
    expected = [[0.15, -0.16], [0.45, 0.06], [0.45, 0.16], [0.25, 0.16], [0.15, -0.06]]
    assert_same_cycle(poly.vertices, expected, "pre-swing with a step")
    single = support_polygon(ContactMode.SINGLE, stance)
    assert_same_cycle(
        single.vertices,
        [[0.25, 0.06], [0.45, 0.06], [0.45, 0.16], [0.25, 0.16]],
        "single support needs no swing sole",
    )
    with pytest.raises(ValueError, match="swing_vertices_world"):
        support_polygon(ContactMode.DOUBLE, stance)


def test_hull_with_rounding_noise_on_a_collinear_edge():
    """Contact points from forward kinematics lie 1e-17 m off a sole edge (found in a stop)."""
    base = np.array(
        [
            [-0.06, -0.045],
            [0.1, -0.045],
            [0.1, 0.045],
            [-0.06, 0.045],
            [-0.06, 0.115],
            [-0.06, 0.205],
        ]
    )
    expected = {(-0.06, -0.045), (0.1, -0.045), (0.1, 0.045), (-0.06, 0.205)}
    for d4, d5 in [(1e-17, -1e-17), (5e-18, 5e-18), (-3e-16, 2e-16), (0.0, -1e-17)]:
        pts = base.copy()
        pts[4, 0] += d4
        pts[5, 0] += d5
        hull = convex_hull(pts)
        got = {tuple(np.round(v, 9)) for v in hull.vertices}
        assert got == expected, f"{d4=} {d5=} {hull.vertices}"
        assert hull.margin(np.array([-0.0229, -0.0043])) > 0.03


def test_hull_of_side_by_side_soles_with_solver_tolerance():
    """Two soles side by side whose edges are collinear only to 1e-10 m (a stop's landing)."""
    pts = np.array(
        [
            [-0.06, -0.045],
            [0.1, -0.045],
            [0.1, 0.045],
            [-0.06, 0.045],
            [-0.06 + 1e-10, 0.115],
            [0.1 - 1e-10, 0.115],
            [0.1 + 1e-10, 0.205],
            [-0.06 - 2e-10, 0.205],
        ]
    )
    hull = convex_hull(pts)
    assert hull.n_vertices == 4, hull.vertices
    assert abs(hull.area - 0.16 * 0.25) < 1e-9
    assert hull.margin(np.array([0.0755, -0.0324])) > 0.012


# --------------------------------------------------------------------------------------------
# batched per-sample geometry (the verifier's): against brute force and closed forms
# --------------------------------------------------------------------------------------------
def _brute_margin(poly: np.ndarray, p: np.ndarray, n: int = 4001) -> float:
    """Signed distance by dense sampling of the boundary; the sign by the half-spaces."""
    k = len(poly)
    s = np.linspace(0.0, 1.0, n)[:, None]
    edges = [poly[i] + s * (poly[(i + 1) % k] - poly[i]) for i in range(k)]
    d = np.min(np.linalg.norm(np.vstack(edges) - p, axis=1))
    inside = all(
        (poly[(i + 1) % k, 0] - poly[i, 0]) * (p[1] - poly[i, 1])
        - (poly[(i + 1) % k, 1] - poly[i, 1]) * (p[0] - poly[i, 0])
        >= 0.0
        for i in range(k)
    )
    return d if inside else -d


def _random_sole_polygons(rng: np.random.Generator, n: int) -> np.ndarray:
    """n rotated, shifted 0.2 x 0.1 m rectangles (CCW), as the soles' floor projections."""
    base = np.array([[-0.05, -0.05], [0.15, -0.05], [0.15, 0.05], [-0.05, 0.05]])
    yaw = rng.uniform(-np.pi, np.pi, n)
    R = np.stack([np.cos(yaw), -np.sin(yaw), np.sin(yaw), np.cos(yaw)], 1).reshape(n, 2, 2)
    return np.einsum("nij,kj->nki", R, base) + rng.uniform(-0.3, 0.3, (n, 1, 2))


def test_polygon_margins_match_brute_force_and_convex_polygon():
    from wpsynth.model.support import polygon_margins

    rng = np.random.default_rng(3)
    P = _random_sole_polygons(rng, 60)
    pts = P.mean(axis=1) + rng.uniform(-0.2, 0.2, (60, 2))
    m = polygon_margins(P, pts)
    brute = np.array([_brute_margin(P[i], pts[i]) for i in range(60)])
    np.testing.assert_allclose(m, brute, atol=1e-4)  # the sampling's resolution
    assert (m > 0).any() and (m < 0).any()
    one = np.array([ConvexPolygon(P[i]).margin(pts[i]) for i in range(60)])
    np.testing.assert_allclose(m, one, rtol=0, atol=1e-15)


def test_segment_margins_closed_form():
    from wpsynth.model.support import segment_margins

    a = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    b = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])
    pts = np.array([[0.5, 0.3], [-0.3, 0.4], [1.6, -0.8]])
    np.testing.assert_allclose(segment_margins(a, b, pts), [-0.3, -0.5, -1.0])


def test_hull_margins_equal_per_sample_hulls():
    from wpsynth.model.support import hull_margins

    rng = np.random.default_rng(5)
    # a rigid set of six points (two soles' corners) drifting slowly, as in a contact phase
    base = np.vstack([np.array(UNIT_SQUARE) * 0.1, [[0.2, 0.02], [0.25, 0.08]]])
    P = base[None] + np.cumsum(rng.normal(0, 1e-4, (50, 1, 2)), axis=0)
    pts = rng.uniform(-0.05, 0.3, (50, 2))
    ref = np.array([convex_hull(P[i]).margin(pts[i]) for i in range(50)])
    np.testing.assert_allclose(hull_margins(P, pts), ref, rtol=0, atol=1e-15)
    # degenerate sets (a segment of two points) are taken sample by sample
    seg = np.array([[[0.0, 0.0], [1.0, 0.0]]] * 3)
    np.testing.assert_allclose(
        hull_margins(seg, np.array([[0.5, 0.2], [2.0, 0.0], [-1.0, 0.0]])), [-0.2, -1.0, -1.0]
    )


def test_hull_spans():
    from wpsynth.model.support import hull_spans

    P = np.array([UNIT_SQUARE + [[0.5, 0.5]], UNIT_SQUARE + [[1.5, 0.5]]], float)
    # the square is the hull of the first set (its fifth point inside) but not of the second
    assert hull_spans(P, [0, 1, 2, 3]).tolist() == [True, False]
    assert hull_spans(P[:1], [0, 3, 2, 1]).tolist() == [False]  # clockwise


def test_offset_polygon_closed_forms():
    from wpsynth.model.support import offset_polygon

    sq = np.column_stack([np.array(UNIT_SQUARE), np.zeros(4)])
    grown = offset_polygon(sq, 0.1)
    assert_same_cycle(
        grown[:, :2], [[-0.1, -0.1], [1.1, -0.1], [1.1, 1.1], [-0.1, 1.1]], "grown square"
    )
    shrunk = offset_polygon(sq[None], -0.25)[0]
    assert_same_cycle(
        shrunk[:, :2], [[0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75]], "shrunk"
    )
    seg = offset_polygon(np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]), 0.1)
    np.testing.assert_allclose(np.sort(seg[:, 0]), [-0.1, -0.1, 2.1, 2.1])
    np.testing.assert_allclose(np.sort(seg[:, 1]), [-0.1, -0.1, 0.1, 0.1])
    pt = offset_polygon(np.array([[1.0, 1.0, 0.0]]), 0.1)
    np.testing.assert_allclose(np.abs(pt[:, :2] - 1.0), 0.1)
