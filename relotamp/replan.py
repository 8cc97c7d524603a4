"""Planning the rest of a task from an observed state (public: the executor's re-plan, and any
tool that restarts planning from measured poses).

`observed_task` builds a copy of the task whose robot and objects start where they were
observed; an object already within the tolerance of its assigned goal gets its observed
pose as its goal, so the planner treats it as placed (it stays an obstacle and is not
moved; `PlanningContext` marks objects that start at their goal as arranged).  The
planner itself is unchanged: `replan` is `plan_task` on that copy.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from relotamp.errors import RelotampError
from relotamp.geometry.se2 import angle_distance
from relotamp.task.model import GoalSpec, Pose2, Task


class ReplanError(RelotampError):
    """The observed state is not a valid task, or the planner found no plan from it."""


def goal_error(task: Task, name: str, pose: tuple[float, float, float]) -> tuple[float, float]:
    """(distance m, heading error rad) of object `name` at `pose` to its assigned goal,
    the heading modulo the goal's orientations or the shape's symmetry."""
    goal = task.goal(task.resolved_assignment()[name])
    dist = float(np.hypot(pose[0] - goal.pose.x, pose[1] - goal.pose.y))
    if goal.orientations:
        head = float(np.min(angle_distance(pose[2], np.asarray(goal.orientations, dtype=float))))
    else:
        period = task.object(name).shape.polygon().symmetry_period
        head = float(angle_distance(pose[2], goal.pose.theta, period))
    return dist, head


def observed_task(
    task: Task,
    robot_pose: tuple[float, float, float],
    object_poses: Mapping[str, tuple[float, float, float]],
    position_tol: float = 0.03,
    heading_tol: float = 0.1,
) -> tuple[Task, list[str]]:
    """The task from the observed state, and the names of the objects marked as placed."""
    missing = [o.name for o in task.objects if o.name not in object_poses]
    if missing:
        raise ReplanError(f"no observed pose for object(s) {', '.join(missing)}")
    assignment = task.resolved_assignment()
    placed: list[str] = []
    objects, goals = [], {g.name: g for g in task.goals}
    for o in task.objects:
        pose = tuple(float(v) for v in object_poses[o.name])
        objects.append(o.model_copy(update={"pose": Pose2(x=pose[0], y=pose[1], theta=pose[2])}))
        dist, head = goal_error(task, o.name, pose)
        if dist <= position_tol and head <= heading_tol:
            placed.append(o.name)
            gname = assignment[o.name]
            goals[gname] = GoalSpec(name=gname, pose=Pose2(x=pose[0], y=pose[1], theta=pose[2]))
    x, y, th = (float(v) for v in robot_pose)
    robot = task.robot.model_copy(update={"start": Pose2(x=x, y=y, theta=th)})
    new = task.model_copy(
        update={
            "robot": robot,
            "objects": objects,
            "goals": [goals[g.name] for g in task.goals],
            "assignment": assignment,
            "name": f"{task.name} (re-plan)" if task.name else "re-plan",
        }
    )
    from relotamp.task.checks import task_issues

    issues = task_issues(new)
    if issues:
        raise ReplanError("the observed state is not a valid task: " + "; ".join(i.format() for i in issues))
    return new, placed


def replan(
    task: Task,
    robot_pose: tuple[float, float, float],
    object_poses: Mapping[str, tuple[float, float, float]],
    *,
    method: str | None = None,
    budget: float | None = None,
    position_tol: float = 0.03,
    heading_tol: float = 0.1,
    registry: Any = None,
):
    """A verified plan for the rest of `task` from the observed state, with the task it
    was planned for (the executor verifies and times against that one); ReplanError if
    there is none."""
    from relotamp.planner.planner import plan_task

    new, _ = observed_task(task, robot_pose, object_poses, position_tol, heading_tol)
    result = plan_task(new, registry=registry, method=method, budget=budget)
    if not result.success or result.plan is None:
        raise ReplanError(f"no plan from the observed state: {result.message}")
    return new, result.plan
