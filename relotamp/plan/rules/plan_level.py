"""Plan-level rules: task-hash, the plan's robot start (continuity), objects inside the room
at the start (workspace), and the reported metrics."""

from __future__ import annotations

import numpy as np

from relotamp.geometry.collision import polygons_inside_rect
from relotamp.plan.model import Plan, task_hash
from relotamp.plan.violations import ANGLE_TOL, POSE_TOL, VerificationReport, Violation, pose_error, pose_text


def task_hash_violations(task, plan: Plan) -> list[Violation]:
    expected = task_hash(task)
    if plan.meta.task_hash == expected:
        return []
    name = f" '{plan.meta.task_name}'" if plan.meta.task_name else ""
    return [
        Violation(
            "task-hash",
            f"plan was made for a different task{name} (its task_hash "
            f"{plan.meta.task_hash[:12]}... is not this task's {expected[:12]}...)",
        )
    ]


def robot_start_violations(plan: Plan, start: np.ndarray) -> list[Violation]:
    d, a = pose_error(plan.robot_start.as_tuple(), start)
    if d <= POSE_TOL and a <= ANGLE_TOL:
        return []
    return [
        Violation(
            "continuity",
            f"plan.robot_start {pose_text(plan.robot_start.as_tuple())} is not the task's "
            f"robot start {pose_text(start)} ({d:.3g} m, {a:.3g} rad off)",
            x=plan.robot_start.x,
            y=plan.robot_start.y,
        )
    ]


def objects_outside_at_start(task, polys, state, loose) -> list[Violation]:
    """Objects outside the room at the start (the task loader checks this too)."""
    out = []
    for j, o in enumerate(task.objects):
        if not polygons_inside_rect(polys[j].at(state[j])[None], loose)[0]:
            out.append(
                Violation(
                    "workspace",
                    f"object {o.name} is outside the workspace at its start pose",
                    x=o.pose.x,
                    y=o.pose.y,
                    objects=(o.name,),
                )
            )
    return out


def metric_violations(plan: Plan, report: VerificationReport) -> list[Violation]:
    """Reported metrics must be what the actions add up to (benchmarks read them)."""
    m = plan.metrics
    recomputed = {
        "pushing_length": report.pushing_length,
        "path_length": report.path_length,
        "n_actions": len(plan.actions),
        "n_prerelocations": sum(a.kind == "prerelocation" for a in plan.actions),
        "n_obstacle_relocations": sum(a.kind == "obstacle_relocation" for a in plan.actions),
    }
    out = []
    for name, value in recomputed.items():
        claimed = getattr(m, name)
        if abs(claimed - value) > 1e-6 * max(1.0, abs(value)):
            out.append(Violation("metrics", f"metrics.{name} says {claimed:g} but the actions give {value:g}"))
    return out
