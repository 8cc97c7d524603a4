"""The goal rule: every object ends within the position and heading tolerances of its
assigned goal (heading modulo the shape's symmetry, or against the goal's explicit
`orientations`)."""

from __future__ import annotations

import math

import numpy as np

from relotamp.geometry.se2 import angle_distance
from relotamp.plan.violations import Violation, pose_text


def goal_violations(task, final_poses, polys, last_moved: dict[str, int], position_tol, heading_tol) -> list[Violation]:
    out: list[Violation] = []
    assignment = task.resolved_assignment()
    for j, o in enumerate(task.objects):
        final = final_poses[j]
        moved = f"last pushed by action {last_moved[o.name]}" if o.name in last_moved else "never pushed"
        goal_name = assignment.get(o.name)
        try:
            goal = task.goal(goal_name) if goal_name is not None else None
        except KeyError:
            goal = None
        if goal is None:
            out.append(
                Violation(
                    "goal",
                    f"object {o.name} has no assigned goal in the task",
                    x=final[0],
                    y=final[1],
                    objects=(o.name,),
                )
            )
            continue
        gp = goal.pose.as_tuple()
        d = math.hypot(final[0] - gp[0], final[1] - gp[1])
        if goal.orientations:
            a = float(np.min(angle_distance(final[2], np.asarray(goal.orientations, dtype=float))))
            how = "of the goal's accepted orientations"
        else:
            a = float(angle_distance(final[2], gp[2], polys[j].symmetry_period))
            how = "modulo the shape's symmetry"
        if d > position_tol or a > heading_tol:
            out.append(
                Violation(
                    "goal",
                    f"object {o.name} ends at {pose_text(final)}, {d:.4f} m and {a:.4f} rad from "
                    f"its goal {goal.name} {pose_text(gp)} (tolerance {position_tol:g} m, "
                    f"{heading_tol:g} rad {how}; {moved})",
                    x=float(final[0]),
                    y=float(final[1]),
                    objects=(o.name,),
                )
            )
    return out
