"""Obstacle-clearing interface: moving an object that blocks another object's push."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from relotamp.interfaces.context import PlanningContext
    from relotamp.interfaces.state import WorldState


@dataclass(frozen=True)
class ClearingResult:
    """Where the blocker goes: `new_pose` (3,), pushed on `face` along a straight push of
    `length` metres from robot pose `push_start` (3,).  Failure carries `reason`."""

    success: bool
    new_pose: np.ndarray | None = None
    face: int = -1
    push_start: np.ndarray | None = None
    length: float = 0.0
    reason: str = ""


class ObstacleClearing(ABC):
    """Chooses a relocation for a blocking object.

    `keep_clear` (S, 3) are robot poses of the planned push that must become free, carrying
    the object `carried` (index) on its face `carried_face` at the bumper.  The result's push must itself be
    collision-free and leave the blocker clear of every other object and of `keep_clear`.
    Deterministic; respects `deadline`.
    """

    @abstractmethod
    def clear(
        self,
        ctx: PlanningContext,
        state: WorldState,
        blocker: int,
        keep_clear: np.ndarray,
        carried: int,
        carried_face: int,
        deadline: float,
    ) -> ClearingResult:
        """Relocation for `blocker`, or a failure."""
