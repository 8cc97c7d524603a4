"""What a component may rely on in the planning context it is handed.

The planner builds one context per planning run (`relotamp.planner.context.PlanningContext`
is the implementation); components see it only through this protocol, so a plugin author
can read here everything the core promises.  Poses are float arrays (x, y, theta) in metres
and radians, objects are indices into `names`, faces are indices into an object's polygon
edges, and every collision question uses the exact rules of the verifier.

State of one run: a component keeps nothing of a run on itself (one instance may serve
many runs, one after another or interleaved); what it must remember during a run (memos,
counters) it keeps in `ctx.run_state(self, factory)`, which lives and dies with the run.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from relotamp.geometry import ConvexPolygon, RobotFootprint
    from relotamp.geometry.room import Room
    from relotamp.interfaces.clearing import ObstacleClearing
    from relotamp.interfaces.motion_primitive import MotionPrimitive
    from relotamp.interfaces.prerelocation import (
        KnownFailure,
        PrerelocationOptimizer,
        PrerelocationProblem,
        PrerelocationResult,
    )
    from relotamp.interfaces.state import WorldState
    from relotamp.interfaces.transit_planner import TransitPlanner, TransitResult
    from relotamp.task.model import Task

T = TypeVar("T")


class SearchStatistics(Protocol):
    """The run's statistics, as components update them (the planner adds the rest)."""

    dfs_nodes: int
    backtracks: int
    backjumps: int

    def phase(self, name: str) -> AbstractContextManager[Any]:
        """Time a block as phase `name` of the plan's phase table (exclusive by stack)."""
        ...


class PrerelocationScreening(Protocol):
    """Screens a sequencer may put on the context (`relotamp.sequencing.PrerelocationScreens`
    is the built-in one): asked before every prerelocation solve, told every failure."""

    def known_failure(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, cap: float = float("inf")
    ) -> KnownFailure | None:
        """That `problem` has no prerelocation in `state` (or none within `cap`), or None."""
        ...

    def remember(
        self, state: WorldState, problem: PrerelocationProblem, result: PrerelocationResult, cap: float
    ) -> None:
        """Note a failed solve (with the `cap` it was asked under; inf for a full solve)."""
        ...


@runtime_checkable
class PlanningContext(Protocol):
    """One planning run: the task in the planner's terms, its components, budget and
    statistics, and the geometric questions every component asks."""

    # --- the task and the run ---------------------------------------------------------
    task: Task
    names: list[str]  # object names, by index
    polygons: list[ConvexPolygon]  # object shapes, by index
    footprint: RobotFootprint
    robot_vertices: np.ndarray  # (4, 2) robot footprint in its own frame
    bounds: tuple[float, float, float, float]  # workspace bounding box (xmin, ymin, xmax, ymax), m
    #: what never moves (`relotamp.geometry.room.Room`): the boundary and the fixed pieces
    #: (obstacles, occupied map cells, the box outside a non-rectangular boundary); every
    #: check below treats the pieces like walls
    room: Room
    fixed_vertices: np.ndarray  # (F, K, 2) world vertices of the fixed pieces (F = 0: none)
    resolution: float  # map resolution (m)
    rho_push: float  # minimum turning radius while pushing (m)
    rho_transit: float  # minimum turning radius in transit (m)
    goal_poses: np.ndarray  # (m, 3) each object's goal pose
    start_state: WorldState
    seed: int
    deadline: float  # a `time.monotonic()` value
    graph_spacing: float  # sample spacing of PT-graph sweeps (m)
    margin: float  # safety margin of every collision check (m)
    params: dict[str, Any]
    stats: SearchStatistics

    # --- the components of the run ----------------------------------------------------
    primitive: MotionPrimitive
    transit_planner: TransitPlanner
    clearing: ObstacleClearing | None
    prerelocation: PrerelocationOptimizer | None
    #: set by a sequencer that screens prerelocation problems (None: every problem is solved)
    prerelocation_screens: PrerelocationScreening | None

    # --- time and per-run state -------------------------------------------------------
    def expired(self) -> bool:
        """Has the deadline passed?"""
        ...

    def time_left(self) -> float:
        """Seconds until the deadline (negative once passed)."""
        ...

    def run_state(self, owner: object, factory: Callable[[], T]) -> T:
        """The per-run state of component `owner`, made by `factory()` on first use."""
        ...

    # --- objects and faces ------------------------------------------------------------
    def vertices_at(self, index: int, pose: np.ndarray) -> np.ndarray:
        """World vertices (Kmax, 2) of object `index` at `pose`, padded to a common count."""
        ...

    def obstacle_vertices(self, state: WorldState) -> np.ndarray:
        """(m, Kmax, 2) world vertices of every object in `state`."""
        ...

    def bounding_discs(self, poses: np.ndarray, rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Bounding-disc centres (n, 2) and radii (n,) of objects `rows` at `poses`."""
        ...

    def fixed_discs(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres (d, 2) and radii (d,) of discs covering the fixed pieces near free space
        (for disc-based clearance constraints; empty without fixed pieces)."""
        ...

    def fits_room(self, vertices: np.ndarray) -> np.ndarray:
        """(N,) are polygons (N, K, 2) inside the room (walls and fixed pieces, with `margin`)?"""
        ...

    def X_RO(self, obj: int, face: int) -> np.ndarray:
        """Pose of object `obj` in the robot frame when pushed on `face`."""
        ...

    def pushing_poses(self, obj: int, pose: np.ndarray) -> np.ndarray:
        """(K, 3) robot pushing poses of every face of object `obj` at `pose`."""
        ...

    def carried_pose(self, X_WR: np.ndarray, obj: int, face: int) -> np.ndarray:
        """Pose of object `obj` carried on `face` by the robot at `X_WR`."""
        ...

    def at_goal(self, obj: int, pose: np.ndarray, pos_tol: float = 1e-6, ang_tol: float = 1e-6) -> bool:
        """Is `pose` object `obj`'s goal, modulo its accepted orientations?"""
        ...

    def goal_face_pairs(self, obj: int) -> list[tuple[int, int]]:
        """(start face, goal pushing face) pairs that leave the object at its goal."""
        ...

    def departure_faces(self, obj: int, start_face: int, goal_face: int) -> list[int]:
        """A prerelocation's possible P2 faces for (start face, goal face)."""
        ...

    # --- collision and reachability ---------------------------------------------------
    def sweep(
        self, samples: np.ndarray, state: WorldState, carried: int | np.ndarray | None, face: int | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """`(inside (E,), blocked (E, m))` for sampled robot paths (E, S, 3) in `state`."""
        ...

    def approachable(self, poses: np.ndarray, state: WorldState) -> np.ndarray:
        """(N,) can the robot drive into each pushing pose (room behind it)?"""
        ...

    def approach_poses(self, poses: np.ndarray) -> np.ndarray:
        """(N, 3, n, 3) the robot poses `approachable` tests behind each pose."""
        ...

    def transit(self, start: np.ndarray, goal: np.ndarray, state: WorldState) -> TransitResult:
        """A transit from `start` to `goal` in `state` (memoised, counted in the statistics).
        Its query's `obstacle_polygons` are the objects then the fixed pieces."""
        ...
