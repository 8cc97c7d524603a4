"""The forward check stops at the first protected object it finds lost, and finishing it
later gives the answer of one uninterrupted check; poses that cover the same floor do not
count as moved for the caches."""

from __future__ import annotations

import numpy as np
import pytest

from relotamp.interfaces import PrerelocationProblem, PrerelocationResult
from relotamp.planner.candidates import CandidateQueue
from relotamp.planner.planner import build_context
from relotamp.task.loader import task_from_document

THREE_BLOCKS = {
    "name": "three-blocks",
    "workspace": {"width": 4.0, "height": 5.0},
    "robot": {"start": [0.5, 0.5, 0]},
    "objects": [
        {"name": "A", "pose": [1.0, 2.0, 0]},
        {"name": "B", "pose": [2.0, 2.0, 0]},
        {"name": "C", "pose": [3.0, 2.0, 0]},
    ],
    "goals": [
        {"name": "A", "pose": [1.0, 4.0, 0]},
        {"name": "B", "pose": [2.0, 4.0, 0]},
        {"name": "C", "pose": [3.0, 4.0, 0]},
    ],
}


class _PerObject:
    """An optimiser whose answer per object is fixed: a cost, or None (no prerelocation)."""

    def __init__(self, costs: dict[int, float | None]):
        self.costs = costs
        self.asked: list[int] = []

    def solve(self, ctx, state, problem, deadline):
        self.asked.append(problem.obj)
        cost = self.costs[problem.obj]
        if cost is None:
            return PrerelocationResult(False, reason="none")
        return PrerelocationResult(True, np.full(3, 1.0), 1, (0, np.zeros(3)), (0, np.zeros(3)), cost)


@pytest.fixture()
def ctx():
    return build_context(task_from_document(THREE_BLOCKS, "three-blocks"), method="relopush-boss")


def _pending(ctx):
    """Two problems per object, none with a route."""
    out = []
    for j in range(3):
        starts = ctx.pushing_poses(j, ctx.start_state.poses[j])
        goals = ctx.pushing_poses(j, ctx.goal_poses[j])
        out += [(1.0 + j, PrerelocationProblem(j, k, k, starts[k], goals[k])) for k in (0, 1)]
    return out


def test_the_check_stops_at_the_first_protected_object_lost_and_finishes_as_one_check(ctx):
    fake = _PerObject({0: 2.0, 1: None, 2: 3.0})
    ctx.prerelocation = fake
    whole = CandidateQueue(ctx, ctx.start_state, [], _pending(ctx)).objects_with_candidates()
    assert set(whole) == {0, 2} and fake.asked == [0, 1, 1, 2]

    fake.asked.clear()
    queue = CandidateQueue(ctx, ctx.start_state, [], _pending(ctx))
    part = queue.objects_with_candidates(stop_at_loss=[1, 2])
    # B is checked first, both its problems fail, and the check stops there
    assert part == {} and fake.asked == [1, 1]
    finished = queue.objects_with_candidates()
    assert fake.asked == [1, 1, 0, 2]  # nothing solved twice
    assert {o: c.cost for o, c in finished.items()} == {o: c.cost for o, c in whole.items()}
    fresh = CandidateQueue(ctx, ctx.start_state, [], _pending(ctx))
    fresh.objects_with_candidates()
    assert [c.sort_key() for c in queue] == [c.sort_key() for c in fresh]


def test_a_protected_object_found_keeps_the_check_going(ctx):
    fake = _PerObject({0: 2.0, 1: 4.0, 2: None})
    ctx.prerelocation = fake
    queue = CandidateQueue(ctx, ctx.start_state, [], _pending(ctx))
    got = queue.objects_with_candidates(stop_at_loss=[1])
    assert set(got) == {0, 1} and fake.asked == [1, 0, 2, 2]


def test_a_protected_object_with_nothing_to_solve_is_lost_at_once(ctx):
    fake = _PerObject({0: 2.0, 1: 4.0, 2: 3.0})
    ctx.prerelocation = fake
    pending = [p for p in _pending(ctx) if p[1].obj != 1]
    assert CandidateQueue(ctx, ctx.start_state, [], pending).objects_with_candidates(stop_at_loss=[1]) == {}
    assert fake.asked == []


def test_the_same_floor_is_not_a_move(ctx):
    before = ctx.start_state.poses.copy()
    after = before.copy()
    after[0, :2] += 1e-11  # a rounding error of another route to the same goal
    after[1, 2] += np.pi / 2  # a square a quarter turn on
    assert ctx.moved_objects(before, after).tolist() == []
    after[2, 0] += 1e-6
    after[1, 2] += 0.01
    assert ctx.moved_objects(before, after).tolist() == [1, 2]


def test_a_rectangle_turned_a_quarter_has_moved():
    doc = {
        **THREE_BLOCKS,
        "objects": [
            {**o, "shape": {"vertices": [[0.15, -0.08], [0.15, 0.08], [-0.15, 0.08], [-0.15, -0.08]]}}
            for o in THREE_BLOCKS["objects"]
        ],
    }
    ctx = build_context(task_from_document(doc, "rectangles"), method="relopush-boss")
    before = ctx.start_state.poses.copy()
    after = before.copy()
    after[0, 2] += np.pi / 2
    after[1, 2] += np.pi
    assert ctx.moved_objects(before, after).tolist() == [0]
