"""Prerelocation by sampling (paper §IV-B; ReloPush and ReloPush-B).

Candidate poses o_pre lie along the object's push axes (each face's push direction) at
map-resolution steps, orientation unchanged.  P1 pushes the object from its start face to
o_pre; the robot leaves contact and transits to another face; P2 pushes it to the goal.
`rule="nearest"` (ReloPush) takes the feasible candidate nearest to the object,
`rule="best"` (ReloPush-B) the one with the lowest L(P1) + L(P2).  A candidate counts as
feasible when both pushes are collision-free; the planner then plans the transit between
the two contacts and falls back to the next candidates (`max_alternatives`) when it fails.
"""

from __future__ import annotations

import time

import numpy as np

from relotamp.interfaces import PrerelocationOptimizer, PrerelocationProblem, PrerelocationResult
from relotamp.planner.context import PlanningContext
from relotamp.planner.push_paths import evaluate_pushes
from relotamp.planner.state import WorldState


class AxisSampledPrerelocation(PrerelocationOptimizer):
    def __init__(self, rule: str = "best", max_distance: float = 2.0, step: float | None = None, max_alternatives: int = 6):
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
        step = self.step or ctx.resolution
        t = np.arange(1, int(round(self.max_distance / step)) + 1) * step
        headings = ctx.pushing_poses(obj, state.poses[obj])[:, 2]
        dirs = np.stack([np.cos(headings), np.sin(headings)], -1)  # (K, 2) push directions
        poses = np.repeat(state.poses[obj][None, None], len(dirs), 0).repeat(len(t), 1)
        poses[..., :2] += dirs[:, None, :] * t[None, :, None]
        return poses.reshape(-1, 3), np.tile(t, len(dirs))

    def solve(self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float) -> PrerelocationResult:
        t0 = time.monotonic()
        j, k = problem.obj, problem.start_face
        poses, dist = self.candidate_poses(ctx, state, j)
        # the object must fit at o_pre: inside the room and clear of every other object
        verts = np.stack([ctx.vertices_at(j, p) for p in poses])
        from relotamp.geometry import polygons_inside_rect, polygons_overlap

        others = [i for i in range(len(ctx.names)) if i != j]
        fits = polygons_inside_rect(verts, ctx.bounds, ctx.margin)
        if others:
            fits &= ~polygons_overlap(verts, ctx.obstacle_vertices(state)[others], ctx.margin).any(axis=1)
        poses, dist = poses[fits], dist[fits]
        K = ctx.polygons[j].num_faces
        if len(poses) == 0:
            return self._fail("no free pose along the push axes", t0)
        # P1: start face k to arrival at o_pre on the same face
        arrive = np.stack([ctx.pushing_poses(j, p)[k] for p in poses])
        p1 = evaluate_pushes(ctx, np.repeat(problem.start_pose[None], len(poses), 0), arrive, state, np.full(len(poses), j), np.full(len(poses), k))
        ok1 = p1.free()
        # P2: every other departure face b whose push ends at the goal on goal face l
        pairs = {(kk, ll) for kk, ll in ctx.goal_face_pairs(j)}
        faces = [b for b in range(K) if b != k and (b, problem.goal_face) in pairs]
        best = []
        for b in faces:
            sel = np.nonzero(ok1)[0]
            if sel.size == 0:
                break
            depart = np.stack([ctx.pushing_poses(j, poses[i])[b] for i in sel])
            # P2 is swept with the object carried, so the object's own pose does not matter
            p2 = evaluate_pushes(ctx, depart, np.repeat(problem.goal_pose[None], len(sel), 0), state, np.full(len(sel), j), np.full(len(sel), b))
            free2 = p2.free()
            for n, i in enumerate(sel.tolist()):
                if free2[n]:
                    best.append((float(p1.length[i] + p2.length[n]), float(dist[i]), b, i, n, p2))
        if not best:
            return self._fail("no sampled prerelocation gives two feasible pushes", t0)
        order = sorted(best, key=(lambda c: (c[1], c[0], c[2])) if self.rule == "nearest" else (lambda c: (c[0], c[1], c[2])))
        results = [
            PrerelocationResult(
                True, o_pre=poses[i], departure_face=b, p1=(int(p1.word[i]), p1.segments[i]), p2=(int(p2.word[n]), p2.segments[n]),
                cost=cost, stats={"optimizer": f"sampled-{self.rule}", "candidates": int(len(best)), "cost": cost,
                                   "wall_time": time.monotonic() - t0},
            )
            for cost, _, b, i, n, p2 in order[: self.max_alternatives]
        ]
        first = results[0]
        return PrerelocationResult(True, first.o_pre, first.departure_face, first.p1, first.p2, first.cost,
                                   stats=first.stats, alternatives=tuple(results[1:]))

    def _fail(self, reason: str, t0: float) -> PrerelocationResult:
        return PrerelocationResult(False, reason=reason, stats={"optimizer": f"sampled-{self.rule}", "status": reason,
                                                                "wall_time": time.monotonic() - t0})
