"""ReloPush's sequencer: always the cheapest candidate; the first dead end is a failure."""

from __future__ import annotations

from relotamp.interfaces import PlanningContext, SearchOutcome, Sequencer
from relotamp.sequencing import PTGraph, candidates, realize


class GreedySequencer(Sequencer):
    """Cost-ordered, no backtracking (paper's ReloPush baseline)."""

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        state = ctx.start_state
        actions = []
        while state.unarranged:
            if ctx.expired():
                return _fail(ctx, state, "the time budget ran out")
            ctx.stats.dfs_nodes += 1
            cands = candidates(ctx, state, PTGraph(ctx, state))
            if not cands:
                return _fail(ctx, state, "no push route or prerelocation exists for the remaining objects")
            step, why = realize(ctx, state, cands[0])
            if step is None:
                return _fail(ctx, state, f"dead end on the cheapest candidate ({ctx.names[cands[0].obj]}): {why}")
            actions += step.actions
            state = step.state
        return SearchOutcome(True, actions)


def _fail(ctx, state, reason: str) -> SearchOutcome:
    names = [ctx.names[i] for i in state.unarranged]
    return SearchOutcome(False, reason=f"{reason}; unarranged: {', '.join(names)}", unarranged=names)
