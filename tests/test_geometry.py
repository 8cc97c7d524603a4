"""Property tests of relotamp.geometry, with shapely as the oracle for exact 2-D geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from relotamp.geometry import (
    MAX_SAMPLE_SPACING,
    ConvexPolygon,
    RobotFootprint,
    SweepChecker,
    all_pushing_poses,
    angle_distance,
    carried_object_pose,
    compose,
    inverse,
    object_offset_in_robot,
    pad_polygons,
    polygon_distance_paired,
    polygons_inside_rect,
    polygons_overlap,
    polygons_overlap_paired,
    pushing_pose,
    transform_points,
    unit_vector,
    wrap_angle,
)
from relotamp.geometry import collision as collision_module

TWO_PI = 2.0 * math.pi
FP = RobotFootprint()
SQUARE = ConvexPolygon.square(0.15)
ROOM = (0.0, 0.0, 4.0, 5.2)
# Oracle band: cases within this of a decision boundary are ambiguous under rounding.
BAND = 1e-7

FAST = settings(max_examples=60, deadline=None)
MEDIUM = settings(max_examples=120, deadline=None)

coord = st.floats(-3.0, 3.0, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
pose = st.tuples(coord, coord, angle).map(np.array)


def pose_array(n_min: int = 1, n_max: int = 8):
    return st.lists(pose, min_size=n_min, max_size=n_max).map(np.array)


@st.composite
def convex_polygons(draw, max_size: float = 1.0) -> ConvexPolygon:
    """Random strictly convex polygons with the origin at their centroid."""
    pts = draw(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)), min_size=3, max_size=9))
    hull = shapely.MultiPoint(pts).convex_hull
    assume(isinstance(hull, Polygon) and hull.area > 0.05)
    v = np.asarray(hull.exterior.coords)[:-1] * max_size
    # no sliver faces (valid, but they make the point probes below meaningless)
    assume(np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1).min() > 0.02 * max_size)
    v -= np.asarray(hull.centroid.coords[0]) * max_size
    try:
        return ConvexPolygon.from_vertices(v)
    except ValueError:  # nearly collinear hull vertices
        assume(False)
        raise


regular_polygons = st.builds(ConvexPolygon.regular, st.integers(3, 8), st.floats(0.05, 0.5)) | st.builds(
    ConvexPolygon.rectangle, st.floats(0.05, 0.6), st.floats(0.05, 0.6)
)


def shapely_polys(P: np.ndarray) -> list[Polygon]:
    return [Polygon(p) for p in P]


def intersection_area(a: Polygon, b: Polygon) -> float:
    """Area of a & b.  Snap-rounded: GEOS's floating overlay can return a spurious large area
    for convex polygons touching along a (nearly) collinear edge (seen with GEOS 3.14)."""
    return shapely.intersection(a, b, grid_size=1e-12).area


# ----------------------------------------------------------------------------- SE(2)


@given(st.floats(-1e3, 1e3, allow_nan=False))
def test_wrap_angle_range_and_equivalence(a):
    w = float(wrap_angle(a))
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_wrap_angle_boundaries():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-1e-300) <= 0.0
    np.testing.assert_allclose(wrap_angle([0.0, 3 * math.pi, -3 * math.pi]), [0, math.pi, math.pi])


@given(angle, angle, st.sampled_from([TWO_PI, math.pi, math.pi / 2, TWO_PI / 6]))
def test_angle_distance_matches_brute_force(a, b, period):
    d = float(angle_distance(a, b, period))
    brute = min(abs(a - b + k * period) for k in range(-200, 201))
    assert 0.0 <= d <= period / 2 + 1e-12
    assert d == pytest.approx(brute, abs=1e-9)


def test_angle_distance_square_symmetry():
    assert angle_distance(0.0, math.pi / 2, SQUARE.symmetry_period) == pytest.approx(0.0)
    assert angle_distance(0.1, math.pi - 0.1, math.pi) == pytest.approx(0.2)
    with pytest.raises(ValueError):
        angle_distance(0.0, 1.0, 0.0)


def assert_pose_close(X, Y, tol=1e-9):
    X, Y = np.asarray(X), np.asarray(Y)
    np.testing.assert_allclose(X[..., :2], Y[..., :2], atol=tol)
    np.testing.assert_allclose(angle_distance(X[..., 2], Y[..., 2]), 0.0, atol=tol)


@given(pose_array(), pose_array())
def test_compose_inverse_round_trip(X, Y):
    n = min(len(X), len(Y))
    X, Y = X[:n], Y[:n]
    identity = np.zeros(3)
    assert_pose_close(compose(X, inverse(X)), np.broadcast_to(identity, X.shape))
    assert_pose_close(compose(inverse(X), X), np.broadcast_to(identity, X.shape))
    assert_pose_close(compose(inverse(X), compose(X, Y)), Y)
    assert_pose_close(inverse(inverse(X)), X)
    assert_pose_close(inverse(compose(X, Y)), compose(inverse(Y), inverse(X)))
    assert np.all(np.abs(compose(X, Y)[..., 2]) <= math.pi)


@given(pose_array(3, 3))
def test_compose_associative_and_broadcasting(X):
    A, B, C = X
    assert_pose_close(compose(compose(A, B), C), compose(A, compose(B, C)))
    out = compose(X[:, None, :], X[None, :, :])
    assert out.shape == (3, 3, 3)
    assert_pose_close(out[1, 2], compose(X[1], X[2]))


@given(pose_array(), st.lists(st.tuples(coord, coord), min_size=1, max_size=6).map(np.array))
def test_transform_points_matches_rotation_matrix(X, p):
    out = transform_points(X, p)
    assert out.shape == (len(X), len(p), 2)
    for i, (x, y, th) in enumerate(X):
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        np.testing.assert_allclose(out[i], p @ R.T + [x, y], atol=1e-12)


@given(pose, pose, st.lists(st.tuples(coord, coord), min_size=1, max_size=4).map(np.array))
def test_transform_points_composes(X_AB, X_BC, p_CQ):
    lhs = transform_points(compose(X_AB, X_BC), p_CQ)
    rhs = transform_points(X_AB, transform_points(X_BC, p_CQ))
    np.testing.assert_allclose(lhs, rhs, atol=1e-9)


def test_pose_shape_errors():
    with pytest.raises(ValueError):
        compose(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError):
        transform_points(np.zeros(3), np.zeros((4, 3)))


# ----------------------------------------------------------------------------- polygons


@pytest.mark.parametrize(
    ("polygon", "count"),
    [
        (ConvexPolygon.square(0.15), 4),
        (ConvexPolygon.rectangle(0.3, 0.1), 2),
        (ConvexPolygon.regular(6, 0.1), 6),
        (ConvexPolygon.regular(3, 0.2), 3),
        (ConvexPolygon.regular(5, 0.2), 5),
        (ConvexPolygon.from_vertices([[0.2, -0.1], [0.1, 0.3], [-0.2, 0.1], [-0.1, -0.2]]), 1),
        # a square whose reference point is off-centre has no rotational symmetry about it
        (ConvexPolygon.from_vertices([[0.1, -0.05], [0.1, 0.1], [-0.05, 0.1], [-0.05, -0.05]]), 1),
    ],
)
def test_symmetry_counts(polygon, count):
    angles = polygon.symmetry_angles()
    assert len(angles) == count
    assert angles[0] == 0.0 and np.all(np.diff(angles) > 0) and angles[-1] < TWO_PI
    np.testing.assert_allclose(angles, np.arange(count) * TWO_PI / count, atol=1e-9)
    assert polygon.symmetry_period == pytest.approx(TWO_PI / count)
    # every symmetry maps the vertex set onto itself
    for a in angles:
        rotated = polygon.at(np.array([0.0, 0.0, a]))
        d = np.linalg.norm(rotated[:, None] - polygon.vertices[None], axis=-1).min(axis=1)
        assert np.all(d < 1e-9)


def test_square_faces_and_regular_equivalence():
    sq = ConvexPolygon.square(0.15)
    assert sq.num_faces == 4
    np.testing.assert_allclose(sq.face_normal_angles, [0, math.pi / 2, math.pi, -math.pi / 2])
    np.testing.assert_allclose(sq.apothems, 0.075)
    np.testing.assert_allclose(sq.face_midpoints, sq.contact_points, atol=1e-15)
    assert sq.area == pytest.approx(0.0225)
    assert sq.circumradius == pytest.approx(0.075 * math.sqrt(2))
    np.testing.assert_allclose(ConvexPolygon.regular(4, 0.15).vertices, sq.vertices, atol=1e-15)
    assert ConvexPolygon.regular(4, 0.15) != ConvexPolygon.rectangle(0.15, 0.16)
    assert sq == ConvexPolygon.square(0.15) and hash(sq) == hash(ConvexPolygon.square(0.15))
    with pytest.raises(ValueError):
        sq.vertices[0, 0] = 1.0  # immutable


@MEDIUM
@given(convex_polygons())
def test_polygon_properties_match_shapely(poly):
    sp = Polygon(poly.vertices)
    assert poly.area == pytest.approx(sp.area, rel=1e-9)
    assert poly.area > 0  # CCW
    np.testing.assert_allclose(np.linalg.norm(poly.face_normals, axis=1), 1.0)
    np.testing.assert_allclose(np.cos(poly.face_normal_angles), poly.face_normals[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.sin(poly.face_normal_angles), poly.face_normals[:, 1], atol=1e-12)
    origin = shapely.Point(0.0, 0.0)
    assert sp.contains(origin)
    assert poly.apothems.min() == pytest.approx(sp.exterior.distance(origin), abs=1e-9)
    assert poly.circumradius == pytest.approx(sp.hausdorff_distance(origin), abs=1e-9)
    for k in range(poly.num_faces):
        # outward: a point just beyond the face midpoint is outside; just inside is inside
        mid, n = poly.face_midpoints[k], poly.face_normals[k]
        assert not sp.contains(shapely.Point(*(mid + 1e-6 * n)))
        assert sp.contains(shapely.Point(*(mid - 1e-6 * n)))
        # the contact point lies on face k's line at distance apothem along the normal
        assert np.dot(poly.contact_points[k] - poly.vertices[k], n) == pytest.approx(0, abs=1e-12)
    c, r = poly.bounding_circle
    assert np.all(np.linalg.norm(poly.vertices - c, axis=1) <= r + 1e-12)


def test_from_vertices_reorders_clockwise():
    ccw = np.array([[0.1, -0.1], [0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1]])
    cw = ccw[[0, 3, 2, 1]]
    poly = ConvexPolygon.from_vertices(cw)
    assert poly.area > 0
    np.testing.assert_array_equal(poly.vertices[0], cw[0])  # vertex 0 kept first
    assert {tuple(v) for v in poly.vertices} == {tuple(v) for v in ccw}
    assert ConvexPolygon(cw) == poly


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([[0.1, 0.0], [0.0, 0.1]], "at least 3 vertices"),
        ([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [-0.1, -0.1, 0.0]], r"shape \(K, 2\)"),
        ([[0.1, -0.1], [np.nan, 0.1], [-0.1, 0.0]], "finite"),
        ([[0.1, -0.1], [0.1, -0.1], [0.0, 0.1], [-0.1, -0.1]], "coincide"),
        ([[0.1, -0.1], [0.1, 0.0], [0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1]], "collinear"),
        ([[0.2, -0.2], [0.05, 0.0], [0.2, 0.2], [-0.2, 0.2], [-0.2, -0.2]], "not convex"),
        ([[1.0, 0.0], [0.5, 0.5], [0.5, -0.5]], "origin"),
        ([[0.1, -0.1], [0.1, 0.1], [0.0, 0.0]], "origin"),  # origin on a vertex
        ([[0.1, -0.1], [0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]], "coincide"),
        ("abc", "numeric"),
    ],
)
def test_from_vertices_rejects(vertices, message):
    with pytest.raises(ValueError, match=message):
        ConvexPolygon.from_vertices(vertices)


def test_from_vertices_rejects_self_intersecting_star():
    k = np.arange(5)
    ang = math.pi / 2 + 2 * math.pi * (2 * k % 5) / 5  # pentagram order 0, 2, 4, 1, 3
    with pytest.raises(ValueError, match="self-intersecting"):
        ConvexPolygon.from_vertices(np.column_stack([np.cos(ang), np.sin(ang)]))


def test_constructor_argument_errors():
    with pytest.raises(ValueError):
        ConvexPolygon.square(0.0)
    with pytest.raises(ValueError):
        ConvexPolygon.regular(2, 0.1)
    with pytest.raises(ValueError):
        RobotFootprint(front=-1.0)


# ----------------------------------------------------------------------------- collision


def oracle_overlap(a: Polygon, b: Polygon, margin: float) -> bool | None:
    """Expected answer, or None inside the ambiguous band around the decision boundary."""
    if intersection_area(a, b) > BAND:
        return True
    d = a.distance(b)
    if d < margin - BAND:
        return True
    if d > margin + BAND:
        return False
    return None


@MEDIUM
@given(
    st.lists(convex_polygons(0.5), min_size=1, max_size=3),
    st.lists(convex_polygons(0.5), min_size=1, max_size=3),
    pose_array(1, 5).map(lambda X: X * [0.4, 0.4, 1.0]),
    pose_array(1, 5).map(lambda X: X * [0.4, 0.4, 1.0]),
    st.sampled_from([0.0, 0.0, 0.02, 0.1, 0.3]),
)
def test_polygons_overlap_matches_shapely(pa, pb, XA, XB, margin):
    A = pad_polygons([pa[i % len(pa)].at(x) for i, x in enumerate(XA)])
    B = pad_polygons([pb[j % len(pb)].at(x) for j, x in enumerate(XB)])
    got = polygons_overlap(A, B, margin)
    assert got.shape == (len(A), len(B)) and got.dtype == bool
    sa, sb = shapely_polys(A), shapely_polys(B)
    for i in range(len(A)):
        for j in range(len(B)):
            expected = oracle_overlap(sa[i], sb[j], margin)
            if expected is not None:
                assert got[i, j] == expected, (i, j, sa[i].distance(sb[j]))
    # paired variant and distance agree with the pairwise one
    n = min(len(A), len(B))
    np.testing.assert_array_equal(polygons_overlap_paired(A[:n], B[:n], margin), got[np.arange(n), np.arange(n)])
    dist = polygon_distance_paired(A[:n], B[:n])
    np.testing.assert_allclose(dist, [sa[k].distance(sb[k]) for k in range(n)], atol=1e-9)


@FAST
@given(convex_polygons(0.3), pose_array(5, 30), st.sampled_from([0.0, 0.05]))
def test_polygons_overlap_blocked_equals_unblocked(poly, X, margin):
    X = X * [0.3, 0.3, 1.0]
    P = poly.at(X)
    full = polygons_overlap(P, P, margin)
    old = collision_module._PREFILTER_BLOCK, collision_module._PAIR_BLOCK
    try:
        collision_module._PREFILTER_BLOCK, collision_module._PAIR_BLOCK = 7, 5
        blocked = polygons_overlap(P, P, margin)
        paired = polygons_overlap_paired(P, P[::-1], margin)
    finally:
        collision_module._PREFILTER_BLOCK, collision_module._PAIR_BLOCK = old
    np.testing.assert_array_equal(full, blocked)
    np.testing.assert_array_equal(paired, full[np.arange(len(P)), np.arange(len(P))[::-1]])
    assert np.all(np.diag(full))  # a polygon overlaps itself


def test_touching_is_not_overlap_and_margin_is_euclidean():
    unit = ConvexPolygon.square(1.0)
    a = unit.at(np.zeros(3))
    side = unit.at(np.array([1.0, 0.3, 0.0]))  # shares part of an edge
    corner = unit.at(np.array([1.0, 1.0, 0.0]))  # shares one corner
    assert not polygons_overlap(a, side)[0, 0]
    assert not polygons_overlap(a, corner)[0, 0]
    assert polygons_overlap(a, side, 1e-6)[0, 0]
    assert polygons_overlap(a, unit.at(np.array([1.0 - 1e-9, 0.0, 0.0])))[0, 0]
    # corner-to-corner gap: SAT along the edge normals sees only 0.1, the true gap is 0.1*sqrt2
    diag = unit.at(np.array([1.1, 1.1, 0.0]))
    true_gap = 0.1 * math.sqrt(2.0)
    assert polygons_overlap(a, diag, true_gap + 1e-6)[0, 0]
    assert not polygons_overlap(a, diag, true_gap - 1e-6)[0, 0]
    assert not polygons_overlap(a, diag, 0.12)[0, 0]  # a mitred SAT would say True
    with pytest.raises(ValueError):
        polygons_overlap(a, diag, -0.1)


def test_padded_polygons_behave_like_unpadded():
    tri = ConvexPolygon.regular(3, 0.5)
    X = np.array([[0.0, 0.0, 0.3], [0.6, 0.1, 1.0], [3.0, 3.0, 0.0]])
    P3 = tri.at(X)
    P5 = pad_polygons([p for p in P3] + [ConvexPolygon.regular(5, 0.3).at(np.zeros(3))])
    assert P5.shape == (4, 5, 2)
    Q = SQUARE.at(np.array([[0.3, 0.0, 0.0], [2.9, 3.0, 0.5]]))
    for m in (0.0, 0.1):
        np.testing.assert_array_equal(polygons_overlap(P3, Q, m), polygons_overlap(P5[:3], Q, m))


@MEDIUM
@given(convex_polygons(0.4), pose_array(1, 6), st.sampled_from([0.0, 0.0, 0.05, 0.2]))
def test_polygons_inside_rect_matches_shapely_within(poly, X, margin):
    X = X * [0.6, 0.6, 1.0] + [1.0, 1.0, 0.0]
    bounds = (0.0, 0.0, 2.0, 2.5)
    P = poly.at(X)
    got = polygons_inside_rect(P, bounds, margin)
    shrunk = box(bounds[0] + margin, bounds[1] + margin, bounds[2] - margin, bounds[3] - margin)
    for p, g in zip(shapely_polys(P), got, strict=True):
        if p.buffer(BAND, join_style="mitre").within(shrunk):
            assert g
        elif not p.within(shrunk.buffer(BAND, join_style="mitre")):
            assert not g


def test_inside_rect_touching_wall_counts_inside():
    P = SQUARE.at(np.array([[0.075, 0.075, 0.0], [0.074, 1.0, 0.0]]))
    np.testing.assert_array_equal(polygons_inside_rect(P, ROOM), [True, False])
    np.testing.assert_array_equal(polygons_inside_rect(P, ROOM, 0.01), [False, False])


# ----------------------------------------------------------------------------- pushing poses


@MEDIUM
@given(st.one_of(regular_polygons, convex_polygons(0.3)), pose_array(1, 6))
def test_pushing_pose_contact_geometry(poly, X_WO):
    X_WR = all_pushing_poses(X_WO, poly)
    assert X_WR.shape == (len(X_WO), poly.num_faces, 3)
    for k in range(poly.num_faces):
        Xk = pushing_pose(X_WO, poly, k)
        assert_pose_close(Xk, X_WR[:, k])
        bumper_W = transform_points(Xk, np.array([[FP.front, 0.0]]))[:, 0]
        contact_W = transform_points(X_WO, poly.contact_points[k : k + 1])[:, 0]
        np.testing.assert_allclose(bumper_W, contact_W, atol=1e-9)
        # heading is the inward normal of face k in the world
        n_W = unit_vector(X_WO[:, 2] + poly.face_normal_angles[k])
        np.testing.assert_allclose(unit_vector(Xk[:, 2]), -n_W, atol=1e-9)
        # DESIGN.md section 2: p = c(o) - (LF + a) u(theta_k)
        expected_p = X_WO[:, :2] - (FP.front + poly.apothems[k]) * unit_vector(Xk[:, 2])
        np.testing.assert_allclose(Xk[:, :2], expected_p, atol=1e-9)
        # the inverse map and the constant offset
        assert_pose_close(carried_object_pose(Xk, poly, k), X_WO)
        X_RO = object_offset_in_robot(poly, k)
        assert_pose_close(compose(inverse(Xk), X_WO), np.broadcast_to(X_RO, X_WO.shape))
        assert X_RO[0] == pytest.approx(FP.front + poly.apothems[k]) and X_RO[1] == 0.0
        # robot and object do not overlap; they touch where the contact point is on the face
        robot, obj = FP.polygon.at(Xk), poly.at(X_WO)
        assert not polygons_overlap_paired(robot, obj).any()
        for r, o in zip(shapely_polys(robot), shapely_polys(obj), strict=True):
            assert intersection_area(r, o) < 1e-9
            assert (r.distance(o) < 1e-9) or not poly.contact_on_face[k]
        # exactly: the whole object lies ahead of the bumper line x_R = LF
        p_RQ = transform_points(inverse(Xk), poly.at(X_WO))
        assert np.all(p_RQ[..., 0] >= FP.front - 1e-9)


@FAST
@given(regular_polygons, pose_array(1, 4))
def test_regular_polygon_contact_is_face_midpoint(poly, X_WO):
    np.testing.assert_allclose(poly.contact_points, poly.face_midpoints, atol=1e-12)
    assert poly.contact_on_face.all()


def test_contact_off_face_is_flagged():
    # an obtuse triangle: the foot of the perpendicular to face 1 misses the segment
    tri = ConvexPolygon.from_vertices([[0.2, -0.375], [-0.1, 0.225], [-0.1, 0.15]])
    assert not tri.contact_on_face.all() and tri.contact_on_face.any()


def test_pushing_pose_square_example_and_errors():
    X_WO = np.array([2.0, 1.0, 0.0])
    # face 2 has normal -x: the robot comes from the -x side heading +x
    X_WR = pushing_pose(X_WO, SQUARE, 2)
    np.testing.assert_allclose(X_WR, [2.0 - 0.075 - 0.375, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(object_offset_in_robot(SQUARE, 2), [0.45, 0.0, 0.0], atol=1e-12)
    # batched face indices broadcast against the poses
    many = pushing_pose(np.tile(X_WO, (4, 1)), SQUARE, np.arange(4))
    assert_pose_close(many, all_pushing_poses(X_WO, SQUARE))
    custom = RobotFootprint(rear=0.1, front=0.5, width=0.3)
    np.testing.assert_allclose(custom.pushing_pose(X_WO, SQUARE, 2)[0], 2.0 - 0.575)
    assert FP.polygon.num_faces == 4 and FP.polygon.face_normal_angles[0] == 0.0
    for bad in (4, -1, 1.5, True):
        with pytest.raises(ValueError):
            pushing_pose(X_WO, SQUARE, bad)


# ----------------------------------------------------------------------------- sweep checker


def straight_path(start, end, spacing=0.01) -> np.ndarray:
    start, end = np.asarray(start, float), np.asarray(end, float)
    n = int(math.ceil(np.linalg.norm(end[:2] - start[:2]) / spacing)) + 1
    t = np.linspace(0.0, 1.0, n)[:, None]
    return start + t * (end - start)


def checker(obstacle_poses, **kwargs) -> SweepChecker:
    X = np.asarray(obstacle_poses, float).reshape(-1, 3)
    return SweepChecker(ROOM, FP, SQUARE.at(X), **kwargs)


def test_path_crossing_obstacle_rejected_and_clear_path_accepted():
    chk = checker([[2.0, 1.0, 0.3]])
    crossing = straight_path([0.5, 1.0, 0.0], [3.0, 1.0, 0.0])
    clear = straight_path([0.5, 2.0, 0.0], [3.0, 2.0, 0.0])
    np.testing.assert_array_equal(chk.path_free(np.stack([crossing, clear])), [False, True])
    first = chk.first_collision(np.stack([crossing, clear]))
    assert first[1] == -1
    # the first hit is where the bumper reaches the obstacle's bounding box
    assert crossing[first[0], 0] + FP.front >= 2.0 - SQUARE.circumradius - 0.011
    assert chk.poses_free(crossing[first[0] - 1]) and not chk.poses_free(crossing[first[0]])


def test_footprint_poking_out_of_wall_rejected():
    chk = checker([])
    # reference point (rear axle) well inside, bumper through the east wall
    assert not chk.poses_free(np.array([3.8, 2.0, 0.0]))
    assert chk.poses_free(np.array([4.0 - FP.front, 2.0, 0.0]))  # bumper touching the wall
    # the rear corners poke out of the south wall when turned
    assert not chk.poses_free(np.array([1.0, 0.15, math.pi / 4]))
    assert chk.poses_free(np.array([1.0, 0.5, math.pi / 4]))
    # the carried object pokes out even though the robot is inside
    X = np.array([4.0 - FP.front - 0.1, 2.0, 0.0])
    assert chk.poses_free(X) and not chk.poses_free(X, SQUARE, 2)


def test_heading_sign_matters():
    """The reference code tested the footprint at -theta; make sure we do not."""
    chk = checker([[1.3, 1.3, 0.0]])
    X = np.array([1.0, 1.0, math.pi / 4])
    assert not chk.poses_free(X)
    assert chk.poses_free(X * [1, 1, -1])


def test_margin_behaviour():
    # obstacle face 0.05 m ahead of the bumper
    gap = 0.05
    X = np.array([1.0, 2.0, 0.0])
    obstacle = [[1.0 + FP.front + gap + 0.075, 2.0, 0.0]]
    assert checker(obstacle, margin=0.0).poses_free(X)
    assert checker(obstacle, margin=gap - 1e-6).poses_free(X)
    assert not checker(obstacle, margin=gap + 1e-6).poses_free(X)
    # margin applies to the walls too
    Xw = np.array([4.0 - FP.front - gap, 2.0, 0.0])
    assert checker([], margin=gap - 1e-6).poses_free(Xw)
    assert not checker([], margin=gap + 1e-6).poses_free(Xw)


def test_carried_object_and_ignore():
    X = np.array([1.0, 2.0, 0.0])
    X_WO = carried_object_pose(X, SQUARE, 2)
    ahead = compose(X_WO, np.array([0.1, 0.0, 0.0]))  # overlaps the front of the carried block
    chk = SweepChecker(ROOM, FP, SQUARE.at(np.stack([ahead, [3.0, 4.0, 0.0]])))
    assert chk.poses_free(X)  # robot alone is clear
    assert not chk.poses_free(X, SQUARE, 2)  # but the pushed block hits the obstacle
    assert chk.poses_free(X, SQUARE, 2, ignore=[0])
    assert chk.poses_free(X, SQUARE, 2, ignore=np.array([True, False]))
    assert not chk.poses_free(X, SQUARE, 2, ignore=np.array([False, True]))
    np.testing.assert_array_equal(chk.obstacles_hit(X, SQUARE, 2), [True, False])
    with pytest.raises(ValueError):
        chk.poses_free(X, SQUARE)
    with pytest.raises(ValueError):
        chk.poses_free(X, ignore=[5])
    # the object's own start pose is not an obstacle if the caller leaves it out / ignores it
    own = SweepChecker(ROOM, FP, SQUARE.at(X_WO[None]))
    assert not own.poses_free(X, SQUARE, 2)
    assert own.poses_free(X, SQUARE, 2, ignore=[0])


def test_sweep_checker_validation_and_spacing():
    with pytest.raises(ValueError, match="max_spacing"):
        SweepChecker(ROOM, max_spacing=0.03)
    with pytest.raises(ValueError):
        SweepChecker((0.0, 0.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="counter-clockwise"):
        SweepChecker(ROOM, obstacles=SQUARE.at(np.zeros(3))[None, ::-1])
    chk = SweepChecker(ROOM, max_spacing=MAX_SAMPLE_SPACING)
    coarse = straight_path([0.5, 1.0, 0.0], [3.0, 1.0, 0.0], spacing=0.05)
    with pytest.raises(ValueError, match="apart"):
        chk.path_free(coarse[None])
    assert chk.path_free(straight_path([0.5, 1.0, 0.0], [3.0, 1.0, 0.0], 0.02)[None])[0]
    # shapes: (...) batches, single pose, empty batch
    assert chk.poses_free(np.zeros((2, 3, 3)) + [1, 1, 0]).shape == (2, 3)
    assert chk.poses_free(np.zeros((0, 3))).shape == (0,)
    # mixed obstacle shapes are padded
    mixed = SweepChecker(
        ROOM,
        obstacles=[
            SQUARE.at(np.array([2, 2, 0.0])),
            ConvexPolygon.regular(6, 0.1).at(np.array([3, 3, 0.0])),
        ],
    )
    assert mixed.obstacles.shape == (2, 6, 2)
    assert not mixed.poses_free(np.array([2.9, 3.0, 0.0]))


@MEDIUM
@given(
    st.lists(st.tuples(st.floats(0.3, 3.7), st.floats(0.3, 4.9), angle), min_size=1, max_size=6),
    st.lists(st.tuples(st.floats(-0.2, 4.2), st.floats(-0.2, 5.4), angle), min_size=1, max_size=8),
    st.sampled_from([None, 0, 1, 2, 3]),
    st.sampled_from([0.0, 0.03]),
)
def test_poses_free_matches_shapely(obstacles, robots, face, margin):
    obstacles, robots = np.array(obstacles), np.array(robots)
    chk = checker(obstacles, margin=margin)
    carried = None if face is None else SQUARE
    got = chk.poses_free(robots, carried, face)
    inner = box(ROOM[0] + margin, ROOM[1] + margin, ROOM[2] - margin, ROOM[3] - margin)
    obs = shapely_polys(chk.obstacles)
    for X, g in zip(robots, got, strict=True):
        bodies = [Polygon(FP.polygon.at(X))]
        if face is not None:
            bodies.append(Polygon(SQUARE.at(carried_object_pose(X, SQUARE, face))))
        verdicts = []
        for body in bodies:
            if not body.within(inner.buffer(BAND, join_style="mitre")):
                verdicts.append(False)
            elif not body.buffer(BAND, join_style="mitre").within(inner):
                verdicts.append(None)
            for o in obs:
                verdicts.append(None if (e := oracle_overlap(body, o, margin)) is None else not e)
        if False in verdicts:
            assert not g
        elif None not in verdicts:
            assert g


@FAST
@given(pose_array(1, 6).map(lambda X: X * [0.3, 0.3, 1.0] + [2.0, 2.6, 0.0]), regular_polygons)
def test_robot_at_pushing_pose_touches_but_is_free(X_WO, poly):
    """A pushing pose of an obstacle is in contact with it: free at margin 0, not with margin."""
    X_WO = X_WO[:1]
    chk = SweepChecker(ROOM, FP, poly.at(X_WO))
    chk_margin = SweepChecker(ROOM, FP, poly.at(X_WO), margin=1e-3)
    X_WR = all_pushing_poses(X_WO, poly)[0]
    assert chk.poses_free(X_WR).all()
    assert not chk_margin.poses_free(X_WR).any()
    # carrying a copy of the object on the same face, the copy coincides with the obstacle
    assert not chk.poses_free(X_WR[0], poly, 0)
