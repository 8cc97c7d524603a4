"""The built-in Hybrid A* transit planner (plugin relotamp_hybrid_astar)."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from relotamp_hybrid_astar import hooks
from relotamp_hybrid_astar.hybrid_astar import HybridAStar, merge_pieces

from relotamp.geometry.segments import integrate_pieces, sample_pieces
from relotamp.interfaces.transit_planner import TransitPlanner, TransitQuery, TransitResult

# Robot of DESIGN.md section 3: rear-axle frame, footprint x in [-LB, LF], width W.
LB, LF, W = 0.12, 0.375, 0.285
HALF = 0.075  # obstacles: 0.15 m squares
RHO = 1.09
ROOM = (0.0, 0.0, 4.0, 5.2)
FOOT = np.array([[-LB, -W / 2], [LF, -W / 2], [LF, W / 2], [-LB, W / 2]])


# ------------------------------------------------------------------ test geometry
def square_polygons(squares) -> np.ndarray:
    """(M, 4, 2) corners of 0.15 m squares given as (x, y, yaw) rows."""
    sq = np.asarray(squares, dtype=float).reshape(-1, 3)
    loc = np.array([[-HALF, -HALF], [HALF, -HALF], [HALF, HALF], [-HALF, HALF]])
    c, s = np.cos(sq[:, 2])[:, None], np.sin(sq[:, 2])[:, None]
    x = sq[:, 0, None] + c * loc[:, 0] - s * loc[:, 1]
    y = sq[:, 1, None] + s * loc[:, 0] + c * loc[:, 1]
    return np.stack([x, y], axis=-1)


def make_collision_free(squares, bounds=ROOM):
    """Exact footprint check by separating axes: rectangle robot vs squares, in the room."""
    xmin, ymin, xmax, ymax = bounds
    sq = np.asarray(squares, dtype=float).reshape(-1, 3)
    ox, oy = sq[:, 0], sq[:, 1]
    oc, os_ = np.cos(sq[:, 2]), np.sin(sq[:, 2])
    hx, hy, off = (LF + LB) / 2, W / 2, (LF - LB) / 2  # robot box half extents, centre offset

    def collision_free(poses):
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        px, py = poses[:, 0], poses[:, 1]
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        cx = px[:, None] + c[:, None] * FOOT[:, 0] - s[:, None] * FOOT[:, 1]
        cy = py[:, None] + s[:, None] * FOOT[:, 0] + c[:, None] * FOOT[:, 1]
        ok = (cx.min(1) >= xmin) & (cx.max(1) <= xmax) & (cy.min(1) >= ymin) & (cy.max(1) <= ymax)
        if len(sq) == 0:
            return ok
        dx = ox[None, :] - (px + c * off)[:, None]
        dy = oy[None, :] - (py + s * off)[:, None]
        ua = np.abs(c[:, None] * oc + s[:, None] * os_)  # |u.a| = |v.b|
        ub = np.abs(-c[:, None] * os_ + s[:, None] * oc)  # |u.b| = |v.a|
        sep = np.abs(dx * c[:, None] + dy * s[:, None]) > hx + HALF * (ua + ub)
        sep |= np.abs(-dx * s[:, None] + dy * c[:, None]) > hy + HALF * (ua + ub)
        sep |= np.abs(dx * oc + dy * os_) > HALF + hx * ua + hy * ub
        sep |= np.abs(-dx * os_ + dy * oc) > HALF + hx * ub + hy * ua
        return ok & sep.all(axis=1)

    return collision_free


def make_query(start, goal, squares=(), **kw) -> TransitQuery:
    polys = square_polygons(squares) if len(squares) else np.zeros((0, 4, 2))
    fields = dict(
        start=np.asarray(start, dtype=float),
        goal=np.asarray(goal, dtype=float),
        radius=RHO,
        bounds=ROOM,
        resolution=0.1,
        collision_free=make_collision_free(squares),
        obstacle_polygons=polys,
    )
    fields.update(kw)
    return TransitQuery(**fields)


def pose_error(p, q) -> float:
    dth = (p[2] - q[2] + math.pi) % (2 * math.pi) - math.pi
    return max(abs(p[0] - q[0]), abs(p[1] - q[1]), abs(dth))


def assert_valid_path(query: TransitQuery, result: TransitResult, planner_curvatures=None):
    """The transit contract: exact end, collision-free at <= 1 cm, curvature bound, merged."""
    assert result.success, result.reason
    pieces = list(result.pieces)
    pose = np.asarray(query.start, dtype=float)
    for p in pieces:
        assert p.gear in (1, -1)
        assert p.length > 0
        assert abs(p.curvature) <= 1.0 / query.radius + 1e-12
        if planner_curvatures is not None:
            assert any(abs(p.curvature - k) < 1e-12 for k in planner_curvatures)
        pose = integrate_pieces(pose, np.array(p.curvature), np.array(p.gear * p.length))
    assert pose_error(pose, query.goal) < 1e-6
    for a, b in zip(pieces, pieces[1:], strict=False):
        assert (a.curvature, a.gear) != (b.curvature, b.gear), "pieces not merged"
    assert result.length == pytest.approx(sum(p.length for p in pieces))
    poses, _ = sample_pieces(query.start, pieces, 0.005)
    assert query.collision_free(poses).all()
    return poses


# A wall of touching squares across 70 % of the room at y = 2.6; the way round is x > 2.85.
WALL = [(HALF + 2 * HALF * i, 2.6, 0.0) for i in range(19)]
# A closed ring of touching squares around a free box of ~0.9 x 0.75 m.
RING = (
    [(2.0 + 0.15 * i, 3.0, 0.0) for i in range(8)]
    + [(2.0 + 0.15 * i, 3.9, 0.0) for i in range(8)]
    + [(2.0, 3.0 + 0.15 * j, 0.0) for j in range(1, 6)]
    + [(3.05, 3.0 + 0.15 * j, 0.0) for j in range(1, 6)]
)
# A parking slot against the bottom wall between two squares, 0.2 m free at either end.
SLOT = [(2.0 + LF + 0.2 + HALF, 0.3, 0.0), (2.0 - LB - 0.2 - HALF, 0.3, 0.0)]


def test_test_geometry_matches_shapely():
    """The separating-axis check above agrees with shapely on random poses."""
    shapely = pytest.importorskip("shapely.geometry")
    rng = np.random.default_rng(7)
    squares = np.column_stack([rng.uniform(0, 4, 10), rng.uniform(0, 5.2, 10), rng.uniform(-3, 3, 10)])
    cf = make_collision_free(squares)
    poses = np.column_stack([rng.uniform(0, 4, 600), rng.uniform(0, 5.2, 600), rng.uniform(-3, 3, 600)])
    got = cf(poses)
    room = shapely.box(*ROOM)
    obstacles = [shapely.Polygon(p) for p in square_polygons(squares)]
    for p, g in zip(poses, got, strict=True):
        c, s = math.cos(p[2]), math.sin(p[2])
        fp = shapely.Polygon([(p[0] + c * a - s * b, p[1] + s * a + c * b) for a, b in FOOT])
        expected = room.covers(fp) and not any(fp.intersects(o) for o in obstacles)
        assert g == expected
    assert 0.2 < got.mean() < 0.9


# ------------------------------------------------------------------ successes
def test_is_a_transit_planner():
    assert isinstance(HybridAStar(), TransitPlanner)


@pytest.mark.parametrize(
    ("start", "goal"),
    [
        ((0.5, 0.4, 0.0), (3.2, 4.5, math.pi / 2)),
        ((2.0, 2.6, 0.0), (2.0, 2.6, math.pi)),  # turn on the spot
        ((3.3, 4.6, -2.0), (0.6, 0.6, 3.0)),
        ((1.0, 1.0, 0.3), (1.2, 1.0, 0.3)),
    ],
)
def test_empty_room(start, goal):
    q = make_query(start, goal)
    r = HybridAStar().plan(q)
    assert_valid_path(q, r)
    assert r.wall_time < 5.0


def test_wall_forces_a_detour():
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), WALL)
    r = HybridAStar().plan(q)
    poses = assert_valid_path(q, r)
    crossing = poses[np.argmin(np.abs(poses[:, 1] - 2.6))]
    assert crossing[0] > 2.85  # went round the end of the wall
    assert r.expansions > 0
    assert r.length > 6.0


def test_parallel_park_needs_reverse():
    q = make_query((2.0, 0.75, 0.0), (2.0, 0.3, 0.0), SLOT)
    r = HybridAStar().plan(q)
    assert_valid_path(q, r)
    assert any(p.gear < 0 for p in r.pieces)
    # The direct shot is blocked: the search had to manoeuvre.
    assert r.expansions > 0


def test_dead_end_corridor_backs_out():
    # Corridor along x at y = 2, too narrow to turn in, closed at x = 2.55.
    side = [(x, 2.0 + s * 0.27, 0.0) for x in np.arange(1.0, 2.6, 0.15) for s in (-1, 1)]
    end = [(2.55, 2.0, 0.0)]
    q = make_query((2.0, 2.0, 0.0), (0.5, 3.5, math.pi / 2), side + end)
    r = HybridAStar().plan(q)
    assert_valid_path(q, r)
    assert r.pieces[0].gear == -1


@pytest.mark.parametrize("goal", [(1.5, 1.0, math.pi), (1.0, 1.5, -math.pi / 2), (0.5, 1.0, 0.0)])
def test_tight_start_in_front_of_an_object(goal):
    """2 m wide room, a square 0.25 m ahead of the bumper and 0.18 m of room behind: every
    full-length primitive collides, so the search must cut primitives short to get out."""
    obj = [(1.0, 1.0, 0.0)]
    room = (0.0, 0.0, 2.0, 4.0)
    q = make_query((1.0, 0.3, math.pi / 2), goal, obj, bounds=room, collision_free=make_collision_free(obj, room))
    r = HybridAStar().plan(q)
    assert_valid_path(q, r)
    assert HybridAStar(min_step=0.3).plan(q).reason == "no path exists in the search space"


def test_start_equals_goal():
    q = make_query((1.0, 2.0, 0.5), (1.0, 2.0, 0.5 + 2 * math.pi))
    r = HybridAStar().plan(q)
    assert r.success and r.pieces == () and r.length == 0.0


def test_half_steering_levels():
    planner = HybridAStar(steering=(1.0, 0.5, 0.0, -0.5, -1.0), step=0.25, heading_bins=36)
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), WALL)
    r = planner.plan(q)
    ks = [k / RHO for k in (1.0, 0.5, 0.0, -0.5, -1.0)]
    assert_valid_path(q, r, planner_curvatures=ks)


def test_deterministic():
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, -math.pi / 2), WALL)
    a = HybridAStar().plan(q)
    b = HybridAStar().plan(q)
    c = HybridAStar().plan(dataclasses.replace(q, start=q.start.copy(), goal=q.goal.copy()))
    assert a.success
    assert a.pieces == b.pieces == c.pieces
    assert a.expansions == b.expansions == c.expansions


def test_returned_path_was_checked_at_one_centimetre():
    """The exact 1 cm samples of the returned chain went through collision_free."""
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), WALL)
    seen = []
    inner = q.collision_free

    def recording(poses):
        seen.append(np.array(poses, copy=True))
        return inner(poses)

    r = HybridAStar().plan(dataclasses.replace(q, collision_free=recording))
    assert r.success
    final, _ = sample_pieces(q.start, list(r.pieces), 0.01)
    assert any(len(s) >= len(final) and np.array_equal(s[: len(final)], final) for s in seen)
    assert all(np.ndim(s) == 2 and s.shape[1] == 3 for s in seen)


def test_never_returns_a_path_through_a_thin_wall():
    """A 1.5 cm wall (unknown to the grid) that 2 cm sampling can miss but 1 cm cannot."""
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2))
    inner = q.collision_free

    def thin_wall(poses):
        poses = np.asarray(poses, dtype=float)
        return inner(poses) & ~((poses[:, 1] >= 2.6) & (poses[:, 1] <= 2.615))

    r = HybridAStar(max_expansions=150).plan(dataclasses.replace(q, collision_free=thin_wall))
    assert not r.success
    assert r.pieces == ()
    assert r.reason == "expansion budget (150) exhausted"


# ------------------------------------------------------------------ failures
def test_start_in_collision():
    q = make_query((1.0, 2.0, 0.0), (3.0, 3.0, 0.0), [(1.2, 2.0, 0.0)])
    r = HybridAStar().plan(q)
    assert not r.success and r.reason == "start pose in collision"
    assert r.pieces == () and r.length == math.inf


def test_goal_in_collision():
    q = make_query((1.0, 2.0, 0.0), (3.0, 3.0, 0.0), [(3.2, 3.0, 0.0)])
    r = HybridAStar().plan(q)
    assert not r.success and r.reason == "goal pose in collision"


def test_goal_outside_workspace_is_in_collision():
    q = make_query((1.0, 2.0, 0.0), (3.9, 3.0, 0.0))
    assert HybridAStar().plan(q).reason == "goal pose in collision"


def test_enclosed_goal_has_no_path():
    q = make_query((0.5, 0.4, 0.0), (2.45, 3.45, 0.0), RING)
    assert q.collision_free(np.array([q.goal]))[0]
    t = time.monotonic()
    r = HybridAStar().plan(q)
    assert not r.success
    assert r.reason == "no path exists in the search space"
    assert time.monotonic() - t < 2.0


def test_expansion_budget():
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), WALL)
    r = HybridAStar(max_expansions=3).plan(q)
    assert not r.success
    assert r.reason == "expansion budget (3) exhausted"
    assert r.expansions == 3


def test_deadline():
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), WALL)
    r = HybridAStar().plan(q, deadline=time.monotonic() - 1.0)
    assert not r.success and r.reason == "time budget exhausted"
    t = time.monotonic()
    r = HybridAStar(max_expansions=10**6).plan(q, deadline=t + 0.01)
    assert not r.success and r.reason == "time budget exhausted"
    assert time.monotonic() - t < 0.5


# ------------------------------------------------------------------ options, plugin
@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"heading_bins": 4}, ValueError),
        ({"heading_bins": 72.0}, TypeError),
        ({"step": 0.0}, ValueError),
        ({"cell_size": -0.1}, ValueError),
        ({"steering": ()}, ValueError),
        ({"steering": (1.5, 0.0)}, ValueError),
        ({"steering": (1.0, 1.0)}, ValueError),
        ({"reverse_penalty": 0.5}, ValueError),
        ({"direction_change_penalty": -1.0}, ValueError),
        ({"steer_penalty": float("nan")}, ValueError),
        ({"heuristic_weight": 0.9}, ValueError),
        ({"max_expansions": 0}, ValueError),
        ({"analytic_expansion_every": 0}, ValueError),
        ({"motion_check_spacing": 0.05}, ValueError),
        ({"validation_spacing": 0.02}, ValueError),
        ({"grid_clearance": -0.01}, ValueError),
        ({"min_step": 0.0}, ValueError),
        ({"step": 0.2, "min_step": 0.3}, ValueError),
        ({"shortcut": 1}, TypeError),
        ({"max_expansions": True}, TypeError),
    ],
)
def test_invalid_options(kwargs, error):
    with pytest.raises(error):
        HybridAStar(**kwargs)


def test_options_are_keyword_only_and_shown():
    with pytest.raises(TypeError):
        HybridAStar(72)  # type: ignore[misc]
    text = repr(HybridAStar(heading_bins=36))
    assert "heading_bins=36" in text and "reverse_penalty=2.0" in text


def test_merge_pieces():
    from relotamp.geometry.segments import PathPiece

    got = merge_pieces(
        [PathPiece(1.0, 1, 0.2), PathPiece(1.0, 1, 0.3), PathPiece(0.0, 1, 0.0), PathPiece(1.0, -1, 0.1)]
    )
    assert got == (PathPiece(1.0, 1, 0.5), PathPiece(1.0, -1, 0.1))


def test_hook_registers_the_planner():
    calls = []

    class Registry:
        def add(self, name, factory, description=""):
            calls.append((name, factory, description))

    hooks.relotamp_register_transit_planners(Registry())
    assert calls == [("hybrid-astar", HybridAStar, "Hybrid A* with Reeds-Shepp shots (forward and reverse)")]


# ------------------------------------------------------------------ property
free_x = st.floats(0.45, 3.55)
free_y = st.floats(0.45, 4.75)
heading = st.floats(-math.pi, math.pi)


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.tuples(free_x, free_y, heading), st.tuples(free_x, free_y, heading))
def test_property_paths_obey_the_contract(start, goal):
    squares = [(1.0, 1.6, 0.3), (2.2, 2.6, 0.8), (3.0, 1.2, 0.0), (1.5, 3.8, 0.5), (2.8, 4.0, 1.2)]
    q = make_query(start, goal, squares)
    free = q.collision_free(np.array([start, goal]))
    r = HybridAStar(max_expansions=600).plan(q)
    if not free[0]:
        assert r.reason == "start pose in collision"
    elif not free[1]:
        assert r.reason == "goal pose in collision"
    elif r.success:
        assert_valid_path(q, r)
    else:
        assert r.reason in (
            "expansion budget (600) exhausted",
            "no path exists in the search space",
        )


def test_context_transit_answers_as_the_full_search():
    """The context tries the forward search with a small budget before probing the goal
    and running the full search: its answers (paths, failures) must be the full search's
    own, on the pushing poses of a dense generated room."""
    import numpy as np

    from relotamp.task.loader import load_task
    from relotamp.testing.scenes import context

    task = load_task("scenario:layouts-m13#3")
    ctx = context(task, method="relopush-b", keep_preset_optimizer=True)
    state = ctx.start_state
    goals = np.concatenate([ctx.pushing_poses(j, state.poses[j]) for j in range(0, len(task.objects), 3)])
    solved = 0
    for goal in goals:
        if not ctx.approachable(goal[None], state)[0]:
            continue
        got = ctx.transit(state.robot, goal, state)
        full = ctx.transit_planner.plan(ctx.transit_query(state.robot, goal, state), deadline=ctx.deadline)
        assert got.success == full.success
        assert got.pieces == full.pieces
        solved += got.success
    assert solved >= 5  # the room leaves most pushing poses reachable


# ------------------------------------------------------------------ preferred clearance
def _clearance_along(query: TransitQuery, result: TransitResult, squares) -> np.ndarray:
    """Per pose of the path at 1 cm: the footprint's distance to the nearest square."""
    from relotamp.geometry.collision import polygon_distance_paired

    poses, _ = sample_pieces(query.start, list(result.pieces), 0.01)
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    foot = np.stack(
        [poses[:, :1] + c * FOOT[:, 0] - s * FOOT[:, 1], poses[:, 1:2] + s * FOOT[:, 0] + c * FOOT[:, 1]], -1
    )
    polys = square_polygons(squares)
    d = [polygon_distance_paired(foot, np.repeat(p[None], len(foot), axis=0)) for p in polys]
    return np.min(d, axis=0)


