"""drake-boss / drake-bo `sampled_fallback`: when no descent and no seed passes the exact
check, the sampler's axis poses are checked too.  In the aisle room an object pushed around
a shelf's end has prerelocations only far from both BOSS seeds (aisle-m8-v1#2's b7: none of
its 16 problems is solved by the descents, even alone in the room)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from relotamp_drake_prerelocation.optimizer import DrakePrerelocation
from relotamp_sampled_prerelocation.sampler import AxisSampledPrerelocation

from relotamp.interfaces import PrerelocationProblem
from relotamp.interfaces.state import WorldState
from relotamp.plan.verifier import verify_plan
from relotamp.planner.conflicts import without
from relotamp.planner.planner import build_context, plan_task
from relotamp.planner.prerelocation_screens import FailureMemo
from relotamp.prerelocation_toolkit import axis_poses
from relotamp.task.loader import load_task

AISLE = "scenario:aisle-m8-v1#2"
#: b7's (start face, goal face) problem that only the sampler's poses solve
K, G = 1, 2


@pytest.fixture(scope="module")
def aisle():
    ctx = build_context(load_task(AISLE), method="relopush-boss")
    return ctx, ctx.names.index("b7"), ctx.names.index("b8")


def _only(ctx, j: int, keep: tuple[int, ...] = ()) -> WorldState:
    """The start state with every object but j and `keep` taken out of the room."""
    state = ctx.start_state
    for o in range(len(ctx.names)):
        if o != j and o not in keep:
            state = without(ctx, state, o)
    return WorldState(state.poses, state.robot, tuple(i != j for i in range(len(ctx.names))))


def _problem(ctx, state, j, k, g) -> PrerelocationProblem:
    return PrerelocationProblem(
        j, k, g, ctx.pushing_poses(j, state.poses[j])[k], ctx.pushing_poses(j, ctx.goal_poses[j])[g]
    )


def _solve(optimizer, ctx, state, problem):
    return optimizer.solve(ctx, state, problem, time.monotonic() + 60)


def test_the_fallback_finds_the_samplers_prerelocation_where_the_descents_find_none(aisle):
    ctx, j, _ = aisle
    state = _only(ctx, j)
    problem = _problem(ctx, state, j, K, G)
    plain = _solve(DrakePrerelocation(), ctx, state, problem)
    assert not plain.success and "sampled_fallback" not in plain.stats
    found = _solve(DrakePrerelocation(sampled_fallback=True), ctx, state, problem)
    assert found.success, found.reason
    assert found.stats["sampled_fallback"]["verified"] >= 1
    # the same poses and the same exact check as ReloPush-B's sampler: its best answer
    sampled = _solve(AxisSampledPrerelocation(rule="best"), ctx, state, problem)
    assert sampled.success
    assert found.cost == pytest.approx(sampled.cost, abs=1e-9)
    assert found.o_pre == pytest.approx(sampled.o_pre, abs=1e-9)
    poses, _ = axis_poses(ctx, state, j)
    assert np.abs(poses - found.o_pre).max(axis=1).min() < 1e-12
    for r in (found, *found.alternatives):  # cheapest first, every one a sampled pose
        assert np.abs(poses - r.o_pre).max(axis=1).min() < 1e-12
    assert [r.cost for r in (found, *found.alternatives)] == sorted(r.cost for r in (found, *found.alternatives))


def test_a_failed_fallback_is_remembered_only_while_its_blockers_stay(aisle):
    """b8 at its start blocks every sampled prerelocation of b7's problem, and none of the
    descents' candidates: the failure's reach names it, so the screens' memo drops the
    failure when b8 leaves (the solve then succeeds); the descents' reach alone would keep
    it."""
    ctx, j, b8 = aisle
    blocked = _only(ctx, j, keep=(b8,))
    problem = _problem(ctx, blocked, j, K, G)
    failed = _solve(DrakePrerelocation(sampled_fallback=True), ctx, blocked, problem)
    assert not failed.success and failed.reach is not None
    assert failed.stats["sampled_fallback"]["verified"] == 0
    assert any(b8 in s for s in failed.reach.blocker_sets)
    memo = FailureMemo()
    memo.store(blocked, problem, failed.reach, failed.reason)
    assert memo.lookup(ctx, blocked, problem) is not None
    gone = without(ctx, blocked, b8)
    assert memo.lookup(ctx, gone, problem) is None
    assert _solve(DrakePrerelocation(sampled_fallback=True), ctx, gone, problem).success
    plain = _solve(DrakePrerelocation(), ctx, blocked, problem)
    descents_only = FailureMemo()
    descents_only.store(blocked, problem, plain.reach, plain.reason)
    assert descents_only.lookup(ctx, gone, problem) is not None


def test_the_option_is_checked_and_off_by_default():
    assert DrakePrerelocation().sampled_fallback is False
    assert DrakePrerelocation(seeding="start", sampled_fallback=True).sampled_fallback is True
    with pytest.raises(ValueError, match="sampled_fallback"):
        DrakePrerelocation(sampled_fallback="yes")


def test_relopush_boss_with_the_fallback_plans_an_aisle_instance_it_did_not():
    """aisle-m8-v1#5: relopush-boss-v7 runs out of 60 s of CPU (its b7 has no candidate in
    any state); with the fallback it plans it, through a sampled prerelocation."""
    task = load_task("scenario:aisle-m8-v1#5")
    result = plan_task(task, method="relopush-boss", budget=120, budget_clock="cpu",
                       options={"drake-boss": {"sampled_fallback": True}})  # fmt: skip
    assert result.success, result.message
    assert verify_plan(task, result.plan).ok
    used = result.plan.meta.optimizer_records
    assert any(r.get("sampled_fallback", {}).get("verified") for r in used)
