"""A sequencer written outside relotamp, on the public toolkit only (docs/plugins.md).

Cheapest-first like ReloPush, but it takes the cheapest candidate of the object that has
the fewest candidates left ("most constrained first"), and never backtracks.
"""

from collections import Counter

from relotamp.interfaces import PlanningContext, SearchOutcome, Sequencer
from relotamp.sequencing import PTGraph, candidates, realize


class MostConstrainedFirst(Sequencer):
    def __init__(self, max_tries: int = 20):
        self.max_tries = max_tries  # candidates tried per step before giving up

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        state, actions = ctx.start_state, []
        while state.unarranged:
            if ctx.expired():
                return SearchOutcome(
                    False, actions, "the time budget ran out", [ctx.names[i] for i in state.unarranged]
                )
            queue = candidates(ctx, state, PTGraph(ctx, state))
            tried = queue[: self.max_tries]
            per_object = Counter(c.obj for c in tried)
            for cand in sorted(tried, key=lambda c: (per_object[c.obj], c.sort_key())):
                step, _why = realize(ctx, state, cand)
                if step is not None:
                    actions += step.actions
                    state = step.state
                    break
            else:
                names = [ctx.names[i] for i in state.unarranged]
                why = "the time budget ran out" if ctx.expired() else "no candidate can be realised for"
                return SearchOutcome(False, actions, f"{why}; unarranged: {', '.join(names)}", names)
        return SearchOutcome(True, actions)
