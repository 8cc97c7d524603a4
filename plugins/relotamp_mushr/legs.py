"""A plan cut into legs that each end where the car releases an object (or the plan ends).

The timed trajectory stops the car at the end of every push anyway, so a leg is tracked
exactly as the whole plan would be; between legs the car is at rest, which is where the
executor compares the objects' observed poses with the plan's and re-plans if needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relotamp.geometry.footprint import RobotFootprint
from relotamp.plan.model import PUSH_KINDS, Plan
from relotamp.plan.timing import TimedTrajectory, time_plan
from relotamp.task.model import Task


@dataclass(frozen=True, eq=False)
class Leg:
    first: int  # index in the plan of the leg's first action
    plan: Plan  # the leg as a plan of its own
    trajectory: TimedTrajectory
    expected: dict[str, np.ndarray]  # every object's planned pose (x, y, theta) after the leg
    ends_push: bool

    @property
    def n_actions(self) -> int:
        return len(self.plan.actions)


def split_legs(task: Task, plan: Plan) -> list[Leg]:
    """The legs of `plan`, each timed for the task's robot."""
    robot = task.robot
    fp = RobotFootprint(rear=robot.rear, front=robot.front, width=robot.width)
    state = {o.name: np.array(o.pose.as_tuple(), dtype=float) for o in task.objects}
    legs: list[Leg] = []
    start = 0
    for i, action in enumerate(plan.actions):
        pushing = action.kind in PUSH_KINDS and action.object is not None
        if not (pushing or i == len(plan.actions) - 1):
            continue
        actions = plan.actions[start : i + 1]
        first_segment = next((a.segments[0] for a in actions if a.segments), None)
        leg_start = first_segment.start if first_segment is not None else plan.robot_start
        sub = plan.model_copy(update={"actions": list(actions), "robot_start": leg_start})
        traj = time_plan(sub, robot)
        if pushing:
            if action.object_after is not None:
                state[action.object] = np.array(action.object_after.as_tuple(), dtype=float)
            elif action.face is not None:  # plans of other tools: the object at the bumper
                poly = task.object(action.object).shape.polygon()
                state[action.object] = fp.carried_object_pose(traj.pose[-1], poly, action.face)
        legs.append(Leg(start, sub, traj, {k: v.copy() for k, v in state.items()}, pushing))
        start = i + 1
    return legs