# straight up from (1, 1) to (1, 4.2): the car's right side passes this square with 8 mm
GRAZED = [(1.0 + W / 2 + 0.008 + HALF, 2.6, 0.0)]


def test_preferred_clearance_keeps_away_from_an_object_the_plain_search_grazes():
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), GRAZED, footprint=(LB, LF, W))
    plain = HybridAStar().plan(q)
    assert_valid_path(q, plain)
    assert _clearance_along(q, plain, GRAZED).min() < 0.01  # the straight shot
    wide = HybridAStar(preferred_clearance=0.02).plan(q)
    assert_valid_path(q, wide)
    assert _clearance_along(q, wide, GRAZED).min() >= 0.02 - 1e-9
    assert wide.length > plain.length


def test_preferred_clearance_falls_back_to_the_exact_search():
    """The only way through is a gap 1 cm wider than the car on each side: no path keeps
    2 cm, so the planner returns the exact search's path instead of failing."""
    room = (0.0, 0.0, 2.0, 3.0)
    gap = W + 0.02
    row = [(x, 1.5, 0.0) for x in np.arange(HALF, 1.0 - gap / 2 - HALF + 1e-9, 2 * HALF)]
    row += [(2.0 - x, 1.5, 0.0) for x in np.arange(HALF, 1.0 - gap / 2 - HALF + 1e-9, 2 * HALF)]
    row += [(1.0 - gap / 2 - HALF, 1.5, 0.0), (1.0 + gap / 2 + HALF, 1.5, 0.0)]
    q = make_query(
        (1.0, 0.5, math.pi / 2),
        (1.0, 2.5, math.pi / 2),
        row,
        bounds=room,
        collision_free=make_collision_free(row, room),
        footprint=(LB, LF, W),
    )
    plain = HybridAStar(max_expansions=2000).plan(q)
    wide = HybridAStar(max_expansions=2000, preferred_clearance=0.02).plan(q)  # the budget: a quick test
    assert_valid_path(q, wide)
    assert wide.pieces == plain.pieces
    assert wide.expansions > plain.expansions  # the clearance search was tried first


