"""Rules on what actions say and do: the object a push names (action), a transit moving
nothing and object_before/after agreeing with the tracked poses (object-moved), a push
starting at the bumper (contact); and the tracking of the carried object through a push."""

from __future__ import annotations

import numpy as np

from relotamp.geometry.footprint import RobotFootprint
from relotamp.geometry.se2 import wrap_angle
from relotamp.plan.violations import ANGLE_TOL, POSE_TOL, Violation, pose_error, pose_text


def transit_field_violations(action, ai: int) -> list[Violation]:
    """A transit names no object, face or object poses: only pushes move objects."""
    named = []
    if action.object is not None:
        named.append(f"names object '{action.object}'")
    if action.face is not None:
        named.append(f"gives face {action.face}")
    if action.object_before is not None or action.object_after is not None:
        named.append("gives object_before/object_after")
    if not named:
        return []
    return [
        Violation(
            "object-moved",
            f"transit action {' and '.join(named)}; only push actions may move an object",
            action=ai,
            objects=(action.object,) if action.object else (),
        )
    ]


def track_push(
    action, ai: int, name: str, poly, before: np.ndarray, P: np.ndarray, seg_of, s_of, carrier: RobotFootprint
) -> tuple[list[Violation], np.ndarray | None]:
    """(violations, carried poses (S, 3) or None) of a push of object `name` (at `before`)
    along robot poses P: object_before and contact at the start, object_after at the end.
    The carried object keeps its true heading (it may differ from the carried pose by a
    symmetry rotation)."""
    period = poly.symmetry_period
    out = field_mismatch(action.object_before, before, period, name, ai, "before")
    if not len(P):
        return out + field_mismatch(action.object_after, before, period, name, ai, "after"), None
    Xc = carrier.carried_object_pose(P, poly, action.face)
    d, a = pose_error(Xc[0], before, period)
    if d > POSE_TOL or a > ANGLE_TOL:
        out.append(
            Violation(
                "contact",
                f"{action.kind} of {name} on face {action.face} does not start at "
                f"the bumper: the carried pose would be {pose_text(Xc[0])} but "
                f"{name} is at {pose_text(before)} ({d:.3g} m, {a:.3g} rad off)",
                action=ai,
                segment=int(seg_of[0]),
                s=float(s_of[0]),
                x=float(P[0, 0]),
                y=float(P[0, 1]),
                objects=(name,),
            )
        )
    delta = period * round(float(wrap_angle(before[2] - Xc[0, 2])) / period)
    Xc[:, 2] = wrap_angle(Xc[:, 2] + delta)
    out += field_mismatch(action.object_after, Xc[-1], period, name, ai, "after")
    return out, Xc


def field_mismatch(claimed, actual, period: float, name: str, ai: int, when: str) -> list:
    """A violation if an action's object_before/object_after disagrees with the tracked pose."""
    if claimed is None:
        return []
    d, a = pose_error(claimed.as_tuple(), actual, period)
    if d <= POSE_TOL and a <= ANGLE_TOL:
        return []
    where = f"{name} is at" if when == "before" else f"the push leaves {name} at"
    return [
        Violation(
            "object-moved",
            f"object_{when} of {name} says {pose_text(claimed.as_tuple())} but {where} "
            f"{pose_text(actual)} ({d:.3g} m, {a:.3g} rad off)",
            action=ai,
            x=float(actual[0]),
            y=float(actual[1]),
            objects=(name,),
        )
    ]


def push_target(task, action, ai: int, index, polys, out: list[Violation]) -> int | None:
    """Index of the object a push-kind action carries, or None (with a violation)."""
    if action.object is None:
        out.append(Violation("action", f"{action.kind} action names no object", action=ai))
        return None
    if action.object not in index:
        known = ", ".join(index) or "none"
        out.append(
            Violation(
                "action",
                f"{action.kind} action names '{action.object}', which is not an object of the task (objects: {known})",
                action=ai,
                objects=(action.object,),
            )
        )
        return None
    j = index[action.object]
    K = polys[j].num_faces
    if action.face is None or not 0 <= action.face < K:
        what = "gives no face" if action.face is None else f"gives face {action.face}"
        out.append(
            Violation(
                "action",
                f"{action.kind} of {action.object} {what}; {action.object} has faces 0 to {K - 1}",
                action=ai,
                objects=(action.object,),
            )
        )
        return None
    return j
