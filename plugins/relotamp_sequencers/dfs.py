"""Depth-first sequencing with backtracking (paper §IV-A)."""

from __future__ import annotations

from relotamp.interfaces import PlanningContext, SearchOutcome, Sequencer, WorldState
from relotamp.sequencing import (
    CandidateQueue,
    PrerelocationScreens,
    PTGraph,
    Step,
    candidates,
    realize,
    sealing_placement,
)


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

    `backjump` (off in the paper): at a dead end where objects have no candidate left, find
    the latest placement on the current path whose removal alone would give one of them a
    candidate (`relotamp.sequencing.sealing_placement`), learn "that object before this one", and jump
    back to the depth of that placement at once.  The learned orders defer candidates
    everywhere in the rest of the search (an object is placed late while an object that
    must precede it is still unarranged), and the placement jumped over is retried after
    every other candidate of its depth: again nothing is pruned, and as each jump needs a
    new learned order there are finitely many, so the search stays complete.  Why: the
    forward check only protects objects that have a candidate; an object walled in at the
    start (its neighbours must move first) has none to protect, and the placement that
    seals its goal is often the first one.

    `backjump_past_learned` (on; off reproduces relopush-boss-v4 / relopush-bo-v3): the
    conflict analysis passes over culprits already learned for the stranded object, so that
    an earlier one is found; off, a dead end whose latest culprit is already learned learns
    nothing and does not jump.

    `carry_witnesses` (on; off reproduces relopush-boss-v3 and older, relopush-bo-v2 and
    older): a prerelocation witness of the forward check that passes the exact check in the
    child state also joins the child's candidates (rebuilt there, `CandidateQueue.
    objects_with_candidates`); off, it only counts its object as placeable, and the child
    offers the prerelocations its own optimiser calls find.  Why: an optimiser restarted
    among more obstacles may not find the witness again, which stranded objects that held a
    valid prerelocation.

    `recheck_unplaceable` (on in every preset): the forward check after a realised
    candidate also solves the prerelocations of objects that had no candidate before it, so
    that one which gains a prerelocation there is protected further down.  Off, it solves
    only for the objects it protects now (and an object that gains a route counts as
    before): a cheaper check that protects less.  Nothing is pruned either way; the option
    changes only which candidates are deferred (docs/methods.md has the measurement).

    `prerelocation_screens` (off in the paper): prerelocation problems that cannot succeed
    are not optimised (`relotamp.sequencing.PrerelocationScreens`: the goal pushing pose
    blocked, a failure remembered while nothing moved within its reach).  Both screens skip
    only problems the optimiser would fail, so the search and its plan are unchanged; why:
    the forward check and the candidate queue ask the same problems at every depth, and in
    dense rooms most of them fail.
    """

    def __init__(
        self,
        max_candidates_per_depth: int | None = None,
        forward_check: bool = False,
        backjump: bool = False,
        prerelocation_screens: bool = False,
        backjump_past_learned: bool = True,
        recheck_unplaceable: bool = True,
        carry_witnesses: bool = True,
    ):
        if max_candidates_per_depth is not None and max_candidates_per_depth < 1:
            raise ValueError("max_candidates_per_depth must be >= 1 or None")
        for name, value in (
            ("forward_check", forward_check),
            ("backjump", backjump),
            ("prerelocation_screens", prerelocation_screens),
            ("backjump_past_learned", backjump_past_learned),
            ("recheck_unplaceable", recheck_unplaceable),
            ("carry_witnesses", carry_witnesses),
        ):
            if not isinstance(value, bool):
                raise ValueError(f"{name} must be true or false, got {value!r}")
        self.max_candidates_per_depth = max_candidates_per_depth
        self.forward_check = forward_check
        self.backjump = backjump
        self.prerelocation_screens = prerelocation_screens
        self.backjump_past_learned = backjump_past_learned
        self.recheck_unplaceable = recheck_unplaceable
        self.carry_witnesses = carry_witnesses

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        return _DepthFirstRun(self).run(ctx)


class _DepthFirstRun:
    """One run of the search: the sequencer's options and the state of this run (the
    deepest state reached, the orders learned, the current path)."""

    def __init__(self, options: DepthFirstSequencer):
        self.max_candidates_per_depth = options.max_candidates_per_depth
        self.forward_check = options.forward_check
        self.backjump = options.backjump
        self.prerelocation_screens = options.prerelocation_screens
        self.backjump_past_learned = options.backjump_past_learned
        self.recheck_unplaceable = options.recheck_unplaceable
        self.carry_witnesses = options.carry_witnesses

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        ctx.prerelocation_screens = PrerelocationScreens() if self.prerelocation_screens else None
        self._deepest: WorldState = ctx.start_state
        self._last_reason = ""
        self.deferred = 0  # candidates the forward check put off (for traces)
        self.before: set[tuple[int, int]] = set()  # learned (a, b): place a before b
        self._placed: list[int] = []  # the object placed at each depth of the current path
        self._jump_to: int | None = None  # the depth a backjump is unwinding to
        self._analysed: set[tuple[int, bytes]] = set()
        actions = self._search(ctx, ctx.start_state, None, None)
        if actions is not None:
            return SearchOutcome(True, actions, trace=self._trace())
        names = [ctx.names[i] for i in self._deepest.unarranged]
        why = "the time budget ran out" if ctx.expired() else "every candidate sequence ends in a dead end"
        detail = f" (last: {self._last_reason})" if self._last_reason else ""
        return SearchOutcome(
            False,
            reason=f"{why}{detail}; unarranged at the deepest point: {', '.join(names)}",
            unarranged=names,
            trace=self._trace(),
        )

    def _trace(self) -> dict:
        return {"deferred": self.deferred, "learned_orders": sorted(self.before)}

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
            with ctx.stats.phase("forward_check"):
                placeable = cands.objects_with_candidates()
        if self.max_candidates_per_depth is not None:
            cands = cands[: self.max_candidates_per_depth]
        if not cands:
            self._last_reason = "no push route or prerelocation for " + ", ".join(
                ctx.names[i] for i in state.unarranged
            )
            if self.backjump:
                self._learn(ctx, state)
            return None
        # (object, step, child's candidates, its placeable objects, whether those are still
        # to be finished: the forward check stops at the first protected object lost)
        deferred: list[tuple[int, Step, CandidateQueue | None, dict | None, bool]] = []
        for cand in self._in_learned_order(cands, state):
            if ctx.expired():
                return None
            found = self._realise_and_descend(ctx, state, cand, placeable, deferred)
            if found is not None or self._jump_to is not None:
                return found
        for obj, step, child, still, unfinished in deferred:  # grows while it runs: retried backjump targets
            if ctx.expired():
                return None
            if unfinished:
                with ctx.stats.phase("forward_check"):
                    still = self._placeable_in(child, placeable)
            found = self._descend(ctx, obj, step, child, still, deferred)
            if found is not None or self._jump_to is not None:
                return found
        return None

    def _realise_and_descend(self, ctx, state, cand, placeable, deferred):
        """Realise `cand` and search on from it (or defer it, by the forward check)."""
        step, why = realize(ctx, state, cand)
        if step is None:
            self._last_reason = why
            return None
        child = still = None
        if self.forward_check and step.state.unarranged:
            protected = set(placeable) & set(step.state.unarranged)
            with ctx.stats.phase("forward_check"):
                child = candidates(ctx, step.state, PTGraph(ctx, step.state))
                still = self._placeable_in(child, placeable, stop_at_loss=sorted(protected))
            if protected - set(still):
                self.deferred += 1
                deferred.append((cand.obj, step, child, still, True))
                return None
        return self._descend(ctx, cand.obj, step, child, still, deferred)

    def _placeable_in(self, child: CandidateQueue, placeable: dict, stop_at_loss: list[int] | None = None) -> dict:
        """The forward check of a child: a candidate per object that has one there
        (`CandidateQueue.objects_with_candidates`, with the parent's as witnesses).  With
        `stop_at_loss` it stops at the first of those objects found without one, which
        defers the child; called again on a deferred child before it is searched, it
        finishes the check as if it had not stopped (why: most deferred children are never
        searched, and the rest of their check is most of its optimiser calls)."""
        only = None if self.recheck_unplaceable else set(placeable)
        return child.objects_with_candidates(placeable, only, carry=self.carry_witnesses, stop_at_loss=stop_at_loss)

    def _descend(self, ctx, obj: int, step: Step, child, still, deferred):
        """Search on from a realised step; a backjump aimed at this depth is caught here,
        and the step is queued to be retried after the rest of this depth's candidates."""
        depth = len(self._placed)
        self._placed.append(obj)
        rest = self._search(ctx, step.state, child, still)
        self._placed.pop()
        if rest is not None:
            return step.actions + rest
        ctx.stats.backtracks += 1
        if self._jump_to == depth:
            self._jump_to = None
            deferred.append((obj, step, child, still, False))
        return None

    def _in_learned_order(self, cands: CandidateQueue, state: WorldState):
        """`cands` in their order, but those whose object a learned order puts after a still
        unarranged object last (orders learned while this runs count too)."""
        waiting = []
        for cand in cands:
            if any((a, cand.obj) in self.before for a in state.unarranged):
                waiting.append(cand)
            else:
                yield cand
        yield from waiting

    def _learn(self, ctx: PlanningContext, state: WorldState) -> None:
        """At a dead end: for each stranded object, the latest placement that sealed it; learn
        the orders and jump back to the deepest such placement not already learned."""
        target = None
        for obj in state.unarranged:
            key = (obj, state.key())
            if key in self._analysed:
                continue
            self._analysed.add(key)
            known = frozenset(b for a, b in self.before if a == obj) if self.backjump_past_learned else frozenset()
            culprit = sealing_placement(ctx, state, obj, self._placed, known)
            if culprit is None or (obj, culprit) in self.before:
                continue
            self.before.add((obj, culprit))
            depth = self._placed.index(culprit)
            target = depth if target is None else max(target, depth)
        # a culprit placed by the parent needs no jump: its subtree (this node) is done
        if target is not None and target < len(self._placed) - 1:
            ctx.stats.backjumps += 1
            self._jump_to = target
