"""Reeds-Shepp paths of the Hybrid A* plugin against OMPL and against re-integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from relotamp_hybrid_astar.reeds_shepp import (
    reeds_shepp_distance,
    reeds_shepp_length,
    reeds_shepp_path,
    reeds_shepp_words,
)

from relotamp.geometry.segments import integrate_pieces, sample_pieces

RHO = 1.09


def _random_pairs(n: int, seed: int, span: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """Pose pairs: a third far apart, a third close (< ~0.5 m), a third on special lines."""
    rng = np.random.default_rng(seed)
    a = np.column_stack([rng.uniform(-span, span, n), rng.uniform(-span, span, n), rng.uniform(-4, 4, n)])
    b = np.column_stack([rng.uniform(-span, span, n), rng.uniform(-span, span, n), rng.uniform(-4, 4, n)])
    k = n // 3
    b[k : 2 * k, :2] = a[k : 2 * k, :2] + rng.normal(0.0, 0.25, (k, 2))
    # Special relative poses: same heading, opposite heading, pure rotation, pure shift.
    special = rng.integers(0, 4, n - 2 * k)
    sl = slice(2 * k, n)
    b[sl, 2] = np.where(special == 0, a[sl, 2], b[sl, 2])
    b[sl, 2] = np.where(special == 1, a[sl, 2] + math.pi, b[sl, 2])
    b[sl, :2] = np.where((special == 2)[:, None], a[sl, :2], b[sl, :2])
    b[sl, 2] = np.where(special == 3, a[sl, 2], b[sl, 2])
    b[sl, 1] = np.where(special == 3, a[sl, 1], b[sl, 1])
    return a, b


def _ompl_distances(a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
    ob = pytest.importorskip("ompl.base")
    space = ob.ReedsSheppStateSpace(radius)
    s1, s2 = space.allocState(), space.allocState()
    out = np.empty(len(a))
    for i, (p, q) in enumerate(zip(a, b, strict=True)):
        s1.setX(p[0])
        s1.setY(p[1])
        s1.setYaw(p[2])
        s2.setX(q[0])
        s2.setY(q[1])
        s2.setYaw(q[2])
        out[i] = space.distance(s1, s2)  # rho x normalised length = metres
    return out


def _end_pose(start: np.ndarray, pieces) -> np.ndarray:
    pose = np.asarray(start, dtype=float)
    for p in pieces:
        pose = integrate_pieces(pose, np.array(p.curvature), np.array(p.gear * p.length))
    return pose


def _pose_error(p: np.ndarray, q: np.ndarray) -> float:
    dth = (p[2] - q[2] + math.pi) % (2 * math.pi) - math.pi
    return max(abs(p[0] - q[0]), abs(p[1] - q[1]), abs(dth))


@pytest.mark.parametrize(("radius", "n", "seed"), [(RHO, 2400, 1), (0.37, 600, 2)])
def test_lengths_match_ompl(radius, n, seed):
    a, b = _random_pairs(n, seed)
    ref = _ompl_distances(a, b, radius)
    batched = reeds_shepp_length(a, b, radius)
    assert batched.shape == (n,)
    np.testing.assert_allclose(batched, ref, rtol=0, atol=1e-6)
    scalar = np.array([reeds_shepp_distance(p, q, radius) for p, q in zip(a, b, strict=True)])
    np.testing.assert_allclose(scalar, ref, rtol=0, atol=1e-6)


def test_ompl_distance_is_in_metres():
    """The oracle's unit: distance = rho x normalised length (a straight 1 m is 1 m)."""
    ref = _ompl_distances(np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]), RHO)
    assert ref[0] == pytest.approx(1.0, abs=1e-12)
    # A half circle at rho: pi * rho.
    ref = _ompl_distances(np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 2 * RHO, math.pi]]), RHO)
    assert ref[0] == pytest.approx(math.pi * RHO, abs=1e-9)


def test_pieces_reach_the_goal():
    a, b = _random_pairs(2100, 3)
    lengths = reeds_shepp_length(a, b, RHO)
    allowed = {1.0 / RHO, 0.0, -1.0 / RHO}
    for p, q, length in zip(a, b, lengths, strict=True):
        path = reeds_shepp_path(p, q, RHO)
        assert _pose_error(_end_pose(p, path.pieces), q) < 1e-6
        assert path.length == pytest.approx(length, abs=1e-9)
        assert sum(pc.length for pc in path.pieces) == pytest.approx(path.length, abs=1e-9)
        for pc in path.pieces:
            assert pc.curvature in allowed
            assert pc.gear in (1, -1)
            assert pc.length > 0
        for p1, p2 in zip(path.pieces, path.pieces[1:], strict=False):
            assert (p1.curvature, p1.gear) != (p2.curvature, p2.gear)
        assert 1 <= len(path.pieces) <= 5 or path.length == 0


