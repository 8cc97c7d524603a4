"""Rule `obstacle` (and `workspace` beyond a non-rectangular boundary), sample by sample:
the robot footprint and the carried object overlap no fixed piece of the room (a task
obstacle, an occupied map cell, or the bounding box outside the boundary).  The pieces
come from the task (`relotamp.task.room.room_of`), never from the planner."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from relotamp.plan.violations import Violation, runs


def fixed_violations(
    label: str,
    V: np.ndarray,
    pieces,
    fixed: np.ndarray,
    carried: str | None,
    place: Callable[[int, int, str, str, tuple[str, ...]], Violation],
) -> list[Violation]:
    """Violations of polygons `V` (N, K, 2) (the part named `label`) against the fixed
    pieces `fixed` (F, K', 2) described by `pieces`; consecutive samples are one violation."""
    from relotamp.plan.rules.sweeps import overlaps

    if not len(fixed) or not len(V):
        return []
    hit = overlaps(V, fixed)
    objs = () if carried is None else (carried,)
    out: list[Violation] = []
    walls = np.zeros(len(V), dtype=bool)
    for col in np.flatnonzero(hit.any(axis=0)):
        piece = pieces[col]
        if piece.kind == "wall":
            walls |= hit[:, col]
            continue
        what = f"fixed obstacle {piece.name}" if piece.kind == "obstacle" else f"an occupied map cell ({piece.name})"
        for k, n in runs(hit[:, col]):
            out.append(place(k, n, "obstacle", f"{label} overlaps {what}", objs))
    for k, n in runs(walls):
        out.append(place(k, n, "workspace", f"{label} leaves the workspace (beyond its boundary)", objs))
    return out
