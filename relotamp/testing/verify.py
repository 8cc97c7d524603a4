"""Independent re-checks of what an optimiser or a sequencer returns.

`prerelocation_problems` lists everything wrong with a `PrerelocationResult` (empty when
it is valid); `plan_from_outcome` assembles a `SearchOutcome` into a `Plan` exactly as
`plan_task` does, so that `relotamp.plan.verifier.verify_plan` can judge it.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from relotamp.geometry.sweep import sweep_failure
from relotamp.interfaces import PrerelocationProblem, PrerelocationResult
from relotamp.interfaces.state import WorldState
from relotamp.planner.context import PlanningContext

#: pose agreement (m, rad) between a path's end and the pose it must reach; the verifier's
POSE_TOL = 1e-6
#: cost agreement: |cost - (L(P1) + L(P2))| <= COST_ATOL + COST_RTOL * cost
COST_ATOL = 1e-6
COST_RTOL = 1e-9


def _pose_gap(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    from relotamp.geometry import angle_distance

    return float(np.hypot(*(a[:2] - b[:2]))), float(angle_distance(a[2], b[2]))


def _fmt(x: Any) -> str:
    return np.array2string(np.asarray(x, dtype=float), precision=4, separator=", ")


def _path(ctx: PlanningContext, label: str, value: Any, problems: list[str]) -> tuple[int, np.ndarray] | None:
    """(word, segments (3,)) of a result's push, or None after recording what is wrong."""
    if not (isinstance(value, tuple) and len(value) == 2):
        problems.append(f"{label} must be a (word, segments) tuple, got {value!r}")
        return None
    word, segs = value
    n_words = len(ctx.primitive.word_names)
    if isinstance(word, bool) or not isinstance(word, int | np.integer) or not (n_words == 0 or 0 <= word < n_words):
        problems.append(f"{label} word must be an int code of the primitive (0..{n_words - 1}), got {word!r}")
        return None
    segs = np.asarray(segs, dtype=float)
    if segs.shape != (3,) or not np.all(np.isfinite(segs)) or np.any(segs < 0):
        problems.append(f"{label} segments must be 3 finite lengths >= 0, got {_fmt(segs)}")
        return None
    return int(word), segs


def _end_of(ctx: PlanningContext, start: np.ndarray, word: int, segs: np.ndarray) -> np.ndarray:
    from relotamp.planner.actions import end_pose

    return end_pose(start, ctx.primitive.pieces(word, segs, ctx.rho_push))


def _sweep_free(
    ctx: PlanningContext,
    state: WorldState,
    start: np.ndarray,
    end: np.ndarray,
    word: int,
    segs: np.ndarray,
    obj: int,
    face: int,
) -> tuple[bool, str]:
    """Is the push collision-free by the exact check the planner uses for pushes?

    `cached_pushes` (with a fresh cache, so nothing the optimiser computed is trusted)
    evaluates the shortest push between the two poses; when the result's word is that
    shortest word this is the verdict.  Any other word is swept itself, through the same
    `ctx.sweep` at the same `ctx.graph_spacing`."""
    from relotamp.planner.push_paths import PushCache, cached_pushes

    batch = cached_pushes(ctx, start[None], end[None], state, np.array([obj]), np.array([face]), PushCache())
    same = int(batch.word[0]) == word and np.allclose(batch.segments[0], segs, atol=1e-9)
    if same:
        inside, blocked = bool(batch.inside[0]), batch.blocked[0]
    else:
        samples = ctx.primitive.sample_batch(start[None], np.array([word]), segs[None], ctx.rho_push, ctx.graph_spacing)
        ins, blk = ctx.sweep(samples, state, obj, face)
        inside, blocked = bool(ins[0]), blk[0]
    why = sweep_failure(inside, blocked, ctx.names)
    return not why, why


def _push_length(ctx, label, value, start, end, face, world, j, problems: list[str]) -> float:
    """The length of one push (P1 or P2) of a result, inf when it is malformed or does not
    end at `end`; what is wrong with it goes to `problems`."""
    path = _path(ctx, label, value, problems)
    if path is None:
        return math.inf
    word, segs = path
    reached = _end_of(ctx, start, word, segs)
    dp, dth = _pose_gap(reached, end)
    if dp > POSE_TOL or dth > POSE_TOL:
        problems.append(f"{label} ends at {_fmt(reached)}, not at {_fmt(end)} (off by {dp:.2e} m, {dth:.2e} rad)")
        return math.inf
    length, _ = ctx.primitive.word_length(start[None], end[None], word, ctx.rho_push)
    if not math.isclose(float(length[0]), float(segs.sum()), rel_tol=1e-9, abs_tol=1e-6):
        problems.append(f"{label} segments sum to {segs.sum():.6f} m but the word's length is {length[0]:.6f} m")
    ok, why = _sweep_free(ctx, world, start, end, word, segs, j, face)
    if not ok:
        problems.append(f"{label} (face {face}) is not collision-free: it {why}")
    return float(length[0])