def test_preferred_clearance_spares_the_ends_at_an_object_face():
    """The start has the bumper at an object's face (as after a push): the clearance search
    still finds a path (the end zones), which keeps 2 cm once the car has backed off."""
    obj = [(1.5, 2.0 + LF + HALF, 0.0)]  # right ahead of the bumper
    q = make_query((1.5, 2.0, math.pi / 2), (3.0, 1.0, 0.0), obj, footprint=(LB, LF, W))
    wide = HybridAStar(preferred_clearance=0.02).plan(q)
    assert_valid_path(q, wide)
    poses, _ = sample_pieces(q.start, list(wide.pieces), 0.01)
    far = np.hypot(*(poses[:, :2] - q.start[:2]).T) > 0.04
    assert _clearance_along(q, wide, obj)[far].min() >= 0.02 - 1e-9


def test_preferred_clearance_default_is_the_plain_search():
    q = make_query((1.0, 1.0, math.pi / 2), (1.0, 4.2, math.pi / 2), GRAZED, footprint=(LB, LF, W))
    assert HybridAStar().preferred_clearance == 0.0
    assert HybridAStar().plan(q).pieces == HybridAStar(preferred_clearance=0.0).plan(q).pieces
    with pytest.raises(ValueError):
        HybridAStar(preferred_clearance=-0.01)
