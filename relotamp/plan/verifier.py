"""The independent plan verifier.

`verify_plan(task, plan)` re-samples the plan from its segment parameters (start pose and
constant-curvature pieces) with `relotamp.plan.trajectory.sample_plan`, tracks every
object's true pose through the actions, and checks the rules of a valid plan without using
any planner code:

rule            what is checked
--------------  -------------------------------------------------------------------------
task-hash       `plan.meta.task_hash` is the hash of this task
continuity      plan.robot_start and the first segment's start equal task.robot.start, and
                each segment starts where the previous one ends (1e-6 m, 1e-6 rad)
curvature       |curvature| <= 1/rho_p on push-kind actions, <= 1/rho_np on transits
                (relative tolerance 1e-9)
reverse-push    no reverse gear while pushing
action          a push-kind action names an object of the task and one of its faces
contact         the pushed object is at the bumper when the push starts (its tracked pose
                equals carried_object_pose(robot pose, polygon, face), 1e-6 m and 1e-6 rad
                modulo the polygon's symmetry period)
object-moved    transits name no object, face or object poses; object_before/object_after
                of a push agree with the tracked poses (1e-6, modulo symmetry)
collision       the robot footprint and the carried object overlap no other object at any
                sample (<= `spacing` apart, end points included); robot-carried contact is
                expected and ignored; touching is not overlapping
workspace       the footprint, the carried object and every object stay inside the room
goal            every object ends within position_tol / heading_tol of its assigned goal
                (heading modulo the shape's symmetry, or against the goal's explicit
                `orientations` when given)
malformed       a piece curvature or length is not a finite number (nothing is sampled)
metrics         the plan's reported lengths and counts equal those recomputed from its actions

A pushed object is carried rigidly: during a push its pose *is* the carried pose, with its
true heading kept (a square pushed on face 3 after a quarter turn of tracking keeps its
marking).  A push that starts away from its object is reported as `contact`; the rest of the
plan is then judged with the object where the plan puts it, so that one root cause does not
become a cascade of consequences.

Touching contacts: the continuity and contact tolerances admit poses 1e-6 m off, so a
penetration of up to `CONTACT_TOL` = 1e-6 m (along the best separating axis) and a wall
excursion of up to 1e-6 m count as touching, not as overlap.

Consecutive samples of the same violation (same rule and objects) in the same action are
collapsed into one `Violation` at the first place, with the number of samples in `count`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from relotamp.geometry.collision import pad_polygons, polygons_inside_rect, polygons_overlap
from relotamp.geometry.footprint import RobotFootprint
from relotamp.geometry.polygon import ConvexPolygon
from relotamp.geometry.se2 import angle_distance, transform_points, wrap_angle
from relotamp.geometry.segments import integrate_pieces
from relotamp.plan.model import PUSH_KINDS, Plan, task_hash
from relotamp.plan.trajectory import check_plan_numbers, sample_plan

POSE_TOL = 1e-6
"""Position tolerance (m) of continuity, contact and object_before/object_after."""
ANGLE_TOL = 1e-6
"""Heading tolerance (rad) of continuity, contact and object_before/object_after."""
CURVATURE_RTOL = 1e-9
"""Relative tolerance on the curvature limits 1/rho."""
CONTACT_TOL = 1e-6
"""Penetration (m) that still counts as touching, consistent with `POSE_TOL`."""

RULES = (
    "task-hash",
    "continuity",
    "curvature",
    "reverse-push",
    "action",
    "contact",
    "object-moved",
    "collision",
    "workspace",
    "goal",
    "metrics",
    "malformed",
)


@dataclass(frozen=True)
class Violation:
    """One broken rule, at one place of the plan.

    `action` is the action index (None for plan-level rules: task-hash, the plan's robot
    start, goals, objects outside the room at the start); `segment` the segment index within
    the action; `s` the travelled length along the action (m) and `x`, `y` the rear-axle
    position there (for a goal, the object's final position).  `count` consecutive samples
    (or pieces, see `unit`) showed the same violation.
    """

    rule: str
    message: str
    action: int | None = None
    segment: int | None = None
    s: float | None = None
    x: float | None = None
    y: float | None = None
    count: int = 1
    objects: tuple[str, ...] = ()
    unit: str = "samples"

    def place(self) -> str:
        parts = ["plan" if self.action is None else f"action {self.action}"]
        if self.segment is not None:
            parts.append(f"segment {self.segment}")
        if self.s is not None:
            parts.append(f"s={self.s:.3f} m")
        if self.x is not None and self.y is not None:
            parts.append(f"at ({self.x:.3f}, {self.y:.3f})")
        return ", ".join(parts)

    def format(self) -> str:
        more = f" ({self.count} consecutive {self.unit})" if self.count > 1 else ""
        return f"{self.place()}: {self.rule}: {self.message}{more}"


@dataclass
class VerificationReport:
    """The verifier's verdict: `ok` iff there are no violations."""

    violations: list[Violation] = field(default_factory=list)
    n_actions: int = 0
    n_objects: int = 0
    n_samples: int = 0
    path_length: float = 0.0
    pushing_length: float = 0.0
    spacing: float = 0.01
    elapsed: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def rules(self) -> set[str]:
        """The rule codes that are broken."""
        return {v.rule for v in self.violations}

    def by_rule(self, rule: str) -> list[Violation]:
        return [v for v in self.violations if v.rule == rule]

    def summary(self) -> str:
        if self.ok:
            return (
                f"OK: {self.n_actions} actions, {self.path_length:.3f} m path "
                f"({self.pushing_length:.3f} m pushing), {self.n_objects} objects at their goals; "
                f"{self.n_samples} samples at <= {self.spacing:g} m checked in {self.elapsed:.3f} s"
            )
        return f"INVALID: {len(self.violations)} violation(s) of {', '.join(sorted(self.rules))}"

    def format(self) -> str:
        return "\n".join([*(v.format() for v in self.violations), self.summary()])


# ----------------------------------------------------------------------------- helpers
def _shape_polygon(shape) -> ConvexPolygon:
    if shape.square is not None:
        return ConvexPolygon.square(shape.square)
    return ConvexPolygon.from_vertices(shape.vertices)


def _footprint_vertices(robot) -> np.ndarray:
    """Footprint rectangle (4, 2), CCW, in the rear-axle frame.  Built here rather than with
    `RobotFootprint.polygon` because the task allows rear = 0 (origin on the boundary)."""
    hw = 0.5 * robot.width
    return np.array([[robot.front, -hw], [robot.front, hw], [-robot.rear, hw], [-robot.rear, -hw]], dtype=float)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each run of True in a 1-D bool array."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]]).astype(np.int8)
    d = np.diff(m)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, ends, strict=True)]