def prerelocation_problems(
    ctx: PlanningContext,
    state: WorldState,
    problem: PrerelocationProblem,
    result: Any,
    *,
    check_alternatives: bool = True,
) -> list[str]:
    """Everything wrong with `result` as an answer to `problem` in `state` (empty if none).

    A failure needs a non-empty `reason`.  A success must have: `o_pre` a finite pose
    with the object inside the room, clear of its fixed pieces and overlapping no other
    object; a departure face
    that exists, differs from the start face and leaves the object at its goal after P2;
    P1 from `problem.start_pose` to the arrival pose at `o_pre` (start face) and P2 from
    the departure pose at `o_pre` to `problem.goal_pose`, each ending there within 1e-6
    and collision-free by the planner's exact push check; and `cost` equal to L(P1) +
    L(P2) recomputed by the primitive.  Alternatives are checked the same way.
    """
    from relotamp.geometry import polygons_inside_rect, polygons_overlap

    if not isinstance(result, PrerelocationResult):
        return [f"solve() must return a PrerelocationResult, got {type(result).__name__}"]
    problems: list[str] = []
    if not isinstance(result.stats, dict):
        problems.append(f"stats must be a dict, got {type(result.stats).__name__}")
    if not isinstance(result.alternatives, tuple) or not all(
        isinstance(a, PrerelocationResult) for a in result.alternatives
    ):
        problems.append("alternatives must be a tuple of PrerelocationResult")
        check_alternatives = False
    if not isinstance(result.success, bool | np.bool_):
        problems.append(f"success must be a bool, got {result.success!r}")
        return problems
    if not result.success:
        if not isinstance(result.reason, str) or not result.reason.strip():
            problems.append("a failure must carry a non-empty reason")
        return problems

    j, k = problem.obj, problem.start_face
    K = ctx.polygons[j].num_faces
    o_pre = None if result.o_pre is None else np.asarray(result.o_pre, dtype=float)
    if o_pre is None or o_pre.shape != (3,) or not np.all(np.isfinite(o_pre)):
        problems.append(f"o_pre must be a finite (3,) pose, got {result.o_pre!r}")
        return problems
    b = result.departure_face
    if isinstance(b, bool) or not isinstance(b, int | np.integer) or not 0 <= b < K:
        problems.append(f"departure_face must be a face index 0..{K - 1}, got {b!r}")
        return problems
    b = int(b)
    if b == k:
        problems.append(f"departure face {b} equals the start face: the robot must change faces at o_pre")
    verts = ctx.vertices_at(j, o_pre)
    if not polygons_inside_rect(verts[None], ctx.bounds, ctx.margin)[0]:
        problems.append(f"the object at o_pre {_fmt(o_pre)} is not inside the room")
    if len(ctx.fixed_vertices):
        fixed = polygons_overlap(verts[None], ctx.fixed_vertices, ctx.margin)[0]
        if fixed.any():
            names = ", ".join(ctx.room.pieces[i].name for i in np.flatnonzero(fixed))
            problems.append(f"the object at o_pre {_fmt(o_pre)} overlaps fixed geometry of the room: {names}")
    others = [i for i in range(len(ctx.names)) if i != j]
    if others:
        hit = polygons_overlap(verts[None], ctx.obstacle_vertices(state)[others], ctx.margin)[0]
        if hit.any():
            names = ", ".join(ctx.names[others[i]] for i in np.nonzero(hit)[0])
            problems.append(f"the object at o_pre {_fmt(o_pre)} overlaps {names}")
    if not ctx.at_goal(j, ctx.carried_pose(problem.goal_pose, j, b)):
        problems.append(f"pushing on departure face {b} to the goal pushing pose does not leave the object at its goal")

    arrival = ctx.pushing_poses(j, o_pre)[k]
    depart = ctx.pushing_poses(j, o_pre)[b]
    at_pre = state.with_object(j, o_pre)
    lengths = [
        _push_length(ctx, "P1", result.p1, np.asarray(problem.start_pose, float), arrival, k, state, j, problems),
        _push_length(ctx, "P2", result.p2, depart, np.asarray(problem.goal_pose, float), b, at_pre, j, problems),
    ]
    total = sum(lengths)
    cost = result.cost
    if not isinstance(cost, int | float | np.floating) or not math.isfinite(cost):
        problems.append(f"cost must be a finite number, got {cost!r}")
    elif math.isfinite(total) and abs(cost - total) > COST_ATOL + COST_RTOL * abs(total):
        problems.append(f"cost {cost:.9f} != L(P1) + L(P2) = {lengths[0]:.9f} + {lengths[1]:.9f} = {total:.9f}")

    if check_alternatives:
        for n, alt in enumerate(result.alternatives):
            if not alt.success:
                problems.append(f"alternative {n} is a failure; alternatives must be successes")
                continue
            for p in prerelocation_problems(ctx, state, problem, alt, check_alternatives=False):
                problems.append(f"alternative {n}: {p}")
    return problems


def plan_from_outcome(ctx: PlanningContext, outcome: Any, method: str = "conformance-check", wall_time: float = 0.0):
    """The `Plan` of a successful `SearchOutcome`, assembled as `plan_task` does."""
    from relotamp.planner.planner import assemble_plan

    return assemble_plan(ctx, outcome.actions, method, wall_time, time.process_time())
