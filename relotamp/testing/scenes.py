"""The small rooms the conformance checks plan in, built in code (no files needed).

Every room uses the default robot and 0.15 m squares, and is at most 4 x 5.2 m.  Each
builder returns a checked `Task`; `context` turns one into a `PlanningContext` with the
components of a method preset, so a check can swap in the component under test.
"""

from __future__ import annotations

import time
from typing import Any

from relotamp.task.loader import task_from_document
from relotamp.task.model import Task

#: the method preset whose primitive, transit planner, clearing and optimiser the checks use
BASE_METHOD = "relopush-b"


def _task(name: str, doc: dict[str, Any]) -> Task:
    return task_from_document({"version": 1, "name": name, **doc}, source=f"<relotamp.testing:{name}>")


def _objects(items: list[tuple[str, float, float]]) -> list[dict[str, Any]]:
    return [{"name": n, "pose": [x, y, 0.0]} for n, x, y in items]


def prerelocation_room() -> Task:
    """2 x 4 m: A's goal is 0.6 m to the side and 1.2 m ahead, reachable only through a
    prerelocation (the direct push needs an S-curve or a loop that does not fit)."""
    return _task(
        "conformance-prerelocation",
        {
            "workspace": {"width": 2.0, "height": 4.0},
            "robot": {"start": [1.0, 0.3, "90 deg"]},
            "objects": _objects([("A", 1.0, 1.0)]),
            "goals": _objects([("A", 0.4, 2.2)]),
        },
    )


def crowded_prerelocation_room() -> Task:
    """The prerelocation room with two more objects, already at their goals: B on A's
    right push axis (so overlap at o_pre is a real risk) and C by the start."""
    return _task(
        "conformance-crowded-prerelocation",
        {
            "workspace": {"width": 2.0, "height": 4.0},
            "robot": {"start": [1.0, 0.3, "90 deg"]},
            "objects": _objects([("A", 1.0, 1.0), ("B", 1.75, 1.0), ("C", 0.3, 0.4)]),
            "goals": _objects([("A", 0.4, 2.2), ("B", 1.75, 1.0), ("C", 0.3, 0.4)]),
        },
    )


def direct_push_room() -> Task:
    """4 x 5.2 m, one object pushed straight ahead to its goal."""
    return _task(
        "conformance-direct-push",
        {
            "robot": {"start": [2.0, 0.5, "90 deg"]},
            "objects": _objects([("A", 2.0, 1.5)]),
            "goals": _objects([("A", 2.0, 3.5)]),
        },
    )


def blocked_push_room() -> Task:
    """2 x 5.2 m: A must go up and B (above it) down; one is first pushed out of the
    other's way (an obstacle relocation)."""
    return _task(
        "conformance-blocked-push",
        {
            "workspace": {"width": 2.0, "height": 5.2},
            "robot": {"start": [1.0, 4.8, "-90 deg"]},
            "objects": _objects([("A", 1.0, 1.4), ("B", 1.0, 2.6)]),
            "goals": _objects([("A", 1.0, 4.2), ("B", 1.0, 0.5)]),
        },
    )


def at_goal_room() -> Task:
    """4 x 5.2 m: every object already at its goal."""
    return _task(
        "conformance-at-goal",
        {
            "robot": {"start": [2.0, 0.5, "90 deg"]},
            "objects": _objects([("A", 2.0, 2.6), ("B", 3.0, 1.0)]),
            "goals": _objects([("A", 2.0, 2.6), ("B", 3.0, 1.0)]),
        },
    )


def boxed_in_room() -> Task:
    """4 x 5.2 m: A sits in the corner, walled in by the room on two sides and by B and C
    (already at their goals) 2 cm away on the other two, so no face of A can be pushed."""
    return _task(
        "conformance-boxed-in",
        {
            "robot": {"start": [2.0, 2.0, "90 deg"]},
            "objects": _objects([("A", 0.08, 0.08), ("B", 0.25, 0.08), ("C", 0.08, 0.25)]),
            "goals": _objects([("A", 2.0, 3.5), ("B", 0.25, 0.08), ("C", 0.08, 0.25)]),
        },
    )


def robot_at_pushing_pose_room() -> Task:
    """4 x 5.2 m: the robot starts exactly at A's pushing pose (bumper on A's face), so
    the first transit has zero length."""
    # face 3 of a square at heading 0 points -y; its pushing pose is 0.375 + 0.075 below A
    return _task(
        "conformance-robot-at-pushing-pose",
        {
            "robot": {"start": [2.0, 1.5 - 0.45, "90 deg"]},
            "objects": _objects([("A", 2.0, 1.5)]),
            "goals": _objects([("A", 2.0, 3.0)]),
        },
    )


def pillar_room() -> Task:
    """4 x 5.2 m with a fixed 0.5 m pillar right between A and its goal: the straight push
    crosses it, so a plan must go around it (the pillar never moves)."""
    return _task(
        "conformance-pillar",
        {
            "robot": {"start": [1.2, 0.4, "90 deg"]},
            "obstacles": [{"name": "pillar", "pose": [1.2, 2.6, 0.0], "shape": 0.5}],
            "objects": _objects([("A", 1.2, 1.4)]),
            "goals": _objects([("A", 1.2, 3.9)]),
        },
    )


def l_shaped_room() -> Task:
    """An L-shaped room (a 4 x 2.4 m arm and a 1.8 m wide column up to 5.2 m): the robot
    starts in the arm and pushes A up the column; the corner of the L is wall."""
    return _task(
        "conformance-l-shaped",
        {
            "workspace": {"boundary": [[0, 0], [4, 0], [4, 2.4], [1.8, 2.4], [1.8, 5.2], [0, 5.2]]},
            "robot": {"start": [3.2, 0.5, "180 deg"]},
            "objects": _objects([("A", 0.9, 1.4)]),
            "goals": _objects([("A", 0.9, 4.4)]),
        },
    )


def context(
    task: Task,
    *,
    optimizer: Any = None,
    budget: float = 30.0,
    seed: int | None = None,
    method: str = BASE_METHOD,
    keep_preset_optimizer: bool = False,
    registry=None,
):
    """A `PlanningContext` for `task` with the components of `method`; its optimiser is
    `optimizer` (an instance) unless `keep_preset_optimizer`."""
    from relotamp.planner.planner import build_context

    components = {} if keep_preset_optimizer else {"optimizer": None}
    ctx = build_context(task, registry, method=method, budget=budget, seed=seed, components=components)
    if not keep_preset_optimizer:
        ctx.prerelocation = optimizer
    ctx.deadline = time.monotonic() + budget
    return ctx
