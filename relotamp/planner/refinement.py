"""Refining the transits of a found plan (`TransitPlanner.refine`).

The search plans every transit with the exact check.  Once it has found a plan, each of
the plan's transits is offered to the transit planner again, with the query the search
answered: the same start, goal and object poses.  A transit between two fixed poses in a
fixed world state touches nothing else in the plan, so the pushes, their order and the
prerelocations stay as they are; only the transits the planner improves (the built-in
Hybrid A*: those that pass an object closer than `refine_clearance`) are replaced, each
checked exactly first.  Past the planning deadline the rest are kept as they are.
"""

from __future__ import annotations

import numpy as np

from relotamp.geometry import angle_distance
from relotamp.interfaces import PathPiece
from relotamp.interfaces.state import WorldState
from relotamp.plan.model import PUSH_KINDS, Action
from relotamp.planner import guard
from relotamp.planner.actions import end_pose, transit_action
from relotamp.planner.context import PlanningContext

#: the phase of `SearchStats.phases` that times the refinement calls
PHASE = "transit_refinement"
#: a refined path must end this close to the transit's goal (the transit contract)
_GOAL_TOL = 1e-6


def transit_worlds(ctx: PlanningContext, actions: list[Action]) -> list[tuple[int, np.ndarray, np.ndarray, WorldState]]:
    """(action index, start, goal, world state) of every transit of `actions` that ends
    where the next action begins, the object poses replayed from the start state through
    the pushes' `object_after` (the states the search planned them in)."""
    index = {name: i for i, name in enumerate(ctx.names)}
    state = ctx.start_state
    out = []
    for ai, action in enumerate(actions):
        if action.kind == "transit":
            nxt = actions[ai + 1] if ai + 1 < len(actions) else None
            if len(action.segments) == 1 and nxt is not None and nxt.segments:
                start, goal = np.array(action.segments[0].start.as_tuple()), np.array(nxt.segments[0].start.as_tuple())
                out.append((ai, start, goal, state.with_robot(start)))
        elif action.kind in PUSH_KINDS and action.object in index and action.object_after is not None:
            state = state.with_object(index[action.object], np.array(action.object_after.as_tuple()))
    return out


def refine_transits(ctx: PlanningContext, actions: list[Action]) -> list[Action]:
    """`actions` with the transits that the transit planner's `refine` improves replaced
    (a new list; the others, and every push, are the same objects).  Each call is timed
    in the phase `transit_refinement`; `ctx.stats.transits_refined` counts replacements."""
    planner = ctx.transit_planner
    if planner is None or not planner.refines:
        return list(actions)
    entry = ctx.component_entries.get("transit_planner")
    name = ctx.params.get("transit_planner_name", "transit")
    out = list(actions)
    for ai, start, goal, state in transit_worlds(ctx, out):
        if ctx.expired():  # past the budget: keep the exact transits
            break
        pieces = tuple(PathPiece(p.curvature, p.gear, p.length) for p in out[ai].segments[0].pieces)
        query = ctx.transit_query(start, goal, state)
        with ctx.stats.phase(PHASE), guard.component_call(entry, "transit_planner", "refine()"):
            result = planner.refine(query, pieces, ctx.component_deadline())
            if result is None:
                continue
            wrong = guard.transit_problem(result)
            if wrong is not None:
                raise guard.bad_result(entry, "transit_planner", "refine()", wrong)
            if not result.success or not _usable(ctx, start, goal, list(result.pieces), state):
                continue
        out[ai] = transit_action(start, result, name)
        ctx.stats.transits_refined += 1
    return out


def _usable(ctx: PlanningContext, start, goal, pieces: list[PathPiece], state: WorldState) -> bool:
    """Does a refined path end at the goal and pass the exact check at the verifier's spacing?"""
    end = end_pose(start, pieces)
    if max(abs(end[0] - goal[0]), abs(end[1] - goal[1]), float(angle_distance(end[2], goal[2]))) > _GOAL_TOL:
        return False
    return ctx.pieces_free(start, pieces, state, None, None)[0]
