"""The scene: everything a figure or a viewer draws, as plain numpy geometry in world
coordinates (m)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SceneObject:
    """One object: its start and goal poses and outlines (K, 2) in the world."""

    name: str
    goal_name: str
    start: np.ndarray
    goal: np.ndarray
    body_xy: np.ndarray  # (K, 2) polygon in the object frame
    start_xy: np.ndarray
    goal_xy: np.ndarray


@dataclass(frozen=True)
class SceneFixed:
    """A fixed piece of the room: a task obstacle (`kind` "obstacle"), an occupied area of
    its map ("map") or a convex piece of the bounding box outside a non-rectangular
    boundary ("wall"); world outline (K, 2), convex."""

    name: str
    kind: str
    xy: np.ndarray


@dataclass(frozen=True)
class PathTrace:
    """The sampled rear-axle path of one segment of one action."""

    kind: str
    action: int
    segment: int
    object: str | None
    xy: np.ndarray  # (N, 2)


@dataclass(frozen=True)
class PrerelocationMark:
    """An intermediate object pose o_pre of a prerelocation, and the robot poses of P1's
    end (p^{pre,a}) and, when the plan has it, of P2's start (p^{pre,b})."""

    object: str
    action: int
    pose: np.ndarray
    xy: np.ndarray
    robot_poses: tuple[np.ndarray, ...]


@dataclass(frozen=True)
class GraphVertex:
    object: str
    at_goal: bool
    face: int
    pose: np.ndarray


@dataclass(frozen=True)
class GraphEdge:
    """A PT-graph edge (or an infeasible candidate, with its `reason`)."""

    kind: str  # one of GRAPH_COLOURS
    src: int  # vertex indices into Scene.graph_vertices (-1 for prerelocation legs)
    dst: int
    length: float
    xy: np.ndarray  # (N, 2), empty when no path exists
    reason: str = ""


@dataclass(frozen=True)
class Landscape:
    """The prerelocation cost L(P1) + L(P2) over object positions (x, y) at one heading.

    For the prerelocation of `object` in action `action`: P1 pushes it on face
    `start_face` from its pose before the action to (x, y, heading); P2 leaves on
    `departure_face` and pushes to the end pose of the object's next push.  Both are the
    shortest Dubins paths at rho_p of the task's motion primitive.  `cost` (ny, nx) is NaN
    where the object would not fit in the room.  `seeds` are the optimiser's seeds, when
    its records in `plan.meta.optimizer_records` give their poses (`seed_pose`)."""

    object: str
    action: int
    heading: float
    start_face: int
    departure_face: int
    xs: np.ndarray
    ys: np.ndarray
    cost: np.ndarray
    o_pre: np.ndarray
    cost_at_o_pre: float
    plan_cost: float
    seeds: tuple[tuple[str, np.ndarray], ...] = ()

    @property
    def finite_range(self) -> tuple[float, float]:
        """(min, 90th percentile) of the finite costs: the colour range of a heat map."""
        c = self.cost[np.isfinite(self.cost)]
        if c.size == 0:
            return (0.0, 1.0)
        lo, hi = float(c.min()), float(np.percentile(c, 90))
        return lo, max(hi, lo + 1e-6)


@dataclass(frozen=True)
class ExecutedTrace:
    """An executed run beside the plan (`relotamp.run_record`): the car's observed
    rear-axle path (N, 2), its final pose, the observed objects' final poses and outlines,
    and a one-line summary (outcome, reason, cross-track)."""

    xy: np.ndarray
    car_final: np.ndarray
    objects_final: dict[str, np.ndarray]
    objects_final_xy: dict[str, np.ndarray]
    summary: str


@dataclass
class Scene:
    """Everything a figure or a viewer draws, in world coordinates (m)."""

    name: str
    bounds: tuple[float, float, float, float]
    objects: list[SceneObject]
    robot_start: np.ndarray
    robot_body_xy: np.ndarray  # (4, 2) footprint in the robot frame
    bumper_body_xy: np.ndarray  # (2, 2) bumper edge in the robot frame
    paths: list[PathTrace] = field(default_factory=list)
    prerelocations: list[PrerelocationMark] = field(default_factory=list)
    graph_vertices: list[GraphVertex] = field(default_factory=list)
    graph_edges: list[GraphEdge] = field(default_factory=list)
    landscape: Landscape | None = None
    #: the room's outline (N, 2), CCW: the rectangle of `bounds` unless the task gives a
    #: boundary; the box outside it is wall
    boundary: np.ndarray | None = None
    #: fixed obstacles, occupied map areas and walls (drawn apart from the movable objects)
    fixed: list[SceneFixed] = field(default_factory=list)
    #: an executed run to show beside the plan (`build_scene(..., run=...)`)
    executed: ExecutedTrace | None = None

    @property
    def robot_start_xy(self) -> np.ndarray:
        from relotamp.geometry.se2 import transform_points

        return transform_points(self.robot_start, self.robot_body_xy)

    @property
    def bumper_start_xy(self) -> np.ndarray:
        from relotamp.geometry.se2 import transform_points

        return transform_points(self.robot_start, self.bumper_body_xy)
