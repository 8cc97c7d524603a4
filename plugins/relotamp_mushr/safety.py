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
    """Is the car's footprint inside the room, give or take `margin` metres?"""

    def __init__(self, task: Task, margin: float):
        r = task.robot
        self.corners = RobotFootprint(rear=r.rear, front=r.front, width=r.width).polygon.vertices
        self.width, self.height = task.workspace.width, task.workspace.height
        self.margin = margin

    def outside_by(self, pose: FloatArray) -> float:
        """How far (m) the footprint at `pose` reaches outside the room (<= 0 inside)."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        xs = pose[0] + c * self.corners[:, 0] - s * self.corners[:, 1]
        ys = pose[1] + s * self.corners[:, 0] + c * self.corners[:, 1]
        return float(max(-xs.min(), -ys.min(), xs.max() - self.width, ys.max() - self.height))

    def check(self, pose: FloatArray, outcome: str) -> None:
        out = self.outside_by(pose)
        if out > self.margin:
            raise Halt(outcome, "out-of-bounds", f"the car at {pose_text(pose)} is {out:.3f} m outside the room")


def start_error(observed: FloatArray, planned: FloatArray) -> tuple[float, float]:
    """(distance m, heading error rad) between the observed and the planned start."""
    return float(np.hypot(*(observed[:2] - planned[:2]))), float(angle_distance(observed[2], planned[2]))
