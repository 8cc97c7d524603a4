"""Batched evaluation of Dubins pushes, with a cache that survives object moves.

Shared by the PT-graph and the prerelocation sampler so that sampling, the cheap
out-of-room rejection, the exact sweep and the incremental update exist once.  A cached
push remembers the object poses it was checked against and the bounding box of its sweep;
when objects move, it is re-checked only against the moved objects whose new pose comes
near that box.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from relotamp.interfaces.state import WorldState
from relotamp.planner.context import PlanningContext

#: paths are sampled in length bands so that one long path does not inflate a whole batch
LENGTH_BAND = 1.0
#: spacing of the cheap first pass that rejects paths whose rear axle leaves the room
COARSE_SPACING = 0.1


@dataclass(frozen=True)
class PushBatch:
    """E pushes: `length`, `word`, `segments` (E, 3), `inside` (E,) whole sweep in the room,
    `blocked` (E, m) which objects the sweep hits (the carried object never), `box` (E, 4)
    the sweep's bounding box (xmin, ymin, xmax, ymax; NaN where not swept)."""

    length: np.ndarray
    word: np.ndarray
    segments: np.ndarray
    inside: np.ndarray
    blocked: np.ndarray
    box: np.ndarray

    def free(self, ignore: np.ndarray | None = None) -> np.ndarray:
        """(E,) inside and hitting nothing outside the per-path `ignore` mask (E, m)."""
        hits = self.blocked if ignore is None else self.blocked & ~ignore
        return self.inside & ~hits.any(axis=1)


def _reach(ctx: PlanningContext, obj: int, face: int) -> float:
    """Farthest point of the robot and its carried object from the rear axle."""
    X_RO = ctx.X_RO(obj, face)
    c, s = np.cos(X_RO[2]), np.sin(X_RO[2])
    v = ctx.polygons[obj].vertices
    carried = X_RO[:2] + v @ np.array([[c, s], [-s, c]])
    return float(max(np.hypot(*ctx.robot_vertices.T).max(), np.hypot(*carried.T).max()))


def _bands(lengths: np.ndarray, rows: np.ndarray):
    band = np.floor(lengths[rows] / LENGTH_BAND).astype(int)
    for b in np.unique(band):
        yield rows[band == b]


def _groups(ctx: PlanningContext, carried: np.ndarray, faces: np.ndarray, rows: np.ndarray):
    """(objects (n,), face, positions in `rows`) per (shape, face): one sweep per group."""
    key = ctx.shape_of[carried[rows]] * 1000 + faces[rows]
    for g in np.unique(key):
        sel = np.nonzero(key == g)[0]
        yield carried[rows[sel]], int(g % 1000), sel


def evaluate_pushes(
    ctx: PlanningContext,
    X_start: np.ndarray,
    X_goal: np.ndarray,
    state: WorldState,
    carried: np.ndarray,
    faces: np.ndarray,
) -> PushBatch:
    """Shortest Dubins pushes at rho_p from X_start[i] to X_goal[i] carrying object
    carried[i] on face faces[i], swept against `state` at `ctx.graph_spacing`."""
    E, m = len(X_start), len(ctx.names)
    carried = np.asarray(carried, dtype=int)
    faces = np.asarray(faces, dtype=int)
    inside = np.zeros(E, dtype=bool)
    blocked = np.zeros((E, m), dtype=bool)
    box = np.full((E, 4), np.nan)
    if E == 0:
        return PushBatch(np.zeros(0), np.zeros(0, int), np.zeros((0, 3)), inside, blocked, box)
    batch = ctx.primitive.shortest(X_start, X_goal, ctx.rho_push)
    xmin, ymin, xmax, ymax = ctx.bounds
    for rows in _bands(batch.length, np.nonzero(np.isfinite(batch.length))[0]):
        coarse = ctx.primitive.sample_batch(
            X_start[rows], batch.word[rows], batch.segments[rows], ctx.rho_push, COARSE_SPACING
        )
        x, y = coarse[..., 0], coarse[..., 1]
        rows = rows[~((x < xmin) | (x > xmax) | (y < ymin) | (y > ymax)).any(axis=1)]
        if rows.size == 0:
            continue
        samples = ctx.primitive.sample_batch(
            X_start[rows], batch.word[rows], batch.segments[rows], ctx.rho_push, ctx.graph_spacing
        )
        for objs, face, sel in _groups(ctx, carried, faces, rows):
            ins, blk = ctx.sweep(samples[sel], state, objs, face)
            inside[rows[sel]] = ins
            blocked[rows[sel]] = blk
            r = _reach(ctx, int(objs[0]), face)
            xy = samples[sel, :, :2]
            box[rows[sel]] = np.concatenate([xy.min(axis=1) - r, xy.max(axis=1) + r], axis=1)
    return PushBatch(batch.length, batch.word, batch.segments, inside, blocked, box)


