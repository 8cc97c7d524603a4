"""Refining the transits of a found plan (`TransitPlanner.refine`, Hybrid A*'s
`refine_clearance`; relotamp/planner/refinement.py): the search keeps its exact transits,
and afterwards each transit of the plan that passes an object closer than the clearance is
searched again in the same world state and replaced; pushes, order and prerelocations stay."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from relotamp_hybrid_astar.clearance import END_ZONE_FACTOR
from relotamp_hybrid_astar.hybrid_astar import HybridAStar

from relotamp.errors import InputError
from relotamp.geometry.collision import polygon_distance_paired
from relotamp.geometry.segments import PathPiece, sample_pieces
from relotamp.interfaces.transit_planner import TransitPlanner, TransitResult
from relotamp.plan.verifier import verify_plan
from relotamp.planner.planner import build_context, plan_task
from relotamp.planner.refinement import refine_transits, transit_worlds
from relotamp.task.loader import load_task

C = 0.02
#: the car drives straight up from (1, 1) to a's bottom face; b sits beside that line, its
#: left face 6 mm from the car's right side (W/2 = 0.1425, half a block 0.075)
GRAZE = """
version: 1
name: graze
robot: {start: [1.0, 1.0, 90 deg]}
objects:
  - {name: a, pose: [1.0, 3.0, 0]}
  - {name: b, pose: [1.2235, 1.8, 0]}
goals:
  - {name: a, pose: [1.0, 4.2, 0]}
  - {name: b, pose: [1.2235, 1.8, 0]}
