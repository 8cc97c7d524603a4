"""The exactness gate every prerelocation optimiser shares (sampling and optimisation).

A prerelocation of object j through o_pre is accepted only when

* P1, the shortest push from the start pushing pose of face k to the arrival pushing pose
  of face k at o_pre, is free: robot and carried object inside the room, touching no other
  object (this also puts the object at o_pre clear of every other object);
* P2, the shortest push from the departure pushing pose of face b at o_pre to the goal
  pushing pose l, is free in the same sense (swept with j carried, so j's own pose in the
  state does not matter);
* the departure pushing pose is approachable: the robot can drive into it, with j (then at
  o_pre, right in front of the robot) taken out of the room for that test.

All three go through the planning run's push cache (`cached_pushes`), so a push evaluated
once is re-checked only against the objects that moved since.

`axis_poses` gives the candidate o_pre of ReloPush's sampler (the push axes at map-resolution
steps, orientation kept), which the Drake optimisers also check when their descents find
nothing (`sampled_fallback`).
"""

from __future__ import annotations

import numpy as np

from relotamp.interfaces.state import WorldState
from relotamp.planner.context import PlanningContext
from relotamp.planner.push_paths import PushBatch, cached_pushes

#: where an object is put to take it out of the room for a test
_AWAY = np.array([-1e3, -1e3, 0.0])


def arrival_pushes(
    ctx: PlanningContext, state: WorldState, obj: int, X_arrive: np.ndarray, faces: np.ndarray
) -> PushBatch:
    """P1 for each row: from the start pushing pose of `faces[i]` (object `obj` at its pose
    in `state`) to the robot arrival pose `X_arrive[i]` (E, 3), pushing on that face."""
    faces = np.asarray(faces, dtype=int)
    starts = ctx.pushing_poses(obj, state.poses[obj])
    return cached_pushes(ctx, starts[faces], X_arrive, state, np.full(len(faces), obj), faces, ctx.push_cache)


def departure_pushes(
    ctx: PlanningContext, state: WorldState, obj: int, X_depart: np.ndarray, faces: np.ndarray, goal_faces: np.ndarray
) -> PushBatch:
    """P2 for each row: from the robot departure pose `X_depart[i]` (E, 3), pushing on face
    `faces[i]`, to the goal pushing pose of `goal_faces[i]`."""
    faces = np.asarray(faces, dtype=int)
    goals = ctx.pushing_poses(obj, ctx.goal_poses[obj])
    # P2 is swept with the object carried, so the object's own pose does not matter
    return cached_pushes(
        ctx, X_depart, goals[np.asarray(goal_faces, dtype=int)], state, np.full(len(faces), obj), faces, ctx.push_cache
    )


def departures_approachable(ctx: PlanningContext, state: WorldState, obj: int, X_depart: np.ndarray) -> np.ndarray:
    """(E,) can the robot drive into each departure pushing pose (E, 3)?  A departure face
    needs room behind it for the robot to drive in; the object itself (then at o_pre, in
    front of the robot) is taken out of the room for this."""
    return ctx.approachable(np.asarray(X_depart, dtype=float).reshape(-1, 3), state.with_object(obj, _AWAY))


def axis_poses(
    ctx: PlanningContext, state: WorldState, obj: int, max_distance: float = 2.0, step: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(C, 3) candidate object poses o_pre along the push axes of object `obj` (each face's
    push direction from its pose in `state`, orientation kept) at `step` (default the map
    resolution) up to `max_distance` m, face by face, and their distances (C,): ReloPush's
    sampled prerelocation poses (paper §IV-B)."""
    step = step or ctx.resolution
    t = np.arange(1, int(round(max_distance / step)) + 1) * step
    headings = ctx.pushing_poses(obj, state.poses[obj])[:, 2]
    dirs = np.stack([np.cos(headings), np.sin(headings)], -1)  # (K, 2) push directions
    poses = np.repeat(state.poses[obj][None, None], len(dirs), 0).repeat(len(t), 1)
    poses[..., :2] += dirs[:, None, :] * t[None, :, None]
    return poses.reshape(-1, 3), np.tile(t, len(dirs))
