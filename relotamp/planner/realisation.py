"""Realising a candidate: the transits, the clearing of blockers and the pushes, each
checked exactly at the verifier's spacing, giving the actions and the next world state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relotamp.interfaces import PathPiece
from relotamp.interfaces.state import WorldState
from relotamp.plan.model import Action
from relotamp.planner import guard
from relotamp.planner.actions import end_pose, push_action, segment, transit_action
from relotamp.planner.candidates import Candidate
from relotamp.planner.context import PlanningContext, timed
from relotamp.planner.ptgraph import GraphPath


@dataclass
class Step:
    """A realised candidate."""

    actions: list[Action]
    state: WorldState


def _dubins_pieces(ctx: PlanningContext, word: int, segs: np.ndarray) -> list[PathPiece]:
    return ctx.primitive.pieces(word, segs, ctx.rho_push)


def _word(ctx: PlanningContext, word: int) -> str:
    return ctx.primitive.word_names[word]


def _transit_to(ctx: PlanningContext, state: WorldState, goal: np.ndarray) -> tuple[list[Action], str]:
    """Transit from the robot's pose to `goal` ([] when already there)."""
    start = state.robot
    if np.abs(start - goal).max() < 1e-9:
        return [], ""
    if not ctx.approachable(goal[None], state)[0]:
        return [], "robot cannot reach the pushing pose: no room behind it to drive in"
    result = ctx.transit(start, goal, state)
    if not result.success:
        return [], f"robot cannot reach the pushing pose: {result.reason}"
    return [transit_action(start, result, ctx.params.get("transit_planner_name", "transit"))], ""


def _push(ctx, state, kind, obj, face, legs, note="") -> tuple[Action | None, WorldState | None, str]:
    """One push action along Dubins legs [(start, word, segs)], exactly checked."""
    segments = []
    pieces_all: list[PathPiece] = []
    for start, word, segs in legs:
        pieces = _dubins_pieces(ctx, word, segs)
        segments.append(
            segment(ctx.params.get("primitive_name", "dubins"), start, pieces, _word(ctx, word), ctx.rho_push, segs)
        )
        pieces_all += pieces
    return _finish_push(ctx, state, kind, obj, face, legs[0][0], pieces_all, segments, note)


def _finish_push(ctx, state, kind, obj, face, start, pieces, segments, note):
    ok, why = ctx.pieces_free(start, pieces, state, obj, face)
    if not ok:
        return None, None, f"{kind} of {ctx.names[obj]} {why}"
    end = end_pose(start, pieces)
    after = ctx.carried_pose(end, obj, face)
    action = push_action(kind, ctx.names[obj], face, segments, state.poses[obj], after, note)
    return action, state.with_object(obj, after).with_robot(end), ""


def straight_push(ctx, state, kind, obj, face, start, length, note=""):
    """A straight push of `length` m from robot pose `start` (obstacle relocation)."""
    pieces = [PathPiece(0.0, 1, float(length))]
    segments = [segment("straight", start, pieces)]
    return _finish_push(ctx, state, kind, obj, face, start, pieces, segments, note)


def route_samples(ctx: PlanningContext, route: GraphPath) -> np.ndarray:
    """Robot poses (S, 3) along a route, for keeping its sweep clear."""
    parts = []
    for start, word, segs in route.legs:
        parts.append(
            ctx.primitive.sample_batch(start[None], np.array([word]), segs[None], ctx.rho_push, ctx.graph_spacing)[0]
        )
    return np.concatenate(parts)


def _prerelocate(ctx, cur, j, k, start, pre) -> tuple[Step | None, str]:
    """P1 to o_pre, transit to the departure face, P2 to the goal."""
    w1, s1 = pre.p1
    act1, nxt, why = _push(ctx, cur, "prerelocation", j, k, [(start, w1, s1)], note="to the prerelocation pose")
    if act1 is None:
        return None, why
    depart = ctx.pushing_poses(j, nxt.poses[j])[pre.departure_face]
    legs, why = _transit_to(ctx, nxt, depart)
    if why:
        return None, "after the prerelocation, " + why
    nxt = nxt.with_robot(depart)
    w2, s2 = pre.p2
    act2, nxt, why = _push(ctx, nxt, "push", j, pre.departure_face, [(depart, w2, s2)])
    if act2 is None:
        return None, why
    return Step([act1, *legs, act2], nxt), ""


@timed("realize")
def realize(ctx: PlanningContext, state: WorldState, cand: Candidate) -> tuple[Step | None, str]:
    """Plan every action of a candidate, or say why it cannot be done."""
    actions: list[Action] = []
    cur = state
    j, k = cand.obj, cand.start_face
    if cand.route is not None:
        route = cand.route
        if route.blockers:
            keep_clear = route_samples(ctx, route)
            for b in dict.fromkeys(route.blockers):
                if cur.arranged[b]:
                    return None, f"{ctx.names[b]} blocks {ctx.names[j]} but is already at its goal"
                if ctx.clearing is None:
                    return None, "no clearing strategy configured"
                entry = ctx.component_entries.get("clearing")
                others = ctx.component_entries.values()
                with ctx.stats.phase("clearing"), guard.component_call(entry, "clearing", "clear()", others=others):
                    res = ctx.clearing.clear(ctx, cur, b, keep_clear, j, k, ctx.component_deadline())
                if not res.success:
                    return None, f"cannot clear {ctx.names[b]} from {ctx.names[j]}'s way: {res.reason}"
                legs, why = _transit_to(ctx, cur, res.push_start)
                if why:
                    return None, why
                actions += legs
                cur = cur.with_robot(res.push_start) if legs else cur
                act, nxt, why = straight_push(
                    ctx,
                    cur,
                    "obstacle_relocation",
                    b,
                    res.face,
                    res.push_start,
                    res.length,
                    note=f"clears the way of {ctx.names[j]}",
                )
                if act is None:
                    return None, why
                actions.append(act)
                cur = nxt
        start = route.legs[0][0]
        legs, why = _transit_to(ctx, cur, start)
        if why:
            return None, why
        actions += legs
        cur = cur.with_robot(start)
        act, nxt, why = _push(ctx, cur, "push", j, k, list(route.legs))
        if act is None:
            return None, why
        actions.append(act)
        cur = nxt
    else:
        start = ctx.pushing_poses(j, cur.poses[j])[k]
        legs, why = _transit_to(ctx, cur, start)
        if why:
            return None, why
        actions += legs
        cur = cur.with_robot(start)
        done, why = None, "no prerelocation"
        for pre in (cand.prerelocation, *cand.prerelocation.alternatives):
            if ctx.expired():
                return None, "the time budget ran out"
            done, why = _prerelocate(ctx, cur, j, k, start, pre)
            if done is not None:
                break
        if done is None:
            return None, why
        actions += done.actions
        cur = done.state
    if not ctx.at_goal(j, cur.poses[j], 1e-6, 1e-6):
        return None, f"{ctx.names[j]} does not end at its goal"
    cur = cur.with_object(j, cur.poses[j], arranged=True)
    return Step(actions, cur), ""
