"""The prerelocation screens (dfs.prerelocation_screens): each skips only problems that
the full solve fails, the failure memo is kept while objects move far away and dropped when
one moves within reach, and the plans are the same with and without them."""

from __future__ import annotations

import time

import numpy as np
import pytest
from conftest import EXAMPLES

from relotamp.interfaces import FailureReach, PrerelocationProblem
from relotamp.interfaces.state import WorldState
from relotamp.planner import prerelocation_screens as screens_module
from relotamp.planner.candidates import prerelocation_problems
from relotamp.planner.context import PlanningContext
from relotamp.planner.planner import build_context, plan_task
from relotamp.planner.prerelocation_screens import FailureMemo, PrerelocationScreens, goal_pose_blocked
from relotamp.task.loader import load_task


@pytest.fixture(scope="module")
def three_blocks():
    return build_context(load_task(EXAMPLES / "tasks" / "three_blocks.yaml"), method="relopush-boss")


def _problem(ctx, j: int, k: int, l_face: int) -> PrerelocationProblem:
    starts = ctx.pushing_poses(j, ctx.start_state.poses[j])
    goals = ctx.pushing_poses(j, ctx.goal_poses[j])
    return PrerelocationProblem(j, k, l_face, starts[k], goals[l_face])


def _drake(seeding: str = "boss", method: str | None = None):
    """A fresh optimiser: the component's defaults, or the options `method`'s preset gives it."""
    from relotamp_drake_prerelocation.optimizer import SEEDINGS, DrakePrerelocation

    from relotamp.plugin_manager import default_registry

    options = {} if method is None else default_registry().create("method", method).options.get(SEEDINGS[seeding], {})
    return DrakePrerelocation(seeding=seeding, **options)


def test_goal_pose_against_the_wall_is_screened_and_has_no_prerelocation(three_blocks):
    ctx = three_blocks
    state = ctx.start_state
    # b1's goal is 0.45 m from the left wall: the robot pushing it towards +x (face 2) would
    # stand with its rear axle on the wall; the other three goal faces leave room
    goals = ctx.pushing_poses(0, ctx.goal_poses[0])
    assert goals[2][0] == pytest.approx(0.0)
    blocked = [goal_pose_blocked(ctx, state, _problem(ctx, 0, 0, g)) for g in range(4)]
    assert blocked == [False, False, True, False]
    for k in (0, 1, 3):  # the full solves agree: nothing ends at that goal pose
        result = _drake().solve(ctx, state, _problem(ctx, 0, k, 2), time.monotonic() + 30)
        assert not result.success


def test_goal_pose_taken_by_another_object_is_screened(three_blocks):
    ctx = three_blocks
    problem = _problem(ctx, 0, 0, 1)  # robot at (0.45, 4.35) facing down into the goal
    assert not goal_pose_blocked(ctx, ctx.start_state, problem)
    # b2 parked where the robot's body would stand (it spans y = 3.975 ... 4.47 there)
    state = ctx.start_state.with_object(1, np.array([0.45, 4.2, 0.0]))
    assert goal_pose_blocked(ctx, state, problem)
    assert not _drake().solve(ctx, state, problem, time.monotonic() + 30).success
    # far away again: not screened
    assert not goal_pose_blocked(ctx, state.with_object(1, np.array([2.0, 1.0, 0.0])), problem)


def _memo_scene():
    """Three objects; a remembered failure of object 0 whose reach is one disc round (1, 1)
    and one rejected candidate blocked by objects 1 and 2."""
    poses = np.array([[0.5, 0.5, 0.0], [1.0, 1.3, 0.0], [1.2, 1.0, 0.0], [3.5, 4.5, 0.0]])
    state = WorldState(poses, np.zeros(3), (False,) * 4)
    problem = PrerelocationProblem(0, 0, 1, np.array([0.0, 0.5, 0.0]), np.array([0.5, 3.0, 0.0]))
    reach = FailureReach(np.array([[1.0, 1.0, 0.5]]), blocker_sets=((1, 2),))
    return state, problem, reach


class _Ctx:
    """Enough of a planning context for the memo: the objects' shapes and discs."""

    bounding_discs = PlanningContext.bounding_discs
    moved_objects = PlanningContext.moved_objects

    def __init__(self, n):
        from relotamp.geometry import ConvexPolygon

        self.polygons = [ConvexPolygon.square(0.15)] * n
        self.symmetry_periods = np.array([p.symmetry_period for p in self.polygons])
        self.names = [f"o{i}" for i in range(n)]


def test_failure_memo_is_kept_while_objects_move_far_away_and_dropped_when_one_comes_near():
    state, problem, reach = _memo_scene()
    ctx = _Ctx(4)
    memo = FailureMemo()
    memo.store(state, problem, reach, "no prerelocation")
    assert memo.lookup(ctx, state, problem).reason == "no prerelocation"
    # object 3 moves from one far corner to another: the failure holds
    far = state.with_object(3, np.array([3.5, 0.5, 0.3]))
    assert memo.lookup(ctx, far, problem).reason == "no prerelocation"
    # object 3 moves into the reach disc: it could change the answer
    assert memo.lookup(ctx, state.with_object(3, np.array([1.3, 0.8, 0.0])), problem) is None
    # object 1 (inside the disc) turns in place: it could too
    assert memo.lookup(ctx, state.with_object(1, np.array([1.0, 1.3, 0.5])), problem) is None
    # ... but not a quarter turn of the square, or a rounding error away: the same floor
    assert memo.lookup(ctx, state.with_object(1, state.poses[1] + [1e-11, 0, np.pi / 2]), problem) is not None
    # a rejected candidate stays rejected while one of its blockers stays where it was
    blocked = FailureMemo()
    blocked.store(state, problem, FailureReach(np.zeros((0, 3)), blocker_sets=((1, 2),)), "blocked")
    assert blocked.lookup(ctx, state.with_object(1, np.array([2.5, 4.0, 0.0])), problem).reason == "blocked"
    both_gone = state.with_object(1, np.array([2.5, 4.0, 0.0])).with_object(2, np.array([3.0, 4.0, 0.0]))
    assert blocked.lookup(ctx, both_gone, problem) is None
    # "nothing within 2.0 m" answers a lower cap, not a higher one, nor a full solve
    capped = FailureMemo()
    capped.store(state, problem, reach, "nothing within 2.0 m", cap=2.0)
    assert capped.lookup(ctx, far, problem, cap=1.5).cap == 2.0
    assert capped.lookup(ctx, far, problem, cap=2.5) is None
    assert capped.lookup(ctx, far, problem) is None
    # another problem (or the object itself moved) is not answered
    other = PrerelocationProblem(0, 1, 1, problem.start_pose, problem.goal_pose)
    assert memo.lookup(ctx, state, other) is None
    assert memo.lookup(ctx, state.with_object(0, np.array([0.6, 0.5, 0.0])), problem) is None


