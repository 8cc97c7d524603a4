"""Depth-first sequencing with backtracking (paper §IV-A)."""

from __future__ import annotations

from relotamp.interfaces import Sequencer
from relotamp.planner.context import PlanningContext
from relotamp.planner.ptgraph import PTGraph
from relotamp.planner.search import SearchOutcome, candidates, realize
from relotamp.planner.state import WorldState


class DepthFirstSequencer(Sequencer):
    """At each depth: rebuild the PT-graph (incrementally), order every (object, start face,
    goal face) candidate by push cost, take the first one the robot can realise, recurse;
    on a dead end, backtrack to the next candidate.

    `max_candidates_per_depth` bounds the branching (None = all, as in the paper).
    """

    def __init__(self, max_candidates_per_depth: int | None = None):
        if max_candidates_per_depth is not None and max_candidates_per_depth < 1:
            raise ValueError("max_candidates_per_depth must be >= 1 or None")
        self.max_candidates_per_depth = max_candidates_per_depth

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        self._deepest: WorldState = ctx.start_state
        self._last_reason = ""
        actions = self._search(ctx, ctx.start_state)
        if actions is not None:
            return SearchOutcome(True, actions)
        names = [ctx.names[i] for i in self._deepest.unarranged]
        why = "the time budget ran out" if ctx.expired() else "every candidate sequence ends in a dead end"
        detail = f" (last: {self._last_reason})" if self._last_reason else ""
        return SearchOutcome(
            False, reason=f"{why}{detail}; unarranged at the deepest point: {', '.join(names)}", unarranged=names
        )

    def _search(self, ctx: PlanningContext, state: WorldState):
        if not state.unarranged:
            return []
        if ctx.expired():
            return None
        if len(state.unarranged) < len(self._deepest.unarranged):
            self._deepest = state
        ctx.stats.dfs_nodes += 1
        cands = candidates(ctx, state, PTGraph(ctx, state))
        if self.max_candidates_per_depth is not None:
            cands = cands[: self.max_candidates_per_depth]
        if not cands:
            self._last_reason = "no push route or prerelocation for " + ", ".join(
                ctx.names[i] for i in state.unarranged
            )
        for cand in cands:
            if ctx.expired():
                return None
            step, why = realize(ctx, state, cand)
            if step is None:
                self._last_reason = why
                continue
            rest = self._search(ctx, step.state)
            if rest is not None:
                return step.actions + rest
            ctx.stats.backtracks += 1
        return None
