"""plRS-Push (Krontiris & Bekris 2015, restricted to pushing).

Object orders are tried in a seeded random order; in each order every object is pushed
straight (one Dubins push) to its goal, and the objects in its way are first pushed to
buffer poses by the clearing strategy.  The first order that succeeds wins.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from relotamp.interfaces import PlanningContext, SearchOutcome, Sequencer, WorldState
from relotamp.sequencing import Candidate, GraphPath, realize


class PlrsSequencer(Sequencer):
    """`max_orders` bounds how many object orders are tried (None = until the budget)."""

    def __init__(self, max_orders: int | None = None):
        if max_orders is not None and max_orders < 1:
            raise ValueError("max_orders must be >= 1 or None")
        self.max_orders = max_orders

    def run(self, ctx: PlanningContext) -> SearchOutcome:
        rng = np.random.default_rng(ctx.seed)
        m = len(ctx.names)
        total = math.factorial(m)
        tried: set[tuple[int, ...]] = set()
        last = ""
        limit = self.max_orders or total
        for n in itertools.count():
            if n >= min(limit, total) or ctx.expired():
                break
            order = tuple(int(i) for i in rng.permutation(m))
            while order in tried and len(tried) < total:
                order = tuple(int(i) for i in rng.permutation(m))
            tried.add(order)
            ctx.stats.dfs_nodes += 1
            actions, why = self._try_order(ctx, order)
            if actions is not None:
                return SearchOutcome(True, actions)
            last = why
            ctx.stats.backtracks += 1
        why = "the time budget ran out" if ctx.expired() else f"all {len(tried)} object orders tried failed"
        return SearchOutcome(False, reason=f"{why} (last: {last})", unarranged=list(ctx.names))

    def _try_order(self, ctx: PlanningContext, order):
        state = ctx.start_state
        actions = []
        for j in order:
            if ctx.expired():
                return None, "the time budget ran out"
            if state.arranged[j]:
                continue
            cand = self._direct(ctx, state, j)
            if cand is None:
                return None, f"no direct push of {ctx.names[j]} to its goal"
            step, why = realize(ctx, state, cand)
            if step is None:
                return None, why
            actions += step.actions
            state = step.state
        return actions, ""

    def _direct(self, ctx: PlanningContext, state: WorldState, j: int) -> Candidate | None:
        """Cheapest single Dubins push to the goal that stays in the room; the unarranged
        objects it hits become blockers."""
        best = None
        starts = ctx.pushing_poses(j, state.poses[j])
        goals = ctx.pushing_poses(j, ctx.goal_poses[j])
        pairs = ctx.goal_face_pairs(j)
        Xa = np.array([starts[k] for k, _ in pairs])
        Xb = np.array([goals[g] for _, g in pairs])
        batch = ctx.primitive.shortest(Xa, Xb, ctx.rho_push)
        samples = ctx.primitive.sample_batch(Xa, batch.word, batch.segments, ctx.rho_push, ctx.graph_spacing)
        for n in np.argsort(batch.length, kind="stable"):
            k, g = pairs[n]
            inside, blocked = ctx.sweep(samples[n : n + 1], state, j, k)
            if not inside[0]:
                continue
            hits = tuple(int(b) for b in np.nonzero(blocked[0])[0])
            if any(state.arranged[b] for b in hits):
                continue
            route = GraphPath(
                j, k, g, float(batch.length[n]), ((starts[k], int(batch.word[n]), batch.segments[n]),), hits
            )
            best = Candidate(j, k, g, float(batch.length[n]), route=route)
            break
        return best