def _far_object(ctx, state, problem, reach) -> int | None:
    """An object other than the problem's whose disc stays outside the reach (also 3 cm to
    the right) and that blocks no rejected candidate, or None."""
    for i in range(len(ctx.names)):
        if i == problem.obj or any(i in b for b in reach.blocker_sets):
            continue
        for poses in (state.poses, state.poses + np.eye(len(ctx.names), 3)[i] * 0.03):
            if screens_module.discs_touch_reach(*ctx.bounding_discs(poses, np.array([i])), reach.discs)[0]:
                break
        else:
            return i
    return None


def test_a_real_failures_reach_is_kept_and_dropped_as_the_solve_agrees():
    """A failed BOSS solve in the m = 10 room: its remembered failure holds after an object
    far from its reach moves (and a fresh solve there fails too), and is dropped when the
    objects that blocked a rejected candidate leave."""
    from relotamp.bench.scenarios import resolve_scenario

    ctx = build_context(resolve_scenario("boss-m10-v1").task(3), method="relopush-boss")
    state = ctx.start_state
    found = None
    for j in state.unarranged:
        for _, problem in prerelocation_problems(ctx, state, j, ctx.goal_face_pairs(j)):
            if goal_pose_blocked(ctx, state, problem):
                continue
            result = _drake().solve(ctx, state, problem, time.monotonic() + 30)
            if result.success or result.reach is None or not result.reach.blocker_sets:
                continue
            far = _far_object(ctx, state, problem, result.reach)
            if far is not None:
                found = (problem, result, far)
                break
        if found:
            break
    assert found is not None, "no failure with an object far from its reach"
    problem, result, far = found
    memo = FailureMemo()
    memo.store(state, problem, result.reach, result.reason)
    moved = state.with_object(far, state.poses[far] + np.array([0.03, 0.0, 0.0]))
    assert memo.lookup(ctx, moved, problem).reason == result.reason
    assert not _drake().solve(ctx, moved, problem, time.monotonic() + 30).success
    gone = state
    for b in result.reach.blocker_sets[0]:  # every blocker of one rejected candidate leaves
        gone = gone.with_object(b, np.array([100.0 + b, 100.0, 0.0]))
    assert memo.lookup(ctx, gone, problem) is None


def _plan_recording_skips(task, method, monkeypatch):
    skipped = []
    original = PrerelocationScreens.known_failure

    def recording(self, ctx, state, problem, cap=float("inf")):
        known = original(self, ctx, state, problem, cap)
        if known is not None:
            skipped.append((ctx, state, problem, cap))
        return known

    monkeypatch.setattr(PrerelocationScreens, "known_failure", recording)
    result = plan_task(task, method=method, budget=300)
    monkeypatch.setattr(PrerelocationScreens, "known_failure", original)
    return result, skipped


@pytest.mark.parametrize(("source", "method", "seeding"), [("boss-m8-v1", "relopush-boss", "boss")])
def test_every_skipped_problem_fails_the_full_solve_and_the_plan_is_unchanged(source, method, seeding, monkeypatch):
    """Recorded problems of a real plan: each one a screen skipped has no verified
    prerelocation by the full solve (a fresh optimiser, no memo), or none within the cost the
    queue asked for, and the plan is the one planned without the screens."""
    from relotamp.bench.scenarios import resolve_scenario

    task = resolve_scenario(source).task(0)
    with_screens, skipped = _plan_recording_skips(task, method, monkeypatch)
    assert with_screens.success
    stats = with_screens.context.stats
    # enough skips to mean something (relopush-boss-v9 skips 76 here: its sampled fallback
    # names the blockers of the poses it tried, so fewer failures stay remembered)
    assert len(skipped) == stats.prerelocations_screened + stats.prerelocation_memo_hits >= 60
    assert stats.prerelocation_memo_hits > 0
    full_solver = _drake(seeding, method)  # the method's own optimiser: its fallback included
    for ctx, state, problem, cap in skipped:
        full = full_solver.solve(ctx, state, problem, time.monotonic() + 60)
        assert not full.success or round(full.cost, 9) > round(cap, 9)
    without = plan_task(task, method=method, budget=300, options={"dfs": {"prerelocation_screens": False}})
    assert without.success
    assert without.context.stats.prerelocations_screened == without.context.stats.prerelocation_memo_hits == 0
    assert without.context.stats.optimizer_calls > stats.optimizer_calls
    strip = [a.model_dump(exclude={"segments"}) for a in with_screens.plan.actions]
    assert strip == [a.model_dump(exclude={"segments"}) for a in without.plan.actions]
    assert with_screens.plan.actions == without.plan.actions