def _overlaps(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(N, M) bool: A[i] penetrates B[j] deeper than CONTACT_TOL.

    `polygons_overlap` (exact, batched) finds the intersecting pairs; only those few get the
    penetration depth, so contacts within the pose tolerances count as touching.
    """
    N, M = A.shape[0], B.shape[0]
    if N == 0 or M == 0:
        return np.zeros((N, M), dtype=bool)
    hit = polygons_overlap(A, B)
    i, j = np.nonzero(hit)
    if i.size:
        hit[i, j] = _penetration_paired(A[i], B[j]) > CONTACT_TOL
    return hit


def _axes(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit edge normals (N, K, 2) and offsets (N, K); padding edges never separate."""
    e = np.roll(P, -1, axis=1) - P
    length = np.hypot(e[..., 0], e[..., 1])
    zero = length <= 0
    n = np.stack([e[..., 1], -e[..., 0]], axis=-1) / np.where(zero, 1.0, length)[..., None]
    c = np.einsum("nkd,nkd->nk", n, P)
    return np.where(zero[..., None], 0.0, n), np.where(zero, np.inf, c)


def _penetration_paired(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(P,) penetration depth of intersecting convex polygon pairs A[p], B[p]: minus the
    largest separating-axis gap over the edge normals of both (> 0 iff they overlap)."""
    nA, cA = _axes(A)
    nB, cB = _axes(B)
    gap_a = (np.einsum("pkd,pjd->pkj", nA, B).min(axis=2) - cA).max(axis=1)
    gap_b = (np.einsum("pkd,pjd->pkj", nB, A).min(axis=2) - cB).max(axis=1)
    return -np.maximum(gap_a, gap_b)


def _pose_text(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f})"


def _pose_error(a, b, period: float = 2 * math.pi) -> tuple[float, float]:
    d = math.hypot(a[0] - b[0], a[1] - b[1])
    return d, float(angle_distance(a[2], b[2], period))


def _check_tolerance(name: str, value: float, positive: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        need = "positive" if positive else "non-negative"
        raise ValueError(f"{name} must be a finite {need} number, got {value}")
    return value


# ----------------------------------------------------------------------------- verifier
def verify_plan(
    task,
    plan: Plan,
    position_tol: float = 0.01,
    heading_tol: float = 0.02,
    spacing: float = 0.01,
) -> VerificationReport:
    """Check `plan` against `task` (see the module docstring for the rules).

    Raises ValueError only for invalid tolerances or spacing; every problem of the plan is
    a `Violation` in the report.
    """
    t0 = time.perf_counter()
    position_tol = _check_tolerance("position_tol", position_tol)
    heading_tol = _check_tolerance("heading_tol", heading_tol)
    spacing = _check_tolerance("spacing", spacing, positive=True)

    report = VerificationReport(n_actions=len(plan.actions), n_objects=len(task.objects), spacing=spacing)
    plan_level: list[Violation] = []
    per_action: list[list[Violation]] = [[] for _ in plan.actions]
    report.path_length = sum(a.length for a in plan.actions)
    report.pushing_length = sum(a.length for a in plan.actions if a.kind in PUSH_KINDS)

    # --- plan-level facts
    plan_level += _metric_violations(plan, report)
    expected = task_hash(task)
    if plan.meta.task_hash != expected:
        name = f" '{plan.meta.task_name}'" if plan.meta.task_name else ""
        plan_level.append(
            Violation(
                "task-hash",
                f"plan was made for a different task{name} (its task_hash "
                f"{plan.meta.task_hash[:12]}... is not this task's {expected[:12]}...)",
            )
        )
    start = np.array(task.robot.start.as_tuple(), dtype=float)
    d, a = _pose_error(plan.robot_start.as_tuple(), start)
    if d > POSE_TOL or a > ANGLE_TOL:
        plan_level.append(
            Violation(
                "continuity",
                f"plan.robot_start {_pose_text(plan.robot_start.as_tuple())} is not the task's "
                f"robot start {_pose_text(start)} ({d:.3g} m, {a:.3g} rad off)",
                x=plan.robot_start.x,
                y=plan.robot_start.y,
            )
        )

    names = [o.name for o in task.objects]
    index = {n: i for i, n in enumerate(names)}
    polys = [_shape_polygon(o.shape) for o in task.objects]
    state = [np.array(o.pose.as_tuple(), dtype=float) for o in task.objects]
    last_moved: dict[str, int] = {}
    bounds = task.workspace.bounds
    loose = (
        bounds[0] - CONTACT_TOL,
        bounds[1] - CONTACT_TOL,
        bounds[2] + CONTACT_TOL,
        bounds[3] + CONTACT_TOL,
    )
    fp = _footprint_vertices(task.robot)
    carrier = RobotFootprint(
        rear=task.robot.rear or 1.0, front=task.robot.front, width=task.robot.width
    )  # rear does not enter the carried pose; RobotFootprint wants rear > 0

    # Objects inside the room at the start (the task loader checks this too).
    for j, o in enumerate(task.objects):
        if not polygons_inside_rect(polys[j].at(state[j])[None], loose)[0]:
            plan_level.append(
                Violation(
                    "workspace",
                    f"object {o.name} is outside the workspace at its start pose",
                    x=o.pose.x,
                    y=o.pose.y,
                    objects=(o.name,),
                )
            )

    # --- numbers that cannot be sampled
    bad = check_plan_numbers(plan)
    if bad:
        for ai, si, pi, what in bad:
            per_action[ai].append(
                Violation(
                    "malformed",
                    f"piece {pi}: {what} is not a finite non-negative number",
                    action=ai,
                    segment=si,
                )
            )
        report.violations = plan_level + [v for vs in per_action for v in vs]
        report.violations.append(Violation("malformed", "the path cannot be sampled; no other rule was checked"))
        report.elapsed = time.perf_counter() - t0
        return report

    samples = sample_plan(plan, spacing, merge_joins=False)
    report.n_samples = len(samples) if any(a.segments for a in plan.actions) else 0

    _check_continuity(samples, start, per_action, plan)
    _check_pieces(task, plan, per_action)

    # --- actions in order: structure, contact, tracking, collisions, workspace
    for ai, action in enumerate(plan.actions):
        out = per_action[ai]
        sl = samples.action_slice(ai)
        P = samples.pose[sl]
        seg_of = samples.segment[sl]
        s_of = samples.s_action[sl]
        carried: int | None = None
        X_carried = None

        if action.kind == "transit":
            named = []
            if action.object is not None:
                named.append(f"names object '{action.object}'")
            if action.face is not None:
                named.append(f"gives face {action.face}")
            if action.object_before is not None or action.object_after is not None:
                named.append("gives object_before/object_after")
            if named:
                out.append(
                    Violation(
                        "object-moved",
                        f"transit action {' and '.join(named)}; only push actions may move an object",
                        action=ai,
                        objects=(action.object,) if action.object else (),
                    )
                )
        else:
            carried = _push_target(task, action, ai, index, polys, out)

        if carried is not None:
            name = names[carried]
            poly = polys[carried]
            period = poly.symmetry_period
            before = state[carried]
            out += _field_mismatch(action.object_before, before, period, name, ai, "before")
            if len(P):
                Xc = carrier.carried_object_pose(P, poly, action.face)
                d, a = _pose_error(Xc[0], before, period)
                if d > POSE_TOL or a > ANGLE_TOL:
                    out.append(
                        Violation(
                            "contact",
                            f"{action.kind} of {name} on face {action.face} does not start at "
                            f"the bumper: the carried pose would be {_pose_text(Xc[0])} but "
                            f"{name} is at {_pose_text(before)} ({d:.3g} m, {a:.3g} rad off)",
                            action=ai,
                            segment=int(seg_of[0]),
                            s=float(s_of[0]),
                            x=float(P[0, 0]),
                            y=float(P[0, 1]),
                            objects=(name,),
                        )
                    )
                # keep the object's true heading (it may differ by a symmetry rotation)
                delta = period * round(float(wrap_angle(before[2] - Xc[0, 2])) / period)
                Xc[:, 2] = wrap_angle(Xc[:, 2] + delta)
                X_carried = Xc
                state[carried] = Xc[-1].copy()
                last_moved[name] = ai
            out += _field_mismatch(action.object_after, state[carried], period, name, ai, "after")

        if not len(P):
            continue
        others = [j for j in range(len(names)) if j != carried]
        B = pad_polygons([polys[j].at(state[j]) for j in others]) if others else np.zeros((0, 3, 2))
        parts = [("robot footprint", transform_points(P, fp))]
        if X_carried is not None:
            parts.append((f"pushed object {names[carried]}", polys[carried].at(X_carried)))

        def place(
            k: int,
            n: int,
            rule: str,
            msg: str,
            objs: tuple[str, ...],
            ai=ai,
            P=P,
            seg_of=seg_of,
            s_of=s_of,
        ) -> Violation:
            return Violation(
                rule,
                msg,
                action=ai,
                segment=int(seg_of[k]),
                s=float(s_of[k]),
                x=float(P[k, 0]),
                y=float(P[k, 1]),
                count=n,
                objects=objs,
            )

        for label, V in parts:
            hit = _overlaps(V, B)
            for col in np.flatnonzero(hit.any(axis=0)):
                other = names[others[col]]
                for k, n in _runs(hit[:, col]):
                    objs = (other,) if label == "robot footprint" else (names[carried], other)
                    out.append(place(k, n, "collision", f"{label} overlaps object {other}", objs))
            inside = polygons_inside_rect(V, loose)
            for k, n in _runs(~inside):
                objs = () if label == "robot footprint" else (names[carried],)
                out.append(place(k, n, "workspace", f"{label} leaves the workspace", objs))

    # --- goals
    goals: list[Violation] = []
    assignment = task.resolved_assignment()
    for j, o in enumerate(task.objects):
        final = state[j]
        moved = f"last pushed by action {last_moved[o.name]}" if o.name in last_moved else "never pushed"
        goal_name = assignment.get(o.name)
        try:
            goal = task.goal(goal_name) if goal_name is not None else None
        except KeyError:
            goal = None
        if goal is None:
            goals.append(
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
            goals.append(
                Violation(
                    "goal",
                    f"object {o.name} ends at {_pose_text(final)}, {d:.4f} m and {a:.4f} rad from "
                    f"its goal {goal.name} {_pose_text(gp)} (tolerance {position_tol:g} m, "
                    f"{heading_tol:g} rad {how}; {moved})",
                    x=float(final[0]),
                    y=float(final[1]),
                    objects=(o.name,),
                )
            )

    ordered = []
    for vs in per_action:
        ordered += sorted(vs, key=lambda v: -1.0 if v.s is None else v.s)
    report.violations = plan_level + ordered + goals
    report.elapsed = time.perf_counter() - t0
    return report


def _field_mismatch(claimed, actual, period: float, name: str, ai: int, when: str) -> list:
    """A violation if an action's object_before/object_after disagrees with the tracked pose."""
    if claimed is None:
        return []
    d, a = _pose_error(claimed.as_tuple(), actual, period)
    if d <= POSE_TOL and a <= ANGLE_TOL:
        return []
    where = f"{name} is at" if when == "before" else f"the push leaves {name} at"
    return [
        Violation(
            "object-moved",
            f"object_{when} of {name} says {_pose_text(claimed.as_tuple())} but {where} "
            f"{_pose_text(actual)} ({d:.3g} m, {a:.3g} rad off)",
            action=ai,
            x=float(actual[0]),
            y=float(actual[1]),
            objects=(name,),
        )
    ]


def _push_target(task, action, ai: int, index, polys, out: list[Violation]) -> int | None:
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


def _check_continuity(samples, start: np.ndarray, per_action, plan: Plan) -> None:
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
        d, a = _pose_error(p, prev)
        if d > POSE_TOL or a > ANGLE_TOL:
            if prev_label is None:
                msg = f"the first segment starts at {_pose_text(p)}, not at the task's robot start {_pose_text(prev)}"
            else:
                msg = f"segment starts at {_pose_text(p)} but {prev_label} ends at {_pose_text(prev)}"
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


def _check_pieces(task, plan: Plan, per_action) -> None:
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
            for k, n in _runs(mask):
                si, pi, _, _, pc = flat[k]
                s, pose = _piece_start(action, si, pi)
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


def _piece_start(action, segment: int, piece: int) -> tuple[float, np.ndarray]:
    """(s along the action, pose) at the start of piece `piece` of segment `segment`."""
    s = sum(seg.length for seg in action.segments[:segment])
    seg = action.segments[segment]
    pose = np.array(seg.start.as_tuple(), dtype=float)
    for pc in seg.pieces[:piece]:
        pose = integrate_pieces(pose, np.float64(pc.curvature), np.float64(pc.gear * pc.length))
        s += pc.length
    return s, pose


def _metric_violations(plan: Plan, report: VerificationReport) -> list[Violation]:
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
