"""Rules that relate several fields of a task, each reported with its own field path."""

from __future__ import annotations

from collections import Counter

import numpy as np

from relotamp import limits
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
    from relotamp.geometry import RobotFootprint, polygons_overlap

    issues: list[Issue] = []
    for label, names in (
        ("objects", [o.name for o in task.objects]),
        ("goals", [g.name for g in task.goals]),
        ("obstacles", [o.name for o in task.obstacles]),
    ):
        for dup in _duplicates(names):
            idx = [i for i, n in enumerate(names) if n == dup]
            issues.append(
                Issue(f"{label}[{idx[1]}].name", f"name '{dup}' is used more than once (also {label}[{idx[0]}])")
            )
    issues += assignment_issues(task)
    if issues:
        return issues  # geometry checks below need unique names and a valid assignment

    polys = [o.shape.polygon() for o in task.objects]
    start_v = [p.at(np.array(o.pose.as_tuple())) for p, o in zip(polys, task.objects, strict=True)]
    where = _room_words(task)

    def at(item) -> str:
        return f"at ({item.pose.x:.3f}, {item.pose.y:.3f})"

    def object_outside(i: int) -> str:
        return f"object '{task.objects[i].name}' {at(task.objects[i])} is not inside {where}"

    issues += outside_issues(task, "objects", start_v, object_outside)
    assignment = task.resolved_assignment()
    owner_of = {g: o for o, g in assignment.items()}
    obj_index = {o.name: i for i, o in enumerate(task.objects)}
    owners = [owner_of[g.name] for g in task.goals]
    goal_v = [
        polys[obj_index[owner]].at(np.array(g.pose.as_tuple())) for g, owner in zip(task.goals, owners, strict=True)
    ]

    def goal_outside(i: int) -> str:
        g = task.goals[i]
        return f"goal '{g.name}' (for object '{owners[i]}') {at(g)} puts the object outside {where}"

    issues += outside_issues(task, "goals", goal_v, goal_outside)
    cap = limits.current().max_reported_issues
    for label, items, verts in (("objects", task.objects, start_v), ("goals", task.goals, goal_v)):
        pairs = overlapping_pairs(verts)
        what = "objects overlap at their start poses" if label == "objects" else "goals overlap"
        for i, j in pairs[:cap]:
            issues.append(Issue(f"{label}[{j}].pose", f"{what}: '{items[i].name}' and '{items[j].name}'"))
        if len(pairs) > cap:
            more = len(pairs) - cap
            issues.append(Issue(label, f"... and {more} more overlapping pairs", count=more))
    robot = task.robot
    footprint = RobotFootprint(rear=robot.rear, front=robot.front, width=robot.width).polygon
    robot_v = footprint.at(np.array(robot.start.as_tuple()))
    if _outside(task, robot_v[None])[0]:
        issues.append(Issue("robot.start", "the robot footprint at its start pose is not inside the workspace"))
    hits = polygons_overlap(robot_v[None], _padded(start_v))[0]
    for i in np.flatnonzero(hits):
        issues.append(
            Issue("robot.start", f"the robot footprint at its start pose overlaps object '{task.objects[i].name}'")
        )
    from relotamp.task.fixed_checks import fixed_issues

    return issues + fixed_issues(task, start_v, goal_v, robot_v)


def outside_issues(task: Task, label: str, verts: list[np.ndarray], message) -> list[Issue]:
    """An issue at `label[i].pose` with `message(i)` for each polygon of `verts` that is not
    inside the room (`_outside`)."""
    return [Issue(f"{label}[{i}].pose", message(int(i))) for i in np.flatnonzero(_outside(task, _padded(verts)))]


def _room_words(task: Task) -> str:
    """How messages name the room: 'the W x H m workspace' for the plain rectangle."""
    ws = task.workspace
    return f"the {ws.width} x {ws.height} m workspace" if ws.is_rectangle else "the workspace"


def _outside(task: Task, verts: np.ndarray) -> np.ndarray:
    """(N,) polygons (N, K, 2) not inside the room: beyond its bounding box, or overlapping
    the part of it outside a non-rectangular boundary."""
    from relotamp.geometry import polygons_inside_rect, polygons_overlap

    out = ~polygons_inside_rect(verts, task.workspace.bounds)
    if not task.workspace.is_rectangle:
        from relotamp.task.room import room_of

        walls = room_of(task).pieces_of("wall")
        if walls:
            out |= polygons_overlap(verts, _padded([w.vertices for w in walls])).any(axis=1)
    return out


def _padded(verts: list[np.ndarray]) -> np.ndarray:
    """(N, Kmax, 2): every polygon with its last vertex repeated up to the largest count
    (the same convex polygon), so that one batched call checks them all."""
    k = max(len(v) for v in verts)
    return np.stack([v if len(v) == k else np.concatenate([v, np.repeat(v[-1:], k - len(v), axis=0)]) for v in verts])


#: bounding boxes are grown by this much (m) before the spatial index is asked, so that
#: every pair the exact test could flag (up to its tolerance) is a candidate
BOX_SLACK = 1e-6


def overlapping_pairs(verts: list[np.ndarray]) -> list[tuple[int, int]]:
    """Every (i, j), i < j, in order, of polygons that overlap (`polygons_overlap`): a
    spatial index (shapely's STRtree over bounding boxes) proposes the pairs whose boxes
    meet and the exact batched test decides them; near-linear for spread-out objects."""
    import shapely

    from relotamp.geometry import polygons_overlap_paired

    if len(verts) < 2:
        return []
    P = _padded(verts)
    lo, hi = P.min(axis=1) - BOX_SLACK, P.max(axis=1) + BOX_SLACK
    boxes = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
    a, b = shapely.STRtree(boxes).query(boxes)
    keep = a < b
    a, b = a[keep], b[keep]
    if not len(a):
        return []
    order = np.lexsort((b, a))
    a, b = a[order], b[order]
    hit = polygons_overlap_paired(P[a], P[b])
    return [(int(i), int(j)) for i, j in zip(a[hit], b[hit], strict=True)]
