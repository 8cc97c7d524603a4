"""Candidates: the rearrangements a sequencer may take next, cheapest first.

A candidate is one rearrangement of one object (start face, goal face) by a PT-graph route
or by a prerelocation.  `candidates` lists them for a world state as a `CandidateQueue`,
which solves prerelocation problems lazily, in cost order, through the configured
optimiser (`solve_prerelocation`: screens, capped solves, records and statistics).
"""

from __future__ import annotations

import dataclasses
import heapq
from dataclasses import dataclass

import numpy as np

from relotamp.interfaces import PrerelocationProblem, PrerelocationResult
from relotamp.interfaces.state import WorldState
from relotamp.planner import guard
from relotamp.planner.context import PlanningContext, timed
from relotamp.planner.prerelocation_bounds import prerelocation_lower_bound
from relotamp.planner.prerelocation_checks import arrival_pushes, departure_pushes, departures_approachable
from relotamp.planner.ptgraph import GraphPath, PTGraph
from relotamp.planner.records import optimizer_record


@dataclass(frozen=True)
class Candidate:
    obj: int
    start_face: int
    goal_face: int
    cost: float
    route: GraphPath | None = None
    prerelocation: PrerelocationResult | None = None

    def sort_key(self) -> tuple:
        return (round(self.cost, 9), self.obj, self.start_face, self.goal_face)


@timed("candidates")
def candidates(
    ctx: PlanningContext, state: WorldState, graph: PTGraph, with_prerelocation: bool = True
) -> CandidateQueue:
    """Every (object, start face, goal face) rearrangement, cheapest first.  Start faces
    whose pushing pose has no room behind it for the robot to drive in are left out.

    Prerelocations are solved lazily (`CandidateQueue`): in the same order as if all were
    solved first, but each only when a sequencer's iteration reaches its lower bound."""
    ready: list[Candidate] = []
    pending: list[tuple[float, PrerelocationProblem]] = []
    for j in state.unarranged:
        # a start face counts only if the robot can drive into its pushing pose (or is there)
        reachable = reachable_start_faces(ctx, state, j)
        pairs = [(k, g) for k, g in ctx.goal_face_pairs(j) if reachable[k]]
        routed = set()
        routes_by_face = {k: graph.routes_from(j, k) for k in sorted({k for k, _ in pairs})}
        if not pairs:
            continue
        for k, l_face in pairs:
            route = routes_by_face[k].get(l_face)
            if route is not None:
                ready.append(Candidate(j, k, l_face, route.cost, route=route))
                routed.add((k, l_face))
        if with_prerelocation and ctx.prerelocation is not None:
            # the paper: a prerelocation wherever the direct (k, l) push is infeasible
            pending += prerelocation_problems(ctx, state, j, [p for p in pairs if p not in routed])
    return CandidateQueue(ctx, state, ready, pending)


def prerelocation_problems(
    ctx: PlanningContext, state: WorldState, j: int, pairs
) -> list[tuple[float, PrerelocationProblem]]:
    """The prerelocation problems of object j's (start face, goal face) pairs, each with a
    lower bound on the cost of any prerelocation that solves it (`prerelocation_lower_bound`);
    problems that no departure face can finish are left out."""
    start_poses = ctx.pushing_poses(j, state.poses[j])
    goal_poses = ctx.pushing_poses(j, ctx.goal_poses[j])
    goal_pairs = ctx.goal_face_pairs(j)
    out = []
    for k, l_face in pairs:
        problem = PrerelocationProblem(j, k, l_face, start_poses[k], goal_poses[l_face])
        bound = prerelocation_lower_bound(ctx, problem, goal_pairs)
        if np.isfinite(bound):
            out.append((bound, problem))
    return out


@dataclass(frozen=True)
class Capped:
    """`solve_prerelocation` with a cap found nothing within it; a full solve may still."""

    problem: PrerelocationProblem


