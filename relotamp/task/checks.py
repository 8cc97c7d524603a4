"""Rules that relate several fields of a task, each reported with its own field path."""

from __future__ import annotations

from collections import Counter

import numpy as np

from relotamp.errors import Issue
from relotamp.task.model import Task


def _duplicates(names: list[str]) -> list[str]:
    return [n for n, c in Counter(names).items() if c > 1]


def assignment_issues(task: Task) -> list[Issue]:
    """The assignment must be a bijection between the objects and the goals."""
    issues: list[Issue] = []
    objects = [o.name for o in task.objects]
    goals = [g.name for g in task.goals]
    if len(objects) != len(goals):
        issues.append(
            Issue(
                "goals", f"there are {len(objects)} objects but {len(goals)} goals; each object needs exactly one goal"
            )
        )
    assignment = task.resolved_assignment()
    path = "assignment"
    if task.assignment is None or task.assignment == "by_name":
        missing = [o for o in objects if o not in goals]
        if task.assignment == "by_name" and missing:
            issues.append(Issue(path, f"by_name: no goal named like object(s) {', '.join(missing)}"))
        return issues
    for obj, goal in assignment.items():
        if obj not in objects:
            issues.append(Issue(f"{path}.{obj}", f"'{obj}' is not an object name (objects: {', '.join(objects)})"))
        if goal not in goals:
            issues.append(Issue(f"{path}.{obj}", f"'{goal}' is not a goal name (goals: {', '.join(goals)})"))
    unassigned = [o for o in objects if o not in assignment]
    if unassigned:
        issues.append(Issue(path, f"not a bijection: object(s) {', '.join(unassigned)} have no goal"))
    targets = Counter(assignment.values())
    shared = [g for g, c in targets.items() if c > 1]
    if shared:
        issues.append(Issue(path, f"not a bijection: goal(s) {', '.join(shared)} are assigned to more than one object"))
    unused = [g for g in goals if g not in targets]
    if unused and not unassigned:
        issues.append(Issue(path, f"not a bijection: goal(s) {', '.join(unused)} are assigned to no object"))
    return issues


def task_issues(task: Task) -> list[Issue]:
    """Every cross-field rule a task breaks (empty when the task is valid)."""
    from relotamp.geometry import RobotFootprint, polygons_inside_rect, polygons_overlap

    issues: list[Issue] = []
    for label, names in (("objects", [o.name for o in task.objects]), ("goals", [g.name for g in task.goals])):
        for dup in _duplicates(names):
            idx = [i for i, n in enumerate(names) if n == dup]
            issues.append(
                Issue(f"{label}[{idx[1]}].name", f"name '{dup}' is used more than once (also {label}[{idx[0]}])")
            )
    issues += assignment_issues(task)
    if issues:
        return issues  # geometry checks below need unique names and a valid assignment

    bounds = task.workspace.bounds
    w, h = task.workspace.width, task.workspace.height
    polys = [o.shape.polygon() for o in task.objects]
    start_v = [p.at(np.array(o.pose.as_tuple())) for p, o in zip(polys, task.objects, strict=True)]
    for i, (o, verts) in enumerate(zip(task.objects, start_v, strict=True)):
        if not polygons_inside_rect(verts[None], bounds)[0]:
            issues.append(
                Issue(
                    f"objects[{i}].pose",
                    f"object '{o.name}' at ({o.pose.x:.3f}, {o.pose.y:.3f}) is not inside the {w} x {h} m workspace",
                )
            )
    assignment = task.resolved_assignment()
    obj_index = {o.name: i for i, o in enumerate(task.objects)}
    goal_v = []
    for gi, g in enumerate(task.goals):
        owner = next(o for o, gn in assignment.items() if gn == g.name)
        verts = polys[obj_index[owner]].at(np.array(g.pose.as_tuple()))
        goal_v.append(verts)
        if not polygons_inside_rect(verts[None], bounds)[0]:
            issues.append(
                Issue(
                    f"goals[{gi}].pose",
                    f"goal '{g.name}' (for object '{owner}') at ({g.pose.x:.3f}, {g.pose.y:.3f}) puts the object outside the {w} x {h} m workspace",
                )
            )
    for label, items, verts in (("objects", task.objects, start_v), ("goals", task.goals, goal_v)):
        hits = _overlaps(verts, verts, polygons_overlap)
        for i in range(len(items)):
            for j in range(i + 1, len(items)):
                if hits[i, j]:
                    what = "objects overlap at their start poses" if label == "objects" else "goals overlap"
                    issues.append(Issue(f"{label}[{j}].pose", f"{what}: '{items[i].name}' and '{items[j].name}'"))
    robot = task.robot
    footprint = RobotFootprint(rear=robot.rear, front=robot.front, width=robot.width).polygon
    robot_v = footprint.at(np.array(robot.start.as_tuple()))
    if not polygons_inside_rect(robot_v[None], bounds)[0]:
        issues.append(Issue("robot.start", "the robot footprint at its start pose is not inside the workspace"))
    for o, hit in zip(task.objects, _overlaps([robot_v], start_v, polygons_overlap)[0], strict=True):
        if hit:
            issues.append(Issue("robot.start", f"the robot footprint at its start pose overlaps object '{o.name}'"))
    return issues


def _overlaps(a: list[np.ndarray], b: list[np.ndarray], polygons_overlap) -> np.ndarray:
    """(len(a), len(b)) bool: one batched call when the polygons have equal vertex counts
    (every benchmark room: a scenario checks thousands of tasks), else pair by pair."""
    if len({len(v) for v in a}) == 1 and len({len(v) for v in b}) == 1:
        return np.asarray(polygons_overlap(np.stack(a), np.stack(b)))
    return np.array([[bool(polygons_overlap(p[None], q[None])[0, 0]) for q in b] for p in a], dtype=bool).reshape(
        len(a), len(b)
    )