def hits_of_object(
    ctx: PlanningContext,
    X_start: np.ndarray,
    word: np.ndarray,
    segments: np.ndarray,
    state: WorldState,
    carried: np.ndarray,
    faces: np.ndarray,
    obstacle: int,
) -> np.ndarray:
    """(E,) does each known push hit object `obstacle` at its pose in `state`?"""
    from relotamp.geometry import SweepChecker

    hit = np.zeros(len(X_start), dtype=bool)
    checker = SweepChecker(ctx.bounds, ctx.footprint, ctx.obstacle_vertices(state)[obstacle : obstacle + 1], ctx.margin)
    for rows in _bands(segments.sum(axis=1), np.arange(len(X_start))):
        samples = ctx.primitive.sample_batch(X_start[rows], word[rows], segments[rows], ctx.rho_push, ctx.graph_spacing)
        S = samples.shape[1]
        for objs, face, sel in _groups(ctx, carried, faces, rows):
            flat = samples[sel].reshape(-1, 3)
            hits = checker.obstacles_hit(flat, ctx.polygons[int(objs[0])], face).reshape(len(sel), S).any(axis=1)
            hit[rows[sel]] = hits & (objs != obstacle)
    return hit


@dataclass
class PushCache:
    """Push evaluations shared by every graph build and prerelocation of a planning run.

    Entry arrays are parallel; `poses[i]` are the object poses entry i was checked against."""

    index: dict[bytes, int] = field(default_factory=dict)
    rows: list[tuple] = field(default_factory=list)
    evaluated: int = 0
    reused: int = 0
    rechecked: int = 0


def _keys(X_start, X_goal, carried, faces) -> list[bytes]:
    data = np.concatenate([np.round(X_start, 9), np.round(X_goal, 9), carried[:, None], faces[:, None]], axis=1)
    return [row.tobytes() for row in data]


def cached_pushes(
    ctx: PlanningContext,
    X_start: np.ndarray,
    X_goal: np.ndarray,
    state: WorldState,
    carried: np.ndarray,
    faces: np.ndarray,
    cache: PushCache,
) -> PushBatch:
    """`evaluate_pushes`, reusing earlier evaluations of the same pushes (re-checked against
    the objects that moved since, where they come near the sweep)."""
    carried = np.asarray(carried, dtype=int)
    faces = np.asarray(faces, dtype=int)
    keys = _keys(X_start, X_goal, carried, faces)
    slot = np.array([cache.index.get(k, -1) for k in keys], dtype=int)
    fresh = np.nonzero(slot < 0)[0]
    if fresh.size:
        new = evaluate_pushes(ctx, X_start[fresh], X_goal[fresh], state, carried[fresh], faces[fresh])
        cache.evaluated += fresh.size
        for n, i in enumerate(fresh.tolist()):
            cache.index[keys[i]] = len(cache.rows)
            slot[i] = len(cache.rows)
            cache.rows.append(
                [
                    new.length[n],
                    new.word[n],
                    new.segments[n],
                    new.inside[n],
                    new.blocked[n].copy(),
                    state.poses,
                    new.box[n],
                ]
            )
    cache.reused += len(keys) - fresh.size
    _refresh(ctx, cache, np.unique(slot[slot >= 0]), X_start, carried, faces, slot, state)
    rows = [cache.rows[s] for s in slot.tolist()]
    return PushBatch(
        np.array([r[0] for r in rows]),
        np.array([r[1] for r in rows], dtype=int),
        np.array([r[2] for r in rows]).reshape(-1, 3),
        np.array([r[3] for r in rows], dtype=bool),
        np.array([r[4] for r in rows]).reshape(len(rows), -1),
        np.array([r[6] for r in rows]).reshape(-1, 4),
    )


def _refresh(ctx, cache: PushCache, slots: np.ndarray, X_start, carried, faces, slot_of_row, state: WorldState) -> None:
    """Bring cached entries up to date with `state`."""
    first_row = {}
    for i, s in enumerate(slot_of_row.tolist()):
        first_row.setdefault(s, i)
    verts = ctx.obstacle_vertices(state)
    centre = verts.mean(axis=1)
    radius = np.sqrt(((verts - centre[:, None]) ** 2).sum(-1)).max(axis=1)
    todo: dict[int, list[int]] = {}
    for s in slots.tolist():
        row = cache.rows[s]
        if row[5] is state.poses:
            continue
        moved = ctx.moved_objects(row[5], state.poses)
        row[5] = state.poses
        if moved.size == 0 or not row[3] or not np.isfinite(row[0]):
            continue
        box = row[6]
        for b in moved.tolist():
            near = (
                centre[b, 0] + radius[b] >= box[0]
                and centre[b, 0] - radius[b] <= box[2]
                and centre[b, 1] + radius[b] >= box[1]
                and centre[b, 1] - radius[b] <= box[3]
            )
            if near:
                todo.setdefault(b, []).append(s)
            else:
                row[4][b] = False
    for b, ss in todo.items():
        rows = [first_row[s] for s in ss]
        hit = hits_of_object(
            ctx,
            X_start[rows],
            np.array([cache.rows[s][1] for s in ss]),
            np.array([cache.rows[s][2] for s in ss]),
            state,
            carried[rows],
            faces[rows],
            b,
        )
        cache.rechecked += len(ss)
        for s, h in zip(ss, hit.tolist(), strict=True):
            cache.rows[s][4][b] = h and cache.rows[s][4].shape[0] > b and b != int(carried[first_row[s]])
