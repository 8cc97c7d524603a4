"""Transit planner interface: collision-free motion of the robot without an object."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from relotamp.geometry.segments import PathPiece


@dataclass(frozen=True)
class TransitQuery:
    """What a transit planner needs to know.

    `collision_free(poses (N, 3)) -> (N,) bool` is True where the robot footprint at that
    pose is inside the workspace and overlaps no object; it is the exact check and already
    includes the safety margin.  `bounds` is (xmin, ymin, xmax, ymax) of the workspace in
    metres; `radius` the minimum turning radius ρ_np; `resolution` the map resolution.
    `obstacle_polygons` (M, K, 2) are every obstacle a planner may build a map or heuristic
    from: the objects, then the room's fixed pieces (obstacles, occupied map cells, the
    bounding box outside a non-rectangular boundary).
    """

    start: np.ndarray
    goal: np.ndarray
    radius: float
    bounds: tuple[float, float, float, float]
    resolution: float
    collision_free: Callable[[np.ndarray], np.ndarray]
    obstacle_polygons: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 2)))
    #: optional cap on search effort for this query (planners apply the smaller of it and
    #: their own budget; planners without a notion of expansions may ignore it)
    expansion_budget: int | None = None
    #: the robot footprint (rear LB, front LF, width) in metres, for planners that bound
    #: clearances by it; None when unknown
    footprint: tuple[float, float, float] | None = None


class TransitStatus(StrEnum):
    """How a transit query ended; what the planner decides on (the `reason` is for people)."""

    SUCCESS = "success"
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"
    #: the search space holds no path: proven, not a budget running out
    NO_PATH = "no_path"
    EXPANSION_BUDGET = "expansion_budget"
    #: the deadline passed; more time may find a path
    TIMED_OUT = "timed_out"
    #: any other failure (the default for a planner that says no more)
    FAILED = "failed"


@dataclass(frozen=True)
class TransitResult:
    """A planned transit, or a failure with a human-readable reason.

    On success `pieces` drive the robot from `start` exactly to `goal` (within 1e-6 m and
    rad) and `length` is their total length.  On failure `pieces` is empty, `status` says
    how it ended and `reason` says why in words.  `status` defaults to SUCCESS or FAILED
    from `success`.
    """

    success: bool
    pieces: tuple[PathPiece, ...] = ()
    length: float = float("inf")
    reason: str = ""
    expansions: int = 0
    wall_time: float = 0.0
    status: TransitStatus | None = None

    def __post_init__(self) -> None:
        if self.status is None:
            object.__setattr__(self, "status", TransitStatus.SUCCESS if self.success else TransitStatus.FAILED)
        elif not isinstance(self.status, TransitStatus):
            object.__setattr__(self, "status", TransitStatus(self.status))


class TransitPlanner(ABC):
    """Plans robot motion between two poses without an object at the bumper.

    May reverse.  Must respect `deadline` (a `time.monotonic()` value) and its own
    expansion budget and return a failed `TransitResult` instead of raising when no path is
    found.  Must be deterministic for the same query.
    """

    @abstractmethod
    def plan(self, query: TransitQuery, deadline: float | None = None) -> TransitResult:
        """Plan from `query.start` to `query.goal`."""

    def refine(
        self, query: TransitQuery, pieces: tuple[PathPiece, ...], deadline: float | None = None
    ) -> TransitResult | None:
        """Offer a better path for a transit of the final plan, or None to keep `pieces`.

        Called after the search has found a plan, once per transit of it, with the query
        the search answered (the same start, goal and world state) and the path the plan
        holds for it (`pieces`, from `query.start` to `query.goal`).  A transit between
        two fixed poses in a fixed world state changes nothing else in the plan, so a
        planner may search it again by another criterion (the built-in Hybrid A*: a
        clearance from the objects, option `refine_clearance`).  A successful result
        replaces the transit; it must obey the contract of `plan` (exact end, passes
        `query.collision_free`), and the planner checks it exactly again and keeps
        `pieces` when it does not.  Past `deadline` (a `time.monotonic()` value) return
        None.  The default keeps every transit."""
        return None

    @property
    def refines(self) -> bool:
        """Whether `refine` may replace a transit; when False the planner does not call it
        (and its phase does not appear).  True when a subclass overrides `refine`."""
        return type(self).refine is not TransitPlanner.refine