def solve_prerelocation(
    ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, cap: float = float("inf")
) -> Candidate | Capped | None:
    """Ask the optimiser for one problem, record its statistics; the candidate or None.
    With a finite `cap` (m) the optimiser may answer only "nothing within the cap"
    (`PrerelocationOptimizer.solve_below`; `Capped`).  With `ctx.prerelocation_screens` (a
    sequencer's option), problems a screen knows to fail are not solved, and failures that
    report their reach are remembered."""
    screens = ctx.prerelocation_screens
    if screens is not None:
        with ctx.stats.phase("screens"):
            known = screens.known_failure(ctx, state, problem, cap)
        if known is not None:
            return Capped(problem) if np.isfinite(known.within) else None
    entry = ctx.component_entries.get("optimizer")
    with ctx.stats.phase("optimizer") as ph:
        below = getattr(ctx.prerelocation, "solve_below", None)  # optimisers that predate it lack it
        if np.isfinite(cap) and below is not None:
            call = "solve_below()"
            with guard.component_call(entry, "optimizer", call, others=ctx.component_entries.values()):
                result = below(ctx, state, problem, ctx.component_deadline(), cap)
        else:
            call = "solve()"
            with guard.component_call(entry, "optimizer", call, others=ctx.component_entries.values()):
                result = ctx.prerelocation.solve(ctx, state, problem, ctx.component_deadline())
    wrong = guard.prerelocation_problem(result, ctx.bounds, len(ctx.polygons[problem.obj].vertices))
    if wrong is not None:
        raise guard.bad_result(entry, "optimizer", call, wrong)
    ctx.stats.optimizer_calls += 1
    ctx.stats.optimizer_time += ph.wall
    j, k, l_face = problem.obj, problem.start_face, problem.goal_face
    record = optimizer_record(ctx, problem, result)
    ctx.optimizer_records.append(record)
    ctx.stats.count_optimizer(record["optimizer"], record, result.success, ph)
    if not result.success:
        if screens is not None:
            screens.remember(state, problem, result, cap)
        return Capped(problem) if result.capped else None
    return Candidate(j, k, l_face, result.cost, prerelocation=result)


def _pushes_in(ctx: PlanningContext, state: WorldState, cand: Candidate):
    """P1 and P2 of a prerelocation candidate found in an earlier state, swept again in
    `state` (P1 from where the object is now, which clearing may have changed), when both
    are free and the departure face approachable; else None."""
    pre, j, k, g = cand.prerelocation, cand.obj, cand.start_face, cand.goal_face
    at = ctx.pushing_poses(j, np.asarray(pre.o_pre, dtype=float))
    b = pre.departure_face
    p1 = arrival_pushes(ctx, state, j, at[k][None], np.array([k]))
    p2 = departure_pushes(ctx, state, j, at[b][None], np.array([b]), np.array([g]))
    if not (p1.free()[0] and p2.free()[0]):
        return None
    if not departures_approachable(ctx, state, j, at[b][None])[0]:
        return None
    return p1, p2


def carried_over(ctx: PlanningContext, state: WorldState, cand: Candidate) -> Candidate | None:
    """A prerelocation candidate found in an earlier state, checked exactly again in `state`
    and rebuilt there: P1 from where the object is now (clearing may have moved it), both
    pushes free, the start and departure faces approachable; None when any check fails."""
    if not reachable_start_faces(ctx, state, cand.obj)[cand.start_face]:
        return None
    pushes = _pushes_in(ctx, state, cand)
    if pushes is None:
        return None
    p1, p2 = pushes
    cost = float(p1.length[0] + p2.length[0])
    if not np.isfinite(cost):
        return None
    rebuilt = dataclasses.replace(
        cand.prerelocation,
        p1=(int(p1.word[0]), p1.segments[0]),
        p2=(int(p2.word[0]), p2.segments[0]),
        cost=cost,
        stats={},  # its optimisation was recorded where it ran
        alternatives=(),
    )
    return dataclasses.replace(cand, cost=cost, prerelocation=rebuilt)


def still_free(ctx: PlanningContext, state: WorldState, cand: Candidate) -> bool:
    """Does a prerelocation candidate found in an earlier state pass the exact check in
    `state` (both pushes free, P1 from where the object is now; the departure face
    approachable)?  The forward check's test before witnesses were carried over
    (`carried_over` also tests the start face and finite lengths, and rebuilds the
    candidate); kept for `objects_with_candidates(carry=False)`, which older presets use."""
    return _pushes_in(ctx, state, cand) is not None