planner: {method: plrs-push, budget: 20}
"""
#: the same with b far from the car's way: the one transit is already clear
CLEAR = GRAZE.replace("1.2235, 1.8", "3.0, 1.0")


@pytest.fixture(scope="module")
def graze(tmp_path_factory):
    path = tmp_path_factory.mktemp("refine") / "graze.yaml"
    path.write_text(GRAZE)
    return load_task(path)


@pytest.fixture(scope="module")
def clear(tmp_path_factory):
    path = tmp_path_factory.mktemp("refine") / "clear.yaml"
    path.write_text(CLEAR)
    return load_task(path)


def _plan(task, clearance: float, method: str | None = None):
    options = {"hybrid-astar": {"refine_clearance": clearance}} if clearance else None
    result = plan_task(task, method=method, options=options, budget=20)
    assert result.success, result.message
    return result


def _clearances(task, plan) -> list[float]:
    """Per transit: the car's smallest distance to any object, outside the end zones
    (END_ZONE_FACTOR * C of the transit's start and goal, where it meets an object's face)."""
    ctx = build_context(task, method=plan.meta.method)
    fp = ctx.footprint.polygon
    out = []
    for ai, start, goal, state in transit_worlds(ctx, list(plan.actions)):
        pieces = [PathPiece(p.curvature, p.gear, p.length) for p in plan.actions[ai].segments[0].pieces]
        poses, _ = sample_pieces(start, pieces, 0.005)
        ends = np.stack([start[:2], goal[:2]])
        far = np.hypot(*(poses[:, None, :2] - ends[None]).transpose(2, 0, 1)).min(axis=1) > END_ZONE_FACTOR * C
        cars = np.stack([fp.at(X) for X in poses[far]])
        d = [
            polygon_distance_paired(cars, np.repeat(ctx.vertices_at(j, state.poses[j])[None], len(cars), axis=0))
            for j in range(len(ctx.names))
        ]
        out.append(float(np.min(d)))
    return out


def _pushes(plan):
    return [a for a in plan.actions if a.kind != "transit"]


def test_a_grazing_transit_is_refined_to_the_clearance_and_the_pushes_stay(graze):
    plain, refined = _plan(graze, 0.0).plan, _plan(graze, C)
    assert _clearances(graze, plain)[0] < 0.01  # the exact search's straight shot: 6 mm
    assert "transit_refinement" not in plain.metrics.search.phases  # off: not even called
    got = _clearances(graze, refined.plan)
    assert min(got) >= C - 1e-9, got
    assert refined.plan.metrics.search.transits_refined >= 1
    assert refined.plan.metrics.search.phases["transit_refinement"].calls == len(got)
    assert _pushes(refined.plan) == _pushes(plain)  # the same pushes, faces and paths
    assert [a.kind for a in refined.plan.actions] == [a.kind for a in plain.actions]
    assert refined.plan.actions[0] != plain.actions[0]
    assert refined.verification.ok and verify_plan(graze, refined.plan).ok
    # the search itself is the same: the same queries, the same statistics
    assert refined.context.stats.transit_queries == plain.metrics.search.transit_queries


def test_a_prerelocation_plan_keeps_its_pushes(graze):
    """relopush-b prerelocates a here: both transits are offered, the pushes stay."""
    plain, refined = _plan(graze, 0.0, "relopush-b").plan, _plan(graze, C, "relopush-b").plan
    assert any(a.kind == "prerelocation" for a in plain.actions)
    assert _pushes(refined) == _pushes(plain)
    assert refined.metrics.search.transits_refined >= 1
    assert min(_clearances(graze, refined)) >= C - 1e-9
    assert verify_plan(graze, refined).ok


def test_a_transit_already_clear_is_left_untouched(clear):
    plain, refined = _plan(clear, 0.0).plan, _plan(clear, C).plan
    assert min(_clearances(clear, plain)) >= C
    assert refined.actions == plain.actions  # the same pieces
    assert refined.metrics.search.transits_refined == 0
    assert refined.metrics.search.phases["transit_refinement"].calls == 1


def test_past_the_deadline_nothing_is_refined(graze):
    plain = _plan(graze, 0.0).plan
    ctx = build_context(graze, options={"hybrid-astar": {"refine_clearance": C}}, budget=1e-6)
    time.sleep(0.01)
    assert ctx.expired()
    assert refine_transits(ctx, list(plain.actions)) == list(plain.actions)
    assert ctx.stats.transits_refined == 0 and "transit_refinement" not in ctx.stats.phases
    # and the planner itself gives nothing past its deadline, though it refines without one
    live = build_context(graze, options={"hybrid-astar": {"refine_clearance": C}})
    (ai, start, goal, state), *_ = transit_worlds(live, list(plain.actions))
    query = live.transit_query(start, goal, state)
    pieces = tuple(PathPiece(p.curvature, p.gear, p.length) for p in plain.actions[ai].segments[0].pieces)
    assert live.transit_planner.refine(query, pieces) is not None
    assert live.transit_planner.refine(query, pieces, deadline=time.monotonic() - 1.0) is None


def test_a_refined_path_that_fails_the_exact_check_is_not_used(graze):
    """The planner checks a refined path exactly and keeps the transit when it collides
    or misses the goal."""
    plain = _plan(graze, 0.0).plan

    class Through(TransitPlanner):  # "refines" to a straight line through b, or off the goal
        def __init__(self, length):
            self.length = length

        def plan(self, query, deadline=None):
            raise AssertionError("not called")

        def refine(self, query, pieces, deadline=None):
            return TransitResult(True, pieces=(PathPiece(0.0, 1, self.length),), length=self.length)

    for length in (1.55 + 0.2, 1.55 - 0.01):  # past the goal (through a), short of it
        ctx = build_context(graze)
        ctx.transit_planner = Through(length)
        assert ctx.transit_planner.refines
        assert refine_transits(ctx, list(plain.actions)) == list(plain.actions)
        assert ctx.stats.transits_refined == 0 and ctx.stats.phases["transit_refinement"].calls == 1


def test_a_planner_without_refine_keeps_every_transit(graze):
    class Plain(TransitPlanner):
        def plan(self, query, deadline=None):
            return TransitResult(False)

    planner = Plain()
    assert not planner.refines and planner.refine(None, ()) is None
    assert HybridAStar().refines is False and HybridAStar(refine_clearance=C).refines is True


@pytest.mark.parametrize(
    ("value", "error"),
    [(-0.01, ValueError), (math.nan, ValueError), (math.inf, ValueError), ("0.02", TypeError), (True, TypeError)],
)
def test_bad_refine_clearance_is_a_clear_error(value, error):
    with pytest.raises(error, match="refine_clearance"):
        HybridAStar(refine_clearance=value)


@pytest.mark.parametrize(("value", "error"), [(0, ValueError), (1.5, TypeError), (True, TypeError)])
def test_bad_refine_expansions_is_a_clear_error(value, error):
    with pytest.raises(error, match="refine_expansions"):
        HybridAStar(refine_expansions=value)


def test_the_refinement_search_keeps_to_its_expansion_budget(graze):
    """A clearance search that needs more than `refine_expansions` gives up: the transit is kept."""
    plain = _plan(graze, 0.0).plan
    ctx = build_context(graze, options={"hybrid-astar": {"refine_clearance": C}})
    (ai, start, goal, state), *_ = transit_worlds(ctx, list(plain.actions))
    query = ctx.transit_query(start, goal, state)
    pieces = tuple(PathPiece(p.curvature, p.gear, p.length) for p in plain.actions[ai].segments[0].pieces)
    found = HybridAStar(refine_clearance=C).refine(query, pieces)
    assert found is not None and found.expansions > 1
    assert HybridAStar(refine_clearance=C, refine_expansions=1).refine(query, pieces) is None


@pytest.mark.parametrize("value", [-0.01, "wide"])
def test_bad_refine_clearance_in_a_method_names_the_option(graze, value):
    with pytest.raises(InputError, match="refine_clearance") as info:
        plan_task(graze, options={"hybrid-astar": {"refine_clearance": value}}, budget=5)
    assert "hybrid-astar" in str(info.value)
