"""Rules on the path itself: numbers that cannot be sampled (malformed), continuity between
segments, the curvature limits per action kind, and no reverse gear while pushing."""

from __future__ import annotations

import numpy as np

from relotamp.geometry.segments import integrate_pieces
from relotamp.plan.model import PUSH_KINDS, Plan
from relotamp.plan.trajectory import check_plan_numbers
from relotamp.plan.violations import ANGLE_TOL, CURVATURE_RTOL, POSE_TOL, Violation, pose_error, pose_text, runs


def malformed_violations(plan: Plan) -> list[Violation]:
    """A violation per piece whose curvature or length is not a finite number (then nothing
    can be sampled and no other path rule is checked)."""
    return [
        Violation("malformed", f"piece {pi}: {what} is not a finite non-negative number", action=ai, segment=si)
        for ai, si, pi, what in check_plan_numbers(plan)
    ]


def check_continuity(samples, start: np.ndarray, per_action, plan: Plan) -> None:
    """Each segment starts where the previous one ends; the first at the task's start."""
    if not any(a.segments for a in plan.actions):
        return
    act, seg = samples.action, samples.segment
    change = np.flatnonzero((np.diff(act) != 0) | (np.diff(seg) != 0))
    firsts = np.r_[0, change + 1]
    lasts = np.r_[change, len(samples) - 1]
    prev = start
    prev_label = None
    for f, last in zip(firsts, lasts, strict=True):
        ai, si = int(act[f]), int(seg[f])
        p = samples.pose[f]
        d, a = pose_error(p, prev)
        if d > POSE_TOL or a > ANGLE_TOL:
            if prev_label is None:
                msg = f"the first segment starts at {pose_text(p)}, not at the task's robot start {pose_text(prev)}"
            else:
                msg = f"segment starts at {pose_text(p)} but {prev_label} ends at {pose_text(prev)}"
            per_action[ai].append(
                Violation(
                    "continuity",
                    f"{msg} (a jump of {d:.3g} m, {a:.3g} rad)",
                    action=ai,
                    segment=si,
                    s=float(samples.s_action[f]),
                    x=float(p[0]),
                    y=float(p[1]),
                )
            )
        prev = samples.pose[last]
        prev_label = f"action {ai} segment {si}"


def check_pieces(task, plan: Plan, per_action) -> None:
    """Curvature limits per action kind, and no reverse gear while pushing."""
    k_push = (1.0 / task.robot.rho_push) * (1.0 + CURVATURE_RTOL)
    k_transit = (1.0 / task.robot.rho_transit) * (1.0 + CURVATURE_RTOL)
    for ai, action in enumerate(plan.actions):
        pushing = action.kind in PUSH_KINDS
        limit = k_push if pushing else k_transit
        rho = task.robot.rho_push if pushing else task.robot.rho_transit
        label = "rho_p" if pushing else "rho_np"
        flat = []  # (segment, piece, too_curved, reverse, length) of the moving pieces
        for si, seg in enumerate(action.segments):
            for pi, pc in enumerate(seg.pieces):
                if pc.length > 0:
                    flat.append((si, pi, abs(pc.curvature) > limit, pushing and pc.gear < 0, pc))
        if not flat:
            continue
        for col, rule in ((2, "curvature"), (3, "reverse-push")):
            mask = np.array([f[col] for f in flat])
            for k, n in runs(mask):
                si, pi, _, _, pc = flat[k]
                s, pose = piece_start(action, si, pi)
                if rule == "curvature":
                    msg = (
                        f"piece {pi} of segment {si} has curvature {pc.curvature:.6g} 1/m "
                        f"(turning radius {1 / abs(pc.curvature):.4g} m), tighter than "
                        f"{label} = {rho:.4g} m allowed in a {action.kind} action"
                    )
                else:
                    total = sum(f[4].length for f in flat[k : k + n])
                    what = f"{action.kind} of {action.object}" if action.object else action.kind
                    msg = (
                        f"{what} drives in reverse (gear -1) for {total:.3f} m from piece {pi}"
                        f" of segment {si}; the robot may reverse only when not pushing"
                    )
                per_action[ai].append(
                    Violation(
                        rule,
                        msg,
                        action=ai,
                        segment=si,
                        s=s,
                        x=float(pose[0]),
                        y=float(pose[1]),
                        count=n,
                        unit="pieces",
                        objects=(action.object,) if action.object and pushing else (),
                    )
                )


def piece_start(action, segment: int, piece: int) -> tuple[float, np.ndarray]:
    """(s along the action, pose) at the start of piece `piece` of segment `segment`."""
    s = sum(seg.length for seg in action.segments[:segment])
    seg = action.segments[segment]
    pose = np.array(seg.start.as_tuple(), dtype=float)
    for pc in seg.pieces[:piece]:
        pose = integrate_pieces(pose, np.float64(pc.curvature), np.float64(pc.gear * pc.length))
        s += pc.length
    return s, pose
