"""The checks that stop or refuse a run; each raises `Halt` with what and where.

`outcome` is `refused` when nothing has moved yet and `stopped` once it has; the executor
turns every `Halt` (and every other exception) into one stop in its `finally`.
"""

from __future__ import annotations

import math

import numpy as np

from relotamp.geometry.footprint import RobotFootprint
from relotamp.geometry.se2 import FloatArray, angle_distance
from relotamp.task.model import Task


class Halt(Exception):
    """End the run: `outcome` refused/stopped, a short `reason` and a message."""

    def __init__(self, outcome: str, reason: str, message: str):
        super().__init__(message)
        self.outcome, self.reason, self.message = outcome, reason, message


def pose_text(pose: FloatArray) -> str:
    return f"({pose[0]:.3f}, {pose[1]:.3f}, {math.degrees(pose[2]):.1f} deg)"


class RoomBounds:
    """Is the car's footprint inside the room (its bounding box and clear of its fixed
    pieces: obstacles, map areas, walls of a non-rectangular room), give or take `margin` m?"""

    def __init__(self, task: Task, margin: float):
        from relotamp.task.room import room_of

        r = task.robot
        self.corners = RobotFootprint(rear=r.rear, front=r.front, width=r.width).polygon.vertices
        self.bounds = task.workspace.bounds
        self.room = room_of(task)
        self.margin = margin

    def outside_by(self, pose: FloatArray) -> float:
        """How far (m) the footprint at `pose` reaches outside the room's box (<= 0 inside)."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        xs = pose[0] + c * self.corners[:, 0] - s * self.corners[:, 1]
        ys = pose[1] + s * self.corners[:, 0] + c * self.corners[:, 1]
        x0, y0, x1, y1 = self.bounds
        return float(max(x0 - xs.min(), y0 - ys.min(), xs.max() - x1, ys.max() - y1))

    def fixed_overlap(self, pose: FloatArray) -> tuple[float, str]:
        """(depth m, name) of the deepest fixed piece the footprint at `pose` enters ((0, "") if none)."""
        from relotamp.geometry import polygon_penetration_paired, polygons_overlap
        from relotamp.geometry.se2 import transform_points

        if not self.room.has_fixed:
            return 0.0, ""
        V = transform_points(np.asarray(pose, dtype=float), self.corners)[None]
        hit = np.flatnonzero(polygons_overlap(V, self.room.fixed_vertices)[0])
        if not hit.size:
            return 0.0, ""
        depth = polygon_penetration_paired(np.repeat(V, hit.size, axis=0), self.room.fixed_vertices[hit])
        k = int(np.argmax(depth))
        return float(depth[k]), self.room.pieces[int(hit[k])].name

    def check(self, pose: FloatArray, outcome: str) -> None:
        out = self.outside_by(pose)
        if out > self.margin:
            raise Halt(outcome, "out-of-bounds", f"the car at {pose_text(pose)} is {out:.3f} m outside the room")
        depth, name = self.fixed_overlap(pose)
        if depth > self.margin:
            raise Halt(outcome, "out-of-bounds", f"the car at {pose_text(pose)} is {depth:.3f} m inside {name}")


def start_error(observed: FloatArray, planned: FloatArray) -> tuple[float, float]:
    """(distance m, heading error rad) between the observed and the planned start."""
    return float(np.hypot(*(observed[:2] - planned[:2]))), float(angle_distance(observed[2], planned[2]))
