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
                (its bounding box, and its boundary polygon when it has one)
obstacle        the footprint and the carried object overlap no fixed obstacle and no
                occupied cell of the task's map (touching is allowed)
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

Each rule family is one module of `relotamp.plan.rules`; this module runs them in order and
tracks the objects' poses between them.
"""

from __future__ import annotations

import math
import time

import numpy as np

from relotamp.geometry.footprint import RobotFootprint
from relotamp.plan.model import PUSH_KINDS, Plan
from relotamp.plan.rules.goals import goal_violations
from relotamp.plan.rules.pieces import check_continuity, check_pieces, malformed_violations
from relotamp.plan.rules.plan_level import (
    metric_violations,
    objects_outside_at_start,
    robot_start_violations,
    task_hash_violations,
)
from relotamp.plan.rules.pushes import push_target, track_push, transit_field_violations
from relotamp.plan.rules.sweeps import sweep_violations
from relotamp.plan.trajectory import sample_plan
from relotamp.plan.violations import (
    ANGLE_TOL,
    CONTACT_TOL,
    CURVATURE_RTOL,
    POSE_TOL,
    RULES,
    VerificationReport,
    Violation,
)
from relotamp.task.room import room_of

__all__ = [
    "ANGLE_TOL",
    "CONTACT_TOL",
    "CURVATURE_RTOL",
    "POSE_TOL",
    "RULES",
    "VerificationReport",
    "Violation",
    "verify_plan",
]


def _check_tolerance(name: str, value: float, positive: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0 or (positive and value == 0):
        need = "positive" if positive else "non-negative"
        raise ValueError(f"{name} must be a finite {need} number, got {value}")
    return value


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
    report.path_length = sum(a.length for a in plan.actions)
    report.pushing_length = sum(a.length for a in plan.actions if a.kind in PUSH_KINDS)
    start = np.array(task.robot.start.as_tuple(), dtype=float)
    polys = [o.shape.polygon() for o in task.objects]
    state = [np.array(o.pose.as_tuple(), dtype=float) for o in task.objects]
    xmin, ymin, xmax, ymax = task.workspace.bounds
    loose = (xmin - CONTACT_TOL, ymin - CONTACT_TOL, xmax + CONTACT_TOL, ymax + CONTACT_TOL)
    plan_level = [
        *metric_violations(plan, report),
        *task_hash_violations(task, plan),
        *robot_start_violations(plan, start),
        *objects_outside_at_start(task, polys, state, loose),
    ]

    malformed = malformed_violations(plan)
    if malformed:  # nothing can be sampled
        report.violations = [
            *plan_level,
            *sorted(malformed, key=lambda v: v.action),
            Violation("malformed", "the path cannot be sampled; no other rule was checked"),
        ]
        report.elapsed = time.perf_counter() - t0
        return report

    samples = sample_plan(plan, spacing, merge_joins=False)
    report.n_samples = len(samples) if any(a.segments for a in plan.actions) else 0
    per_action: list[list[Violation]] = [[] for _ in plan.actions]
    check_continuity(samples, start, per_action, plan)
    check_pieces(task, plan, per_action)
    last_moved = _check_actions(task, plan, samples, polys, state, loose, per_action)
    goals = goal_violations(task, state, polys, last_moved, position_tol, heading_tol)

    ordered = []
    for vs in per_action:
        ordered += sorted(vs, key=lambda v: -1.0 if v.s is None else v.s)
    report.violations = plan_level + ordered + goals
    report.elapsed = time.perf_counter() - t0
    return report


def _check_actions(task, plan: Plan, samples, polys, state, loose, per_action) -> dict[str, int]:
    """The actions in order: what each names, the carried object tracked through each push
    (`state` is updated in place), collisions and the walls; the last action that moved
    each object."""
    names = [o.name for o in task.objects]
    index = {n: i for i, n in enumerate(names)}
    carrier = RobotFootprint(rear=task.robot.rear, front=task.robot.front, width=task.robot.width)
    footprint = carrier.polygon.vertices
    last_moved: dict[str, int] = {}
    for ai, action in enumerate(plan.actions):
        out = per_action[ai]
        sl = samples.action_slice(ai)
        P, seg_of, s_of = samples.pose[sl], samples.segment[sl], samples.s_action[sl]
        carried = X_carried = None
        if action.kind == "transit":
            out += transit_field_violations(action, ai)
        else:
            carried = push_target(task, action, ai, index, polys, out)
        if carried is not None:
            found, X_carried = track_push(
                action, ai, names[carried], polys[carried], state[carried], P, seg_of, s_of, carrier
            )
            out += found
            if X_carried is not None:
                state[carried] = X_carried[-1].copy()
                last_moved[names[carried]] = ai
        if len(P):
            out += sweep_violations(
                ai, P, seg_of, s_of, footprint, names, polys, state, carried, X_carried, loose, room_of(task)
            )
    return last_moved
