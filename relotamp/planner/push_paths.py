"""Batched evaluation of Dubins pushes: lengths, words and sweeps for many pose pairs.

Shared by the PT-graph, prerelocation and plRS so that the sampling, the cheap
out-of-room rejection and the exact sweep exist once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relotamp.planner.context import PlanningContext
from relotamp.planner.state import WorldState

#: paths are sampled in length bands so that one long path does not inflate a whole batch
LENGTH_BAND = 1.0
#: spacing of the cheap first pass that rejects paths whose rear axle leaves the room
COARSE_SPACING = 0.1


@dataclass(frozen=True)
class PushBatch:
    """E pushes: `length`, `word`, `segments` (E, 3), `inside` (E,) whole sweep in the room,
    `blocked` (E, m) which objects the sweep hits (the carried object never)."""

    length: np.ndarray
    word: np.ndarray
    segments: np.ndarray
    inside: np.ndarray
    blocked: np.ndarray

    def free(self, ignore: np.ndarray | None = None) -> np.ndarray:
        """(E,) inside and hitting nothing outside the per-path `ignore` mask (E, m)."""
        hits = self.blocked if ignore is None else self.blocked & ~ignore
        return self.inside & ~hits.any(axis=1)


def evaluate_pushes(
    ctx: PlanningContext, X_start: np.ndarray, X_goal: np.ndarray, state: WorldState, carried: np.ndarray, faces: np.ndarray
) -> PushBatch:
    """Shortest Dubins pushes at rho_p from X_start[i] to X_goal[i] carrying object
    carried[i] on face faces[i], swept against `state` at `ctx.graph_spacing`."""
    E = len(X_start)
    m = len(ctx.names)
    carried = np.asarray(carried, dtype=int)
    faces = np.asarray(faces, dtype=int)
    inside = np.zeros(E, dtype=bool)
    blocked = np.zeros((E, m), dtype=bool)
    if E == 0:
        return PushBatch(np.zeros(0), np.zeros(0, int), np.zeros((0, 3)), inside, blocked)
    batch = ctx.primitive.shortest(X_start, X_goal, ctx.rho_push)
    finite = np.nonzero(np.isfinite(batch.length))[0]
    xmin, ymin, xmax, ymax = ctx.bounds
    band = np.floor(batch.length[finite] / LENGTH_BAND).astype(int)
    for b in np.unique(band):
        rows = finite[band == b]
        coarse = ctx.primitive.sample_batch(X_start[rows], batch.word[rows], batch.segments[rows], ctx.rho_push, COARSE_SPACING)
        x, y = coarse[..., 0], coarse[..., 1]
        rows = rows[~((x < xmin) | (x > xmax) | (y < ymin) | (y > ymax)).any(axis=1)]
        if rows.size == 0:
            continue
        samples = ctx.primitive.sample_batch(X_start[rows], batch.word[rows], batch.segments[rows], ctx.rho_push, ctx.graph_spacing)
        groups = carried[rows] * 1000 + faces[rows]
        for g in np.unique(groups):
            sel = np.nonzero(groups == g)[0]
            obj, face = int(g // 1000), int(g % 1000)
            ins, blk = ctx.sweep(samples[sel], state, obj, face)
            inside[rows[sel]] = ins
            blocked[rows[sel]] = blk
    return PushBatch(batch.length, batch.word, batch.segments, inside, blocked)


def resweep_against(
    ctx: PlanningContext, X_start: np.ndarray, word: np.ndarray, segments: np.ndarray, state: WorldState,
    carried: np.ndarray, faces: np.ndarray, obstacle: int,
) -> np.ndarray:
    """(E,) does each known push hit object `obstacle` at its pose in `state`?  (The
    incremental update when one object moved.)"""
    from relotamp.planner.collision import path_blockers

    E = len(X_start)
    hit = np.zeros(E, dtype=bool)
    obstacles = ctx.obstacle_vertices(state)[obstacle : obstacle + 1]
    lengths = segments.sum(axis=1) * 1.0
    band = np.floor(lengths / LENGTH_BAND).astype(int)
    for b in np.unique(band):
        rows = np.nonzero(band == b)[0]
        samples = ctx.primitive.sample_batch(X_start[rows], word[rows], segments[rows], ctx.rho_push, ctx.graph_spacing)
        groups = carried[rows] * 1000 + faces[rows]
        for g in np.unique(groups):
            sel = np.nonzero(groups == g)[0]
            obj, face = int(g // 1000), int(g % 1000)
            if obj == obstacle:
                continue
            _, blk = path_blockers(samples[sel], ctx.robot_vertices, ctx.polygons[obj].vertices, ctx.X_RO(obj, face),
                                   obstacles, ctx.radii[obstacle : obstacle + 1], ctx.bounds, ctx.margin)
            hit[rows[sel]] = blk[:, 0]
    return hit
