"""The rules of a task's fixed geometry: every obstacle inside the room, and no object,
goal or robot start overlapping an obstacle or an occupied map cell ("overlap" is
positive-area intersection: touching is allowed, as everywhere in the checks)."""

from __future__ import annotations

import numpy as np

from relotamp import limits
from relotamp.errors import Issue


def fixed_issues(task, start_v: list[np.ndarray], goal_v: list[np.ndarray], robot_v: np.ndarray) -> list[Issue]:
    """Problems with the obstacles and the map (objects' start and goal polygons given)."""
    from relotamp.geometry import polygons_overlap
    from relotamp.task.checks import _padded, outside_issues
    from relotamp.task.room import room_of

    issues: list[Issue] = []
    if task.obstacles:
        obst_v = [o.shape.polygon().at(np.array(o.pose.as_tuple())) for o in task.obstacles]
        obstacles = task.obstacles

        def message(i: int) -> str:
            o = obstacles[i]
            return f"obstacle '{o.name}' at ({o.pose.x:.3f}, {o.pose.y:.3f}) is not inside the workspace"

        issues += outside_issues(task, "obstacles", obst_v, message)
    pieces = room_of(task).pieces_of("obstacle", "map")
    if not pieces:
        return issues
    fixed = _padded([p.vertices for p in pieces])
    owners = task.resolved_assignment()
    goal_owner = {g: o for o, g in owners.items()}
    checks = [
        *[
            (f"objects[{i}].pose", f"object '{o.name}'", v)
            for i, (o, v) in enumerate(zip(task.objects, start_v, strict=True))
        ],
        *[
            (f"goals[{i}].pose", f"goal '{g.name}' (for object '{goal_owner.get(g.name, '?')}')", v)
            for i, (g, v) in enumerate(zip(task.goals, goal_v, strict=True))
        ],
        ("robot.start", "the robot footprint at its start pose", robot_v),
    ]
    hits = polygons_overlap(_padded([c[2] for c in checks]), fixed)
    cap = limits.current().max_reported_issues
    rows, cols = np.nonzero(hits)
    for r, c in list(zip(rows.tolist(), cols.tolist(), strict=True))[:cap]:
        path, what, _ = checks[r]
        issues.append(Issue(path, f"{what} overlaps {_describe(pieces[c])}"))
    if len(rows) > cap:
        issues.append(
            Issue("obstacles", f"... and {len(rows) - cap} more overlaps with fixed obstacles", count=len(rows) - cap)
        )
    return issues


def _describe(piece) -> str:
    if piece.kind == "obstacle":
        return f"obstacle '{piece.name}'"
    lo, hi = piece.vertices.min(axis=0), piece.vertices.max(axis=0)
    return f"an occupied area of the map ({piece.name}: x {lo[0]:.3f}..{hi[0]:.3f}, y {lo[1]:.3f}..{hi[1]:.3f})"
