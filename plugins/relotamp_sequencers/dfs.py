"""Depth-first sequencing with backtracking (paper §IV-A)."""

from __future__ import annotations

from relotamp.interfaces import Sequencer
from relotamp.planner.context import PlanningContext
from relotamp.planner.ptgraph import PTGraph
from relotamp.planner.search import Candidate, CandidateQueue, SearchOutcome, candidates, realize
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

    `restart_backtracks` (None, off in the paper): restarts with learned priorities.  Every
    dead end (a state in which no unarranged object has a route or a prerelocation)
    counts its objects as stranded; from then on, each state tries the candidates of its
    stranded objects first (cheapest first among them), then the others in cost order.
    After `restart_backtracks` backtracks the search restarts from the start with these
    priorities and twice the allowance.  Why: the choice that strands an object is
    usually made near the root (it fills a goal next to the stranded object's), while
    chronological backtracking spends the budget permuting the last few choices; placing
    the stranded object early avoids that choice.  Nothing is pruned and the allowance
    grows geometrically, so the search stays complete; a search without dead ends is
    exactly the plain one.  Within a restart the memoised PT-graph edges, transits and
    optimisations make the repeated prefix cheap.
    """

    def __init__(
        self,
        max_candidates_per_depth: int | None = None,
        forward_check: bool = False,
        restart_backtracks: int | None = None,
    ):
        if max_candidates_per_depth is not None and max_candidates_per_depth < 1:
            raise ValueError("max_candidates_per_depth must be >= 1 or None")
        if not isinstance(forward_check, bool):
            raise ValueError(f"forward_check must be true or false, got {forward_check!r}")
        if restart_backtracks is not None and (
            isinstance(restart_backtracks, bool) or not isinstance(restart_backtracks, int) or restart_backtracks < 1
        ):
            raise ValueError(f"restart_backtracks must be a positive integer or null, got {restart_backtracks!r}")
        self.max_candidates_per_depth = max_candidates_per_depth
        self.forward_check = forward_check
        self.restart_backtracks = restart_backtracks

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        self._deepest: WorldState = ctx.start_state
        self._last_reason = ""
        self.deferred = 0  # candidates the forward check put off (for traces)
        self._stuck: dict[int, int] = {}  # object -> dead ends it was left at without a candidate
        limit = self.restart_backtracks
        while True:
            self._limit = limit
            self._since_restart = 0
            try:
                actions = self._search(ctx, ctx.start_state, None, None)
            except _Restart:
                ctx.stats.restarts += 1
                limit *= 2  # geometric: the last restart is a complete search
                continue
            break
        if actions is not None:
            return SearchOutcome(True, actions)
        names = [ctx.names[i] for i in self._deepest.unarranged]
        why = "the time budget ran out" if ctx.expired() else "every candidate sequence ends in a dead end"
        detail = f" (last: {self._last_reason})" if self._last_reason else ""
        return SearchOutcome(
            False, reason=f"{why}{detail}; unarranged at the deepest point: {', '.join(names)}", unarranged=names
        )

    def _backtrack(self, ctx: PlanningContext) -> None:
        ctx.stats.backtracks += 1
        self._since_restart += 1
        if self._limit is not None and self._since_restart > self._limit:
            raise _Restart

    def _ordered(self, ctx: PlanningContext, state: WorldState, cands):
        """The candidates of `state` to try: those of objects left stranded at earlier dead
        ends first (cheapest first among them), then the rest in cost order."""
        first = {j for j in state.unarranged if j in self._stuck}
        if not first:
            yield from cands
            return
        tried = set()
        cap = self.max_candidates_per_depth
        for cand in candidates(ctx, state, PTGraph(ctx, state), objects=first):
            if cap is not None and len(tried) >= cap:
                return
            tried.add(_identity(cand))
            yield cand
        for cand in cands:
            if _identity(cand) not in tried:
                yield cand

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
            if self.restart_backtracks is not None:
                for j in state.unarranged:
                    self._stuck[j] = self._stuck.get(j, 0) + 1
            return None
        deferred = []
        for cand in self._ordered(ctx, state, cands) if self.restart_backtracks is not None else cands:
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
            self._backtrack(ctx)
        for step, child, still in deferred:
            if ctx.expired():
                return None
            rest = self._search(ctx, step.state, child, still)
            if rest is not None:
                return step.actions + rest
            self._backtrack(ctx)
        return None


class _Restart(Exception):
    """Raised through the search when a restart's backtrack allowance is used up."""


def _identity(cand: Candidate) -> tuple:
    """Which rearrangement a candidate is (the same in a queue of the state's objects and
    in the full queue): object, faces, kind, cost."""
    return (cand.obj, cand.start_face, cand.goal_face, cand.route is not None, round(cand.cost, 9))
