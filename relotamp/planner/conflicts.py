"""Conflict analysis for sequencers: which placed object took a stranded object's last way
to its goal.

A depth-first search over push orders fails deep in a subtree when an object has no
candidate left (no push route and no prerelocation), and the placement that sealed its goal
is often many levels up.  Chronological backtracking retries every choice in between
first.  `sealing_placement` names the culprit, so that a sequencer can go back to it
directly (conflict-directed backjumping) and try its alternatives first.
"""

from __future__ import annotations

import numpy as np

from relotamp.interfaces.state import WorldState
from relotamp.planner.candidates import candidates
from relotamp.planner.context import PlanningContext
from relotamp.planner.ptgraph import PTGraph

#: how far outside the workspace a removed object is put (m): no check inside it sees it
_AWAY = 1000.0


def has_candidate(ctx: PlanningContext, state: WorldState, obj: int) -> bool:
    """Does `obj` have a push route or a prerelocation in `state`, with every other object
    an obstacle where it is?  Routes through other unarranged objects (which clearing would
    move) are not counted, so this is a cheap, slightly conservative test."""
    alone = WorldState(state.poses, state.robot, tuple(i != obj for i in range(len(state.arranged))))
    return bool(candidates(ctx, alone, PTGraph(ctx, alone)))


def without(ctx: PlanningContext, state: WorldState, obj: int) -> WorldState:
    """`state` with `obj` taken out of the room (arranged, so no one plans for it)."""
    _, _, xmax, ymax = ctx.bounds
    away = np.array([xmax + _AWAY + 10.0 * obj, ymax + _AWAY, 0.0])
    return state.with_object(obj, away, arranged=True)


def sealing_placement(
    ctx: PlanningContext, state: WorldState, stranded: int, placed: list[int], known: frozenset[int] = frozenset()
) -> int | None:
    """The latest of the `placed` objects (in placement order) whose removal alone gives
    `stranded` a candidate in `state`, or None when no single one does (or the budget ran
    out).  `stranded` is one that has no candidate in `state` (the caller's dead end);
    placements in `known` (culprits the caller has already learned) are passed over, so that
    an earlier one is found.  One small PT-graph, and the stranded object's prerelocations,
    per object tried."""
    for p in reversed(placed):
        if p in known:
            continue
        if ctx.expired():
            return None
        if has_candidate(ctx, without(ctx, state, p), stranded):
            return p
    return None
