"""Tests of the built-in Dubins motion primitive (plugins/relotamp_dubins)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from relotamp_dubins import hooks
from relotamp_dubins.primitive import WORD_NAMES, DubinsPrimitive

from relotamp.bench_primitives import benchmark_primitive, format_rows
from relotamp.geometry.segments import sample_pieces
from relotamp.interfaces.motion_primitive import MotionPrimitive, PathBatch

R = 1.43
TWO_PI = 2.0 * math.pi
DUB = DubinsPrimitive()
LSL, LSR, RSL, RSR, RLR, LRL = range(6)


def room_poses(rng: np.random.Generator, n: int, lo=(0.0, 0.0), hi=(4.0, 5.2)) -> np.ndarray:
    return np.column_stack(
        [
            rng.uniform(lo[0], hi[0], n),
            rng.uniform(lo[1], hi[1], n),
            rng.uniform(-math.pi, math.pi, n),
        ]
    )


def wrap(a):
    return (np.asarray(a) + math.pi) % TWO_PI - math.pi


def ompl_lengths(A: np.ndarray, B: np.ndarray, radius: float) -> np.ndarray:
    ob = pytest.importorskip("ompl.base")
    space = ob.DubinsStateSpace(radius)
    a = space.allocState()
    b = space.allocState()
    out = np.empty(len(A))
    for i, ((xa, ya, ta), (xb, yb, tb)) in enumerate(zip(A.tolist(), B.tolist(), strict=True)):
        a.setX(xa)
        a.setY(ya)
        a.setYaw(ta)
        b.setX(xb)
        b.setY(yb)
        b.setYaw(tb)
        out[i] = space.distance(a, b)
    return out


def left_arc_end(X, phi, r=R):
    x, y, th = X
    return np.array(
        [
            x + r * (math.sin(th + phi) - math.sin(th)),
            y - r * (math.cos(th + phi) - math.cos(th)),
            th + phi,
        ]
    )


# ----------------------------------------------------------------------------- OMPL oracle


def test_ompl_scales_by_rho():
    """OMPL reports rho * (normalised length): a half turn in place of radius rho."""
    ob = pytest.importorskip("ompl.base")
    for rho in (0.5, 1.43, 3.0):
        space = ob.DubinsStateSpace(rho)
        a, b = space.allocState(), space.allocState()
        a.setX(0.0)
        a.setY(0.0)
        a.setYaw(0.0)
        b.setX(0.0)
        b.setY(2 * rho)
        b.setYaw(math.pi)
        assert space.distance(a, b) == pytest.approx(math.pi * rho, abs=1e-12)


@pytest.mark.parametrize(
    ("radius", "lo", "hi", "n", "seed"),
    [
        (R, (0.0, 0.0), (4.0, 5.2), 12000, 0),  # the paper's room
        (0.5, (-10.0, -10.0), (10.0, 10.0), 3000, 1),  # far apart: mostly CSC
        (2.5, (0.0, 0.0), (1.0, 1.0), 3000, 2),  # close together: many CCC
    ],
)
def test_shortest_matches_ompl(radius, lo, hi, n, seed):
    rng = np.random.default_rng(seed)
    A = room_poses(rng, n, lo, hi)
    B = room_poses(rng, n, lo, hi)
    ref = ompl_lengths(A, B, radius)
    res = DUB.shortest(A, B, radius)
    np.testing.assert_allclose(res.length, ref, rtol=0.0, atol=1e-9)
    if radius == 2.5:
        assert np.isin(res.word, [RLR, LRL]).any()


def test_structured_cases_match_ompl():
    """Degenerate / tangent configurations, against OMPL too."""
    r = R
    A = np.array([0.3, -0.2, 0.7])
    cases = [
        A,  # coincident
        A + np.array([0.0, 0.0, 0.5]),  # d = 0, different heading
        A + np.array([0.0, 0.0, math.pi]),  # reverse heading in place
        A + 2.0 * np.array([math.cos(0.7), math.sin(0.7), 0.0]),  # straight ahead
        left_arc_end(A, 1.0, r),  # pure turn
        A + np.array([-2.0 * math.cos(0.7), -2.0 * math.sin(0.7), 0.0]),  # straight behind
    ]
    B = np.array(cases)
    AA = np.broadcast_to(A, B.shape)
    np.testing.assert_allclose(DUB.shortest(AA, B, r).length, ompl_lengths(AA, B, r), atol=1e-9)


# ----------------------------------------------------------------------------- shortest


def test_shortest_is_min_over_words_and_consistent():
    rng = np.random.default_rng(3)
    A, B = room_poses(rng, 4000), room_poses(rng, 4000)
    res = DUB.shortest(A, B, R)
    assert isinstance(res, PathBatch)
    assert res.length.shape == (4000,) and res.word.shape == (4000,)
    assert res.segments.shape == (4000, 3)
    assert np.issubdtype(res.word.dtype, np.integer)
    assert (res.segments >= 0).all()
    np.testing.assert_allclose(res.segments.sum(axis=1), res.length, rtol=0, atol=1e-12)
    lengths = np.stack([DUB.word_length(A, B, w, R)[0] for w in range(6)])
    assert (lengths >= res.length - 1e-12).all()
    np.testing.assert_allclose(lengths.min(axis=0), res.length, rtol=0, atol=1e-12)
    # segments of the chosen word match word_length's segments
    for w in range(6):
        sel = res.word == w
        if sel.any():
            _, seg = DUB.word_length(A[sel], B[sel], w, R)
            np.testing.assert_allclose(seg, res.segments[sel], rtol=0, atol=1e-12)
    assert set(np.unique(res.word)) == set(range(6))


def test_never_nan_over_wide_ranges():
    rng = np.random.default_rng(12)
    n = 5000
    for scale, r in ((1e-6, 1e-3), (1.0, 1e3), (1e6, 1e-3), (1e6, 1e6)):
        A = np.column_stack([rng.uniform(-scale, scale, (n, 2)), rng.uniform(-1e3, 1e3, n)])
        B = A.copy()
        B[: n // 2] = np.column_stack([rng.uniform(-scale, scale, (n // 2, 2)), rng.uniform(-1e3, 1e3, n // 2)])
        B[n // 2 :: 2, :2] += rng.normal(0.0, 1e-12 * scale, (len(B[n // 2 :: 2]), 2))
        res = DUB.shortest(A, B, r)
        assert np.isfinite(res.length).all() and np.isfinite(res.segments).all()
        assert (res.segments >= 0).all()
    with pytest.raises(ValueError, match="overflow"):
        DUB.shortest([0.0, 0.0, 0.0], [1e200, 0.0, 0.0], 1.0)


def test_word_existence():
    rng = np.random.default_rng(4)
    A, B = room_poses(rng, 3000), room_poses(rng, 3000)
    for w in (LSL, RSR):
        L, seg = DUB.word_length(A, B, w, R)
        assert np.isfinite(L).all() and np.isfinite(seg).all()
    for w in (LSR, RSL, RLR, LRL):
        L, seg = DUB.word_length(A, B, w, R)
        missing = ~np.isfinite(L)
        assert missing.any() and not missing.all()
        assert np.isinf(seg[missing]).all()
        assert np.isfinite(seg[~missing]).all()


def test_single_pose_broadcasting():
    rng = np.random.default_rng(5)
    A, B = room_poses(rng, 50), room_poses(rng, 50)
    full = DUB.shortest(A, B, R)
    one = DUB.shortest(A[7], B[7], R)
    assert one.length.shape == (1,) and one.segments.shape == (1, 3)
    assert one.length[0] == pytest.approx(full.length[7], abs=1e-12)
    fan = DUB.shortest(A[7], B, R)
    np.testing.assert_allclose(fan.length, DUB.shortest(np.repeat(A[7:8], 50, axis=0), B, R).length, atol=1e-12)
    fan_in = DUB.shortest(A, B[3], R)
    assert fan_in.length.shape == (50,)
    L, seg = DUB.word_length(list(A[2]), B[2], "LSL", R)
    assert L.shape == (1,) and seg.shape == (1, 3)


def test_empty_batch():
    res = DUB.shortest(np.empty((0, 3)), np.empty((0, 3)), R)
    assert res.length.shape == (0,) and res.segments.shape == (0, 3)
    out = DUB.sample_batch(np.empty((0, 3)), res.word, res.segments, R, 0.1)
    assert out.shape[0] == 0 and out.shape[2] == 3


def test_word_names():
    assert DubinsPrimitive.word_names == ("LSL", "LSR", "RSL", "RSR", "RLR", "LRL")
    assert DubinsPrimitive.word_names == WORD_NAMES
    assert isinstance(DUB, MotionPrimitive)


# ----------------------------------------------------------------------------- special cases


def test_coincident_poses():
    X = np.array([[1.0, 2.0, 0.3], [0.0, 0.0, -math.pi], [3.9, 5.1, 100.0]])
    res = DUB.shortest(X, X, R)
    np.testing.assert_array_equal(res.length, 0.0)
    np.testing.assert_array_equal(res.segments, 0.0)
    S = DUB.sample_batch(X, res.word, res.segments, R, 0.05)
    assert S.shape == (3, 2, 3)
    np.testing.assert_allclose(S, np.repeat(X[:, None, :], 2, axis=1), atol=1e-12)
    # within rounding of coincidence: tiny, finite, not a spurious full loop
    Y = X + 1e-14
    res = DUB.shortest(X, Y, R)
    assert np.isfinite(res.length).all() and (res.length < 1e-9).all()


def test_same_position_different_heading():
    A = np.array([[0.0, 0.0, 0.0]] * 4)
    B = A.copy()
    B[:, 2] = [0.5, -0.5, math.pi, -3.0]
    res = DUB.shortest(A, B, R)
    assert np.isfinite(res.length).all() and (res.length > 0).all()
    # turning in place by pi: RLR (tie with LRL broken towards the lower code), 7 pi / 3 r
    assert res.length[2] == pytest.approx(7 * math.pi / 3 * R, abs=1e-12)
    assert res.word[2] == RLR
    np.testing.assert_allclose(res.segments[2], [math.pi / 3 * R, 5 * math.pi / 3 * R, math.pi / 3 * R])
    # mirror symmetry: +-0.5 rad give the same length
    assert res.length[0] == pytest.approx(res.length[1], abs=1e-12)


@pytest.mark.parametrize("theta", [0.0, 0.7, math.pi / 2, -2.9, math.pi, 12.3])
def test_straight_ahead(theta):
    A = np.array([1.1, -0.4, theta])
    for dist in (1e-3, 0.5, 3.0, 40.0):
        B = A + np.array([dist * math.cos(theta), dist * math.sin(theta), 0.0])
        res = DUB.shortest(A, B, R)
        assert res.length[0] == pytest.approx(dist, abs=1e-12)
        assert res.word[0] in (LSL, LSR, RSL, RSR)  # all CSC words degenerate to S
        np.testing.assert_allclose(res.segments[0], [0.0, dist, 0.0], atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 1.0, -2.5])
def test_pure_turn(theta):
    A = np.array([0.5, 0.5, theta])
    for phi in (1e-4, 0.3, 1.5, math.pi - 1e-3):
        for side in (1, -1):
            if side == 1:
                B = left_arc_end(A, phi)
            else:  # mirror: right turn
                x, y, th = A
                B = np.array(
                    [
                        x + R * (math.sin(th) - math.sin(th - phi)),
                        y + R * (math.cos(th - phi) - math.cos(th)),
                        th - phi,
                    ]
                )
            res = DUB.shortest(A, B, R)
            assert res.length[0] == pytest.approx(R * phi, abs=1e-9)
    # beyond a half turn the arc is still an admissible path: never longer than it
    for phi in np.linspace(0.1, TWO_PI - 0.1, 25):
        assert DUB.shortest(A, left_arc_end(A, phi), R).length[0] <= R * phi + 1e-9


def test_lsr_tangency_s_curve():
    """Two touching circles: LSR / RSL with an empty straight (an exact S-curve)."""
    A = np.array([0.0, 0.0, 0.0])
    B = np.array([2 * R, 2 * R, 0.0])
    L, seg = DUB.word_length(A, B, LSR, R)
    assert L[0] == pytest.approx(math.pi * R, abs=1e-12)
    np.testing.assert_allclose(seg[0], [math.pi / 2 * R, 0.0, math.pi / 2 * R], atol=1e-12)
    res = DUB.shortest(A, B, R)
    assert res.length[0] == pytest.approx(math.pi * R, abs=1e-12)
    Bm = np.array([2 * R, -2 * R, 0.0])  # mirror image: RSL
    L, seg = DUB.word_length(A, Bm, RSL, R)
    assert L[0] == pytest.approx(math.pi * R, abs=1e-12)
    # gradient is finite at the tangency
    _, dA, dB = DUB.word_length_gradient(A, B, LSR, R)
    assert np.isfinite(dA).all() and np.isfinite(dB).all()
    # circles overlapping slightly -> the word disappears; apart -> a short straight
    assert np.isinf(DUB.word_length(A, B - [1e-4, 0.0, 0.0], LSR, R)[0][0])
    L, seg = DUB.word_length(A, B + [1e-4, 0.0, 0.0], LSR, R)
    assert 0.0 < seg[0, 1] < 0.03 and L[0] == pytest.approx(math.pi * R, abs=1e-3)
    # rotated / translated copies of the tangency stay exact
    rng = np.random.default_rng(6)
    for _ in range(20):
        th, tx, ty = rng.uniform(-math.pi, math.pi), *rng.uniform(-3, 3, 2)
        c, s = math.cos(th), math.sin(th)
        A2 = np.array([tx, ty, th])
        B2 = np.array([tx + c * B[0] - s * B[1], ty + s * B[0] + c * B[1], th])
        assert DUB.word_length(A2, B2, LSR, R)[0][0] == pytest.approx(math.pi * R, abs=1e-9)


def test_ccc_tangency():
    """|V| = 4 r: RLR / LRL exist with a half-turn middle arc; beyond, they do not."""
    A = np.array([0.0, 0.0, 0.0])
    B = np.array([4 * R, 0.0, 0.0])
    for w in (RLR, LRL):
        L, seg = DUB.word_length(A, B, w, R)
        assert L[0] == pytest.approx(2 * math.pi * R, abs=1e-9)
        np.testing.assert_allclose(seg[0], [math.pi / 2 * R, math.pi * R, math.pi / 2 * R], atol=1e-6)
        assert np.isinf(DUB.word_length(A, B + [1e-6, 0, 0], w, R)[0][0])
        assert np.isfinite(DUB.word_length(A, B - [1e-6, 0, 0], w, R)[0][0])
    assert DUB.shortest(A, B, R).length[0] == pytest.approx(4 * R, abs=1e-12)


def test_radius_scaling():
    rng = np.random.default_rng(7)
    A, B = room_poses(rng, 2000), room_poses(rng, 2000)
    base = DUB.shortest(A, B, 1.0)
    for k in (0.3, 1.43, 7.0):
        scale = np.array([k, k, 1.0])
        res = DUB.shortest(A * scale, B * scale, k)
        np.testing.assert_allclose(res.length, k * base.length, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(res.word, base.word)


# ----------------------------------------------------------------------------- sampling


def test_sampling_end_start_and_spacing():
    rng = np.random.default_rng(8)
    A, B = room_poses(rng, 3000), room_poses(rng, 3000)
    res = DUB.shortest(A, B, R)
    for spacing in (0.02, 0.3, 100.0):
        S = DUB.sample_batch(A, res.word, res.segments, R, spacing)
        n_st = S.shape[1]
        assert S.shape == (3000, n_st, 3) and n_st >= 2
        assert n_st == max(2, math.ceil(res.length.max() / spacing) + 1)
        np.testing.assert_array_equal(S[:, 0], A)
        np.testing.assert_allclose(S[:, -1, :2], B[:, :2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(wrap(S[:, -1, 2] - B[:, 2]), 0.0, atol=1e-9)
        step = res.length / (n_st - 1)
        assert (step <= spacing * (1 + 1e-12)).all()
        # consecutive samples: chord <= arc step <= spacing, heading change <= step / r
        gaps = np.linalg.norm(np.diff(S[:, :, :2], axis=1), axis=2)
        assert (gaps <= step[:, None] + 1e-12).all()
        assert (np.abs(np.diff(S[:, :, 2], axis=1)) <= step[:, None] / R + 1e-12).all()


def test_sampling_matches_pieces():
    rng = np.random.default_rng(9)
    A, B = room_poses(rng, 60), room_poses(rng, 60)
    res = DUB.shortest(A, B, R)
    S = DUB.sample_batch(A, res.word, res.segments, R, 0.05)
    for i in range(60):
        pieces = DUB.pieces(int(res.word[i]), res.segments[i], R)
        assert len(pieces) == 3 and all(p.gear == 1 for p in pieces)
        poses, _ = sample_pieces(A[i], pieces, 0.05)
        np.testing.assert_allclose(poses[-1, :2], S[i, -1, :2], atol=1e-9)
        np.testing.assert_allclose(poses[-1, :2], B[i, :2], atol=1e-9)
        np.testing.assert_allclose(wrap(poses[-1, 2] - B[i, 2]), 0.0, atol=1e-9)


def test_pieces_curvatures():
    seg = np.array([0.1, 0.2, 0.3])
    expect = {
        "LSL": (1, 0, 1),
        "LSR": (1, 0, -1),
        "RSL": (-1, 0, 1),
        "RSR": (-1, 0, -1),
        "RLR": (-1, 1, -1),
        "LRL": (1, -1, 1),
    }
    for code, name in enumerate(WORD_NAMES):
        pieces = DUB.pieces(code, seg, 2.0)
        assert [p.curvature for p in pieces] == [k / 2.0 for k in expect[name]]
        assert [p.length for p in pieces] == [0.1, 0.2, 0.3]
        assert all(p.gear == 1 for p in pieces)


# ----------------------------------------------------------------------------- gradient


@pytest.mark.parametrize("word", range(6))
def test_gradient_matches_finite_differences(word):
    rng = np.random.default_rng(10 + word)
    n = 3000
    A, B = room_poses(rng, n), room_poses(rng, n)
    L, dA, dB = DUB.word_length_gradient(A, B, word, R)
    L0, seg = DUB.word_length(A, B, word, R)
    np.testing.assert_array_equal(L, L0)
    exists = np.isfinite(L)
    assert np.isnan(dA[~exists]).all() and np.isnan(dB[~exists]).all()
    ok = exists.copy()
    ang = seg[:, [0, 2]] / R
    margin = 1e-3
    ok[exists] &= ((ang[exists] > margin) & (ang[exists] < TWO_PI - margin)).all(axis=1)
    if word in (LSR, RSL):
        ok[exists] &= seg[exists, 1] > 1e-3  # away from the existence boundary
    if word in (RLR, LRL):
        ok[exists] &= seg[exists, 1] / R > math.pi + 0.05  # away from |V| = 4 r
    assert ok.sum() > 500
    h = 1e-6
    grad = np.concatenate([dA, dB], axis=1)[ok]
    for j in range(6):
        Ap, Am, Bp, Bm = A[ok].copy(), A[ok].copy(), B[ok].copy(), B[ok].copy()
        if j < 3:
            Ap[:, j] += h
            Am[:, j] -= h
        else:
            Bp[:, j - 3] += h
            Bm[:, j - 3] -= h
        fd = (DUB.word_length(Ap, Bp, word, R)[0] - DUB.word_length(Am, Bm, word, R)[0]) / (2 * h)
        np.testing.assert_allclose(grad[:, j], fd, rtol=1e-5, atol=1e-5)


def test_gradient_translation_invariance():
    rng = np.random.default_rng(11)
    A, B = room_poses(rng, 500), room_poses(rng, 500)
    for w in range(6):
        _, dA, dB = DUB.word_length_gradient(A, B, w, R)
        ok = np.isfinite(dA).all(axis=1)
        np.testing.assert_allclose(dA[ok, :2], -dB[ok, :2], atol=1e-12)


# ----------------------------------------------------------------------------- properties

coord = st.floats(-20.0, 20.0, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
pose = st.tuples(coord, coord, angle)
radius = st.floats(0.05, 5.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(a=pose, b=pose, r=radius)
def test_property_bounds(a, b, r):
    A, B = np.array(a), np.array(b)
    res = DUB.shortest(A, B, r)
    length = res.length[0]
    assert np.isfinite(length)
    assert length - math.hypot(B[0] - A[0], B[1] - A[1]) >= -1e-9
    # the heading must change by at least the wrapped difference, one radius per radian
    assert length - r * abs(float(wrap(B[2] - A[2]))) >= -1e-9
    for w in range(6):
        assert DUB.word_length(A, B, w, r)[0][0] - length >= -1e-9
    # a CSC path always exists, so the shortest is at most LSL (and at most RSR); 1e-9 as
    # above: for a heading change of -1e-12 rad LSL rounds to no turn, RSR turns by 1e-12
    assert length - 1e-9 <= min(DUB.word_length(A, B, w, r)[0][0] for w in (LSL, RSR))


@settings(max_examples=200, deadline=None)
@given(a=pose, b=pose, r=radius, rot=st.floats(-math.pi, math.pi), t=st.tuples(coord, coord))
def test_property_symmetries(a, b, r, rot, t):
    A, B = np.array(a), np.array(b)
    L = DUB.shortest(A, B, r).length[0]
    # rigid motion of both poses
    c, s = math.cos(rot), math.sin(rot)

    def move(X):
        return np.array([t[0] + c * X[0] - s * X[1], t[1] + s * X[0] + c * X[1], X[2] + rot])

    assert DUB.shortest(move(A), move(B), r).length[0] == pytest.approx(L, abs=1e-7)
    # mirror in the x axis (swaps L and R)
    mirror = np.array([1.0, -1.0, -1.0])
    assert DUB.shortest(A * mirror, B * mirror, r).length[0] == pytest.approx(L, abs=1e-7)
    # time reversal: driving the path backwards is a forward path between flipped poses
    flip = np.array([0.0, 0.0, math.pi])
    assert DUB.shortest(B + flip, A + flip, r).length[0] == pytest.approx(L, abs=1e-7)


@settings(max_examples=200, deadline=None)
@given(a=pose, b=pose, r=radius)
def test_property_sampled_end_is_target(a, b, r):
    A, B = np.array(a), np.array(b)
    res = DUB.shortest(A, B, r)
    S = DUB.sample_batch(A, res.word, res.segments, r, 0.25)
    np.testing.assert_array_equal(S[0, 0], A)
    np.testing.assert_allclose(S[0, -1, :2], B[:2], atol=1e-8)
    assert abs(float(wrap(S[0, -1, 2] - B[2]))) < 1e-8


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize("bad_r", [0.0, -1.0, float("nan"), float("inf"), "x", None])
def test_bad_radius(bad_r):
    A = np.zeros((2, 3))
    with pytest.raises(ValueError):
        DUB.shortest(A, A, bad_r)
    with pytest.raises(ValueError):
        DUB.word_length(A, A, 0, bad_r)
    with pytest.raises(ValueError):
        DUB.word_length_gradient(A, A, 0, bad_r)
    with pytest.raises(ValueError):
        DUB.pieces(0, [0, 0, 0], bad_r)
    with pytest.raises(ValueError):
        DUB.sample_batch(A, np.zeros(2, int), np.zeros((2, 3)), bad_r, 0.1)


@pytest.mark.parametrize(
    ("A", "B"),
    [
        (np.zeros((4, 2)), np.zeros((4, 2))),
        (np.zeros((4, 3, 1)), np.zeros((4, 3))),
        (np.zeros((4, 3)), np.zeros((5, 3))),
        (np.zeros(4), np.zeros(4)),
        (np.array([[0.0, np.nan, 0.0]]), np.zeros((1, 3))),
        (np.zeros((1, 3)), np.array([[np.inf, 0.0, 0.0]])),
        (np.array([["a", "b", "c"]]), np.zeros((1, 3))),
    ],
)
def test_bad_poses(A, B):
    with pytest.raises(ValueError):
        DUB.shortest(A, B, R)
    with pytest.raises(ValueError):
        DUB.word_length(A, B, LSL, R)
    with pytest.raises(ValueError):
        DUB.word_length_gradient(A, B, LSL, R)


def test_bad_words_and_sampling_args():
    A = np.zeros((2, 3))
    for bad in (-1, 6, 2.5, "XYZ", None):
        with pytest.raises(ValueError):
            DUB.word_length(A, A, bad, R)
        with pytest.raises(ValueError):
            DUB.pieces(bad, [0.0, 0.0, 0.0], R)
    seg = np.ones((2, 3))
    w = np.zeros(2, dtype=int)
    for bad_spacing in (0.0, -0.1, float("nan")):
        with pytest.raises(ValueError):
            DUB.sample_batch(A, w, seg, R, bad_spacing)
    with pytest.raises(ValueError):
        DUB.sample_batch(A, np.array([0, 6]), seg, R, 0.1)
    with pytest.raises(ValueError):
        DUB.sample_batch(A, np.zeros(3, dtype=int), seg, R, 0.1)
    with pytest.raises(ValueError):
        DUB.sample_batch(A, np.zeros(2), seg, R, 0.1)  # float word codes
    with pytest.raises(ValueError):
        DUB.sample_batch(A, w, np.ones((2, 2)), R, 0.1)
    with pytest.raises(ValueError):
        DUB.sample_batch(A, w, np.array([[1.0, np.inf, 0.0], [1.0, 1.0, 1.0]]), R, 0.1)
    with pytest.raises(ValueError):
        DUB.sample_batch(A, w, -seg, R, 0.1)
    with pytest.raises(ValueError):
        DUB.pieces(0, [1.0, 2.0], R)
    with pytest.raises(ValueError):
        DUB.pieces(0, [1.0, -2.0, 0.0], R)


def test_word_by_name():
    A, B = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, 0.5])
    for code, name in enumerate(WORD_NAMES):
        a = DUB.word_length(A, B, name, R)[0]
        b = DUB.word_length(A, B, code, R)[0]
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(DUB.word_length(A, B, np.int64(code), R)[0], b)


# ----------------------------------------------------------------------------- plugin, bench


def test_hook_registers_dubins():
    calls = []

    class FakeRegistry:
        def add(self, name, factory, description=""):
            calls.append((name, factory, description))

    hooks.relotamp_register_motion_primitives(FakeRegistry())
    assert len(calls) == 1
    name, factory, description = calls[0]
    assert name == "dubins" and description
    assert isinstance(factory(), DubinsPrimitive)


def test_benchmark_rows():
    rows = benchmark_primitive(DUB, sizes=(200, 1000), ompl_pairs=100)
    ours = [r for r in rows if r["implementation"].startswith("DubinsPrimitive")]
    assert [r["pairs"] for r in ours] == [200, 1000]
    assert all(r["us_per_pair"] > 0 for r in rows)
    try:
        import ompl  # noqa: F401

        has_ompl = True
    except ImportError:
        has_ompl = False
    if has_ompl:
        assert len(rows) == 3 and rows[-1]["implementation"].startswith("ompl")
        assert all(r["ratio_vs_ompl"] > 0 for r in ours)
    text = format_rows(rows)
    assert "us/pair" in text and len(text.splitlines()) == len(rows) + 2
    assert len(benchmark_primitive(DUB, sizes=(100,), ompl_pairs=0)) == 1