def reachable_start_faces(ctx: PlanningContext, state: WorldState, j: int) -> np.ndarray:
    """(K,) can the robot drive into the pushing pose of each face of object j (or is it there)?"""
    starts = ctx.pushing_poses(j, state.poses[j])
    return ctx.approachable(starts, state) | (np.abs(starts - state.robot).max(axis=1) < 1e-9)


def prerelocation_candidates(ctx: PlanningContext, state: WorldState, j: int, pairs) -> list[Candidate]:
    """Solve every prerelocation problem of object j's pairs now (the eager form)."""
    out = []
    for _, problem in prerelocation_problems(ctx, state, j, pairs):
        if ctx.expired():
            break
        cand = solve_prerelocation(ctx, state, problem)
        if cand is not None:
            out.append(cand)
    return out


class CandidateQueue:
    """The candidates of one world state, cheapest first, with prerelocations solved lazily.

    A sequencer consumes candidates in cost order and usually stops at the first it can
    realise, so most prerelocation problems need never be optimised.  Each pending problem
    waits in a heap under its lower bound; when it reaches the top it is solved and
    re-inserted under its cost (or dropped on failure); when a candidate is already waiting,
    the optimiser is asked only for one that beats it (`solve_below`), and a problem that
    has none waits again just after that candidate, to be solved in full there.  A candidate is handed out only when
    no pending bound is below it, so the order is exactly that of solving everything first
    and sorting by `Candidate.sort_key` (a pending entry sorts before a candidate of equal
    rounded cost).  Supports iteration, indexing, slicing from the front, `bool` and `len`
    (which solves everything)."""

    def __init__(
        self,
        ctx: PlanningContext,
        state: WorldState,
        ready: list[Candidate],
        pending: list[tuple[float, PrerelocationProblem]],
        limit: int | None = None,
        _shared: dict | None = None,
    ):
        self._limit = limit
        if _shared is None:
            heap: list[tuple] = [(*_key(c.cost, 0), c.obj, c.start_face, c.goal_face, c) for c in ready]
            heap += [(*_key(b, -1), p.obj, p.start_face, p.goal_face, p) for b, p in pending]
            heapq.heapify(heap)
            _shared = {"ctx": ctx, "state": state, "heap": heap, "out": [], "full": set()}
        self._shared = _shared

    def _fill(self, n: float) -> None:
        """Hand out candidates until `n` are out (or none is left)."""
        sh = self._shared
        ctx, heap, out = sh["ctx"], sh["heap"], sh["out"]
        if self._limit is not None:
            n = min(n, self._limit)
        while len(out) < n and heap:
            entry = heapq.heappop(heap)
            item = entry[-1]
            if isinstance(item, Candidate):
                out.append(item)
                continue
            if ctx.expired():  # as the eager form: no new optimisation past the deadline
                continue
            # a waiting candidate it must beat: the optimiser may stop at "nothing that
            # cheap" (its answer then costs more than the cap); the problem waits after the
            # candidates of that cost (kind 2), to be solved in full there
            cap = float("inf") if id(item) in sh["full"] else _cheapest_ready(heap)
            cand = solve_prerelocation(ctx, sh["state"], item, cap)
            if isinstance(cand, Capped):
                sh["full"].add(id(item))
                heapq.heappush(heap, (*_key(cap, 2), item.obj, item.start_face, item.goal_face, item))
            elif cand is not None:
                heapq.heappush(heap, (*_key(cand.cost, 0), cand.obj, cand.start_face, cand.goal_face, cand))

    def objects_with_candidates(
        self,
        witnesses: dict[int, Candidate] | None = None,
        solve_only: set[int] | None = None,
        carry: bool = True,
        stop_at_loss: list[int] | None = None,
    ) -> dict[int, Candidate]:
        """A candidate for each object that has one: a route, else a prerelocation.

        `witnesses` (an object's candidate in a state before this one, e.g. the parent's)
        spare most solves: a prerelocation witness of an object without a route counts when
        it passes the exact check here (`carried_over`), and joins the queue.  Otherwise the
        object's prerelocation problems are solved in the order of their bounds until one
        succeeds; each solved problem takes its place in the queue as in `_fill`, so the
        queue's order is unchanged.  Past the deadline an unsolved object counts, with no
        candidate to show (None): unknown is not dead.  `solve_only`: prerelocations are
        solved only for these objects; another object without a route is left out.
        `carry=False` (the forward check before relopush-bo-v3 / relopush-boss-v4): a
        witness counts when its pushes and departure face still pass (`still_free`, the
        check as it was then) and is passed on as it was found, but it does not join the
        queue: this state's candidates are its routes and its own solved problems only.
        `stop_at_loss` (the objects whose loss defers a candidate): they are checked first,
        in that order, and the check stops at the first of them left without a candidate;
        the objects not reached are then missing from the answer.  Calling again finishes
        the check with the same answer as one uninterrupted call (what was solved stays
        solved in the queue)."""
        sh = self._shared
        ctx, state, heap = sh["ctx"], sh["state"], sh["heap"]
        have: dict[int, Candidate] = {}
        for c in [*sh["out"], *(e[-1] for e in heap if isinstance(e[-1], Candidate))]:
            if c.obj not in have or c.route is not None:
                have[c.obj] = c
        pending: dict[int, list[tuple]] = {}
        for entry in heap:
            obj = entry[-1].obj
            if isinstance(entry[-1], Candidate) or obj in have or (solve_only is not None and obj not in solve_only):
                continue
            pending.setdefault(obj, []).append(entry)
        done: set[int] = set()  # ids of the pending entries solved here
        first = {o: i for i, o in enumerate(stop_at_loss or ())}
        if any(o not in have and o not in pending for o in first):
            return have  # lost already: no route and nothing to solve
        for obj in sorted(pending, key=lambda o: (first.get(o, len(first)), o)):
            w = (witnesses or {}).get(obj)
            if w is not None and w.prerelocation is not None and not carry:
                if still_free(ctx, state, w):
                    have[obj] = w
                    continue
                w = None
            w = None if w is None or w.prerelocation is None else carried_over(ctx, state, w)
            if w is not None:
                # the witness is a candidate here too: an optimiser started afresh among
                # more obstacles may not find it again (a sampler would).  Kind 1 sorts it
                # after a fresh solve of equal cost, and keeps heap entries distinct.
                heapq.heappush(heap, (*_key(w.cost, 1), w.obj, w.start_face, w.goal_face, w))
                have[obj] = w
                continue
            for entry in sorted(pending[obj], key=lambda e: e[:-1]):
                if ctx.expired():
                    have[obj] = None
                    break
                done.add(id(entry))
                cand = solve_prerelocation(ctx, state, entry[-1])
                if cand is not None:
                    heap.append((*_key(cand.cost, 0), cand.obj, cand.start_face, cand.goal_face, cand))
                    have[obj] = cand
                    break
            if obj in first and obj not in have:
                break  # a protected object is lost: the caller defers, the rest can wait
        if done:
            heap[:] = [e for e in heap if id(e) not in done]
            heapq.heapify(heap)
        return have

    def _count(self) -> int:
        out = len(self._shared["out"])
        return out if self._limit is None else min(out, self._limit)

    def __iter__(self):
        i = 0
        while True:
            self._fill(i + 1)
            if i >= self._count():
                return
            yield self._shared["out"][i]
            i += 1

    def __getitem__(self, index):
        if isinstance(index, slice):
            if index.start not in (None, 0) or index.step not in (None, 1) or (index.stop or 0) < 0:
                return list(self)[index]
            limit = index.stop if self._limit is None or index.stop is None else min(index.stop, self._limit)
            return CandidateQueue(self._shared["ctx"], self._shared["state"], [], [], limit, self._shared)
        if index < 0:
            return list(self)[index]
        self._fill(index + 1)
        if index >= self._count():
            raise IndexError("candidate index out of range")
        return self._shared["out"][index]

    def __bool__(self) -> bool:
        self._fill(1)
        return self._count() > 0

    def __len__(self) -> int:
        self._fill(float("inf"))
        return self._count()


def _cheapest_ready(heap: list[tuple]) -> float:
    """The cost of the cheapest candidate in the heap (inf when none)."""
    return min((e[0] for e in heap if isinstance(e[-1], Candidate)), default=float("inf"))


def _key(cost: float, kind: int) -> tuple[float, int]:
    """Heap key: rounded cost as `Candidate.sort_key`, pending bounds (-1) before candidates (0),
    those before carried-over witnesses (1), and those before problems known to cost more (2)."""
    return (round(float(cost), 9), kind)
