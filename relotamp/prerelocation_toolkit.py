"""The public toolkit for prerelocation optimisers (`relotamp.interfaces.PrerelocationOptimizer`).

An optimiser's contract is to return only prerelocations that the exact check accepts;
these are that check and the bounds the built-in optimisers use, so an outside optimiser
checks its candidates exactly as the planner will:

* `arrival_pushes(ctx, state, obj, arrival_poses, faces)` — P1 from the object's start
  pushing pose to each candidate arrival pose, exactly swept (`.free()`, `.length`).
* `departure_pushes(ctx, state, obj, departure_poses, faces, goal_faces)` — P2 from each
  departure pushing pose to the goal pushing pose.
* `departures_approachable(ctx, state, obj, departure_poses)` — can the robot drive into
  each departure pushing pose (room behind it)?
* `axis_poses(ctx, state, obj, max_distance, step)` — ReloPush's sampled candidate poses
  o_pre: along each face's push axis at map-resolution steps, orientation kept.
* `departure_face_bounds(ctx, problem)` — per departure face, a lower bound on the cost of
  any prerelocation that finishes on it; `prerelocation_lower_bound(ctx, problem,
  goal_pairs)` — the bound over all faces.
"""

from relotamp.planner.prerelocation_bounds import departure_face_bounds, prerelocation_lower_bound
from relotamp.planner.prerelocation_checks import (
    arrival_pushes,
    axis_poses,
    departure_pushes,
    departures_approachable,
)

__all__ = [
    "arrival_pushes",
    "axis_poses",
    "departure_face_bounds",
    "departure_pushes",
    "departures_approachable",
    "prerelocation_lower_bound",
]
