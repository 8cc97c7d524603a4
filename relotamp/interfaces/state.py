"""The world during search: where each object is and which are done (immutable)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WorldState:
    """Object poses (m, 3), robot pose (3,), and which objects are at their goals."""

    poses: np.ndarray
    robot: np.ndarray
    arranged: tuple[bool, ...]

    def __post_init__(self) -> None:
        poses = np.array(self.poses, dtype=float)
        poses.setflags(write=False)
        robot = np.array(self.robot, dtype=float)
        robot.setflags(write=False)
        object.__setattr__(self, "poses", poses)
        object.__setattr__(self, "robot", robot)

    def with_object(self, index: int, pose: np.ndarray, arranged: bool | None = None) -> WorldState:
        poses = self.poses.copy()
        poses[index] = pose
        flags = list(self.arranged)
        if arranged is not None:
            flags[index] = arranged
        return WorldState(poses, self.robot, tuple(flags))

    def with_robot(self, pose: np.ndarray) -> WorldState:
        return WorldState(self.poses, pose, self.arranged)

    @property
    def unarranged(self) -> list[int]:
        return [i for i, done in enumerate(self.arranged) if not done]

    def key(self) -> bytes:
        """Hashable identity of the state (for caches)."""
        return self.poses.round(9).tobytes() + bytes(self.arranged)
