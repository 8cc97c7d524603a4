"""Depth-first sequencing with backtracking (paper §IV-A)."""

from __future__ import annotations

from relotamp.interfaces import Sequencer
from relotamp.planner.context import PlanningContext
from relotamp.planner.ptgraph import PTGraph
from relotamp.planner.search import CandidateQueue, SearchOutcome, candidates, realize
from relotamp.planner.state import WorldState


class DepthFirstSequencer(Sequencer):
    """At each depth: rebuild the PT-graph (incrementally), order every (object, start face,
    goal face) candidate by push cost, take the first one the robot can realise, recurse;
    on a dead end, backtrack to the next candidate.

    `max_candidates_per_depth` bounds the branching (None = all, as in the paper).

    `forward_check` (off in the paper): a realised candidate after which another
    unarranged object that had a candidate (a route or a prerelocation) has none is
    deferred: it is recursed into only after every other candidate of this depth has
    failed.  Cheapest first, as in the paper, among the candidates that keep every object
    placeable; nothing is pruned, so the search stays complete.  Why: a prerelocation
    leaves its object at the goal just as a direct push does, so the order only decides
    which goals fill first, and cheap prerelocations of objects whose goals seal off
    another object's goal otherwise send the search into a subtree where that object is
    stuck at the bottom and chronological backtracking never returns to the cause.
    """

    def __init__(self, max_candidates_per_depth: int | None = None, forward_check: bool = False):
        if max_candidates_per_depth is not None and max_candidates_per_depth < 1:
            raise ValueError("max_candidates_per_depth must be >= 1 or None")
        if not isinstance(forward_check, bool):
            raise ValueError(f"forward_check must be true or false, got {forward_check!r}")
        self.max_candidates_per_depth = max_candidates_per_depth
        self.forward_check = forward_check

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        self._deepest: WorldState = ctx.start_state
        self._last_reason = ""
        self.deferred = 0  # candidates the forward check put off (for traces)
        actions = self._search(ctx, ctx.start_state, None, None)
        if actions is not None:
            return SearchOutcome(True, actions)
        names = [ctx.names[i] for i in self._deepest.unarranged]
        why = "the time budget ran out" if ctx.expired() else "every candidate sequence ends in a dead end"
        detail = f" (last: {self._last_reason})" if self._last_reason else ""
        return SearchOutcome(
            False, reason=f"{why}{detail}; unarranged at the deepest point: {', '.join(names)}", unarranged=names
        )

    def _search(self, ctx: PlanningContext, state: WorldState, cands: CandidateQueue | None, placeable):
        """The actions from `state` to the goal, or None; `cands` and `placeable` (a
        candidate per object that has one): the state's, when the forward check has them."""
        if not state.unarranged:
            return []
        if ctx.expired():
            return None
        if len(state.unarranged) < len(self._deepest.unarranged):
            self._deepest = state
        ctx.stats.dfs_nodes += 1
        if cands is None:
            cands = candidates(ctx, state, PTGraph(ctx, state))
        if self.forward_check and placeable is None:
            placeable = cands.objects_with_candidates()
        if self.max_candidates_per_depth is not None:
            cands = cands[: self.max_candidates_per_depth]
        if not cands:
            self._last_reason = "no push route or prerelocation for " + ", ".join(
                ctx.names[i] for i in state.unarranged
            )
        deferred = []
        for cand in cands:
            if ctx.expired():
                return None
            step, why = realize(ctx, state, cand)
            if step is None:
                self._last_reason = why
                continue
            child = still = None
            if self.forward_check and step.state.unarranged:
                child = candidates(ctx, step.state, PTGraph(ctx, step.state))
                still = child.objects_with_candidates(placeable)
                if (set(placeable) & set(step.state.unarranged)) - set(still):
                    self.deferred += 1
                    deferred.append((step, child, still))
                    continue
            rest = self._search(ctx, step.state, child, still)
            if rest is not None:
                return step.actions + rest
            ctx.stats.backtracks += 1
        for step, child, still in deferred:
            if ctx.expired():
                return None
            rest = self._search(ctx, step.state, child, still)
            if rest is not None:
                return step.actions + rest
            ctx.stats.backtracks += 1
        return None