def test_sample_pieces_of_a_path_ends_at_goal():
    start, goal = np.array([0.3, -0.2, 0.4]), np.array([0.35, 0.1, 0.4])  # a lateral shift
    path = reeds_shepp_path(start, goal, RHO)
    poses, s = sample_pieces(start, list(path.pieces), 0.01)
    assert _pose_error(poses[-1], goal) < 1e-6
    assert s[-1] == pytest.approx(path.length)
    assert any(pc.gear < 0 for pc in path.pieces)


def test_simple_cases():
    z = np.zeros(3)
    assert reeds_shepp_distance(z, z, RHO) == 0.0
    assert reeds_shepp_path(z, z, RHO).pieces == ()
    fwd = reeds_shepp_path(z, np.array([1.5, 0.0, 0.0]), RHO)
    assert fwd.length == pytest.approx(1.5)
    assert [(p.curvature, p.gear) for p in fwd.pieces] == [(0.0, 1)]
    back = reeds_shepp_path(z, np.array([-0.7, 0.0, 0.0]), RHO)
    assert back.length == pytest.approx(0.7)
    assert [(p.curvature, p.gear) for p in back.pieces] == [(0.0, -1)]
    assert back.word == "S-"
    # Heading wraps: theta and theta + 2 pi are the same pose.
    assert reeds_shepp_distance(z, np.array([0.0, 0.0, 2 * math.pi]), RHO) == pytest.approx(0.0)


def test_batched_shapes_and_broadcasting():
    a, b = _random_pairs(10, 4)
    one = reeds_shepp_length(a[0], b, RHO)
    assert one.shape == (10,)
    assert reeds_shepp_length(a[0], b[0], RHO).shape == (1,)
    np.testing.assert_allclose(one, [reeds_shepp_distance(a[0], q, RHO) for q in b], rtol=0, atol=1e-12)


def test_cutoff_stops_early_but_never_below_the_shortest():
    a, b = _random_pairs(400, 5)
    exact = reeds_shepp_length(a, b, RHO)
    for p, q, d in zip(a, b, exact, strict=True):
        for cutoff in (0.5 * d, d + 0.3, 3.0 * d):
            got = reeds_shepp_distance(p, q, RHO, cutoff=cutoff)
            if d > cutoff:
                assert got == pytest.approx(d, abs=1e-9)
            else:
                assert d - 1e-9 <= got <= cutoff + 1e-9


def test_word_table():
    words = reeds_shepp_words()
    assert len(words) == 44  # the formula evaluations that cover Reeds & Shepp's 48 words
    assert {len(w) for w in words} == {3, 4, 5}


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan")])
def test_bad_radius(bad):
    with pytest.raises(ValueError):
        reeds_shepp_length(np.zeros(3), np.ones(3), bad)
    with pytest.raises(ValueError):
        reeds_shepp_path(np.zeros(3), np.ones(3), bad)
    with pytest.raises(ValueError):
        reeds_shepp_distance(np.zeros(3), np.ones(3), bad)


coord = st.floats(-4.0, 4.0, allow_nan=False)
angle = st.floats(-7.0, 7.0, allow_nan=False)
pose = st.tuples(coord, coord, angle).map(np.array)


@settings(max_examples=150, deadline=None)
@given(pose, pose, st.tuples(coord, coord, angle))
def test_symmetry_and_rigid_invariance(p, q, motion):
    d = reeds_shepp_distance(p, q, RHO)
    # Reversing time turns a path from p to q into one from q to p of the same length.
    assert reeds_shepp_distance(q, p, RHO) == pytest.approx(d, abs=1e-6)
    assert d >= math.hypot(q[0] - p[0], q[1] - p[1]) - 1e-9
    tx, ty, rot = motion
    c, s = math.cos(rot), math.sin(rot)

    def move(x):
        return np.array([tx + c * x[0] - s * x[1], ty + s * x[0] + c * x[1], x[2] + rot])

    assert reeds_shepp_distance(move(p), move(q), RHO) == pytest.approx(d, abs=1e-6)
