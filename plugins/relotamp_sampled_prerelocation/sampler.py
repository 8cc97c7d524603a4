"""Prerelocation by sampling (paper §IV-B; ReloPush and ReloPush-B).

Candidate poses o_pre lie along the object's push axes (each face's push direction) at
map-resolution steps, orientation unchanged.  P1 pushes the object from its start face to
o_pre; the robot leaves contact and transits to another face; P2 pushes it to the goal.
`rule="nearest"` (ReloPush) takes the feasible candidate nearest to the object,
`rule="best"` (ReloPush-B) the one with the lowest L(P1) + L(P2).  A candidate counts as
feasible when both pushes are collision-free; the planner then plans the transit between
the two contacts and falls back to the next candidates (`max_alternatives`) when it fails.
The feasibility rules are `relotamp.prerelocation_toolkit`, shared with the
optimisation-based optimisers.
"""

from __future__ import annotations

import time

import numpy as np

from relotamp.interfaces import (
    PlanningContext,
    PrerelocationOptimizer,
    PrerelocationProblem,
    PrerelocationResult,
    PrerelocationStatus,
    WorldState,
)
from relotamp.prerelocation_toolkit import arrival_pushes, axis_poses, departure_pushes, departures_approachable


class AxisSampledPrerelocation(PrerelocationOptimizer):
    def __init__(
        self, rule: str = "best", max_distance: float = 2.0, step: float | None = None, max_alternatives: int = 6
    ):
        if rule not in ("nearest", "best"):
            raise ValueError(f"rule must be 'nearest' or 'best', got {rule!r}")
        if max_distance <= 0 or (step is not None and step <= 0) or max_alternatives < 1:
            raise ValueError("max_distance, step and max_alternatives must be positive")
        self.rule = rule
        self.max_distance = max_distance
        self.step = step
        self.max_alternatives = max_alternatives

    def candidate_poses(self, ctx: PlanningContext, state: WorldState, obj: int) -> tuple[np.ndarray, np.ndarray]:
        """(C, 3) candidate object poses along the push axes and their distances (C,)."""
        return axis_poses(ctx, state, obj, self.max_distance, self.step)

    def _tables(self, ctx: PlanningContext, state: WorldState, obj: int):
        """Every P1 (start face k -> o_pre) and P2 (face b at o_pre -> goal face l) push for
        one object, computed once per world state and shared by its (k, l) problems (the
        last ones are kept in the run's state, `ctx.run_state`)."""
        memo = ctx.run_state(self, dict)
        key = (state.key(), obj)
        if memo.get("key") == key:
            return memo["tables"]
        from relotamp.geometry import polygons_overlap

        poses, dist = self.candidate_poses(ctx, state, obj)
        verts = np.stack([ctx.vertices_at(obj, p) for p in poses])
        others = [i for i in range(len(ctx.names)) if i != obj]
        fits = ctx.fits_room(verts)  # walls, boundary and fixed obstacles
        if others:
            fits &= ~polygons_overlap(verts, ctx.obstacle_vertices(state)[others], ctx.margin).any(axis=1)
        poses, dist = poses[fits], dist[fits]
        C, K = len(poses), ctx.polygons[obj].num_faces
        tables = None
        if C:
            at_pre = np.stack([ctx.pushing_poses(obj, p) for p in poses])  # (C, K, 3)
            kk = np.repeat(np.arange(K), C)
            cc = np.tile(np.arange(C), K)
            p1 = arrival_pushes(ctx, state, obj, at_pre[cc, kk], kk)
            bb, ll, c2 = (a.ravel() for a in np.meshgrid(np.arange(K), np.arange(K), np.arange(C), indexing="ij"))
            p2 = departure_pushes(ctx, state, obj, at_pre[c2, bb], bb, ll)
            depart_ok = departures_approachable(ctx, state, obj, at_pre.reshape(-1, 3)).reshape(C, K)
            tables = (
                poses,
                dist,
                depart_ok,
                p1.free().reshape(K, C),
                p1.length.reshape(K, C),
                p1.word.reshape(K, C),
                p1.segments.reshape(K, C, 3),
                p2.free().reshape(K, K, C),
                p2.length.reshape(K, K, C),
                p2.word.reshape(K, K, C),
                p2.segments.reshape(K, K, C, 3),
            )
        memo["key"], memo["tables"] = key, tables
        return tables

    def solve(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float
    ) -> PrerelocationResult:
        t0 = time.monotonic()
        j, k, g = problem.obj, problem.start_face, problem.goal_face
        tables = self._tables(ctx, state, j)
        if tables is None:
            return self._fail("no free pose along the push axes", t0)
        poses, dist, depart_ok, free1, len1, word1, seg1, free2, len2, word2, seg2 = tables
        pairs = set(ctx.goal_face_pairs(j))
        best = []
        for b in range(ctx.polygons[j].num_faces):
            if b == k or (b, g) not in pairs:
                continue
            ok = free1[k] & free2[b, g] & depart_ok[:, b]
            for i in np.nonzero(ok)[0].tolist():
                best.append((float(len1[k, i] + len2[b, g, i]), float(dist[i]), b, i))
        if not best:
            return self._fail("no sampled prerelocation gives two feasible pushes", t0)
        rank = (lambda c: (c[1], c[0], c[2], c[3])) if self.rule == "nearest" else (lambda c: (c[0], c[1], c[2], c[3]))
        order = sorted(best, key=rank)[: self.max_alternatives]
        stats = {
            "optimizer": f"sampled-{self.rule}",
            "candidates": len(best),
            "cost": order[0][0],
            "wall_time": time.monotonic() - t0,
        }
        results = [
            PrerelocationResult(
                True,
                o_pre=poses[i],
                departure_face=b,
                p1=(int(word1[k, i]), seg1[k, i]),
                p2=(int(word2[b, g, i]), seg2[b, g, i]),
                cost=cost,
                stats=stats,
            )
            for cost, _, b, i in order
        ]
        return PrerelocationResult.ranked(results, stats)

    def _fail(self, reason: str, t0: float) -> PrerelocationResult:
        return PrerelocationResult(
            False,
            reason=reason,
            stats={"optimizer": f"sampled-{self.rule}", "status": reason, "wall_time": time.monotonic() - t0},
            status=PrerelocationStatus.NO_PRERELOCATION,
        )
