"""The PT-graph of a task's start state as scene content: vertices, and edges by kind."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from relotamp.errors import InputError
from relotamp.geometry.sweep import sweep_failure
from relotamp.plan.model import second_push
from relotamp.scene.model import GraphEdge, GraphVertex

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


def ptgraph_content(
    task: Task,
    plan: Plan | None = None,
    *,
    infeasible: bool = False,
    registry=None,
    spacing: float = 0.05,
) -> tuple[list[GraphVertex], list[GraphEdge]]:
    """The PT-graph of the task's start state: vertices and edges by kind.

    * direct: v_j^{s,k} -> v_j^{g,l}, a push straight to the goal;
    * through_blocking: an edge into another object's start vertex, or out of one to a
      goal: the legs of a route j -> b -> goal_j on which b blocks j and must be cleared;
    * via_prerelocation: the plan's prerelocation pushes P1 -> P2 (what the optimiser
      found where the direct push was infeasible; only with a plan);
    * infeasible (with `infeasible=True`): every other candidate, with the reason
      (no path, leaves the workspace, or which objects it hits).
    """
    from relotamp.planner.planner import build_context
    from relotamp.planner.ptgraph import PTGraph
    from relotamp.planner.push_paths import cached_pushes

    try:
        ctx = build_context(task, registry)
    except InputError as exc:
        raise InputError(f"cannot build the PT-graph of this task: {exc}") from None
    state = ctx.start_state
    graph = PTGraph(ctx, state)
    names = ctx.names
    vertices = [
        GraphVertex(names[v.obj], v.at_goal, v.face, graph.poses[i].copy()) for i, v in enumerate(graph.vertices)
    ]

    rows: list[tuple[int, int, float, int, np.ndarray, str, str]] = []  # src, dst, len, word, segs, kind, reason
    for src, dst, length, word, segs in graph.edges():
        kind = "direct" if graph.vertices[dst].obj == graph.vertices[src].obj else "through_blocking"
        rows.append((src, dst, length, word, np.asarray(segs, float), kind, ""))
    if infeasible:
        rows.extend(_infeasible_rows(ctx, graph, cached_pushes))
    xy = _sample_edges(ctx, graph.poses, rows, spacing)
    edges = [GraphEdge(k, s, d, float(L), p, reason) for (s, d, L, _, _, k, reason), p in zip(rows, xy, strict=True)]
    if plan is not None:
        edges.extend(_prerelocation_edges(plan, spacing))
    return vertices, edges


def _infeasible_rows(ctx, graph, cached_pushes):
    obj = np.array([v.obj for v in graph.vertices], dtype=int)
    goal = np.array([v.at_goal for v in graph.vertices], dtype=bool)
    face = np.array([v.face for v in graph.vertices], dtype=int)
    src, dst = np.nonzero(~goal[:, None] & ~((obj[:, None] == obj[None, :]) & ~goal[None, :]))
    if src.size == 0:
        return []
    batch = cached_pushes(ctx, graph.poses[src], graph.poses[dst], graph.state, obj[src], face[src], graph.cache)
    ignore = np.zeros(batch.blocked.shape, dtype=bool)
    ignore[np.arange(len(src)), obj[src]] = True
    ignore[np.arange(len(src)), obj[dst]] = True
    hits = batch.blocked & ~ignore
    out = []
    for i in range(len(src)):
        finite = bool(np.isfinite(batch.length[i]))
        if finite and batch.inside[i] and not hits[i].any():
            continue  # feasible: already an edge
        reason = sweep_failure(bool(batch.inside[i]), hits[i], ctx.names) if finite else "no Dubins path"
        out.append(
            (
                int(src[i]),
                int(dst[i]),
                float(batch.length[i]),
                int(batch.word[i]),
                batch.segments[i],
                "infeasible",
                reason,
            )
        )
    return out


def _sample_edges(ctx, poses: np.ndarray, rows, spacing: float) -> list[np.ndarray]:
    out: list[np.ndarray] = [np.zeros((0, 2)) for _ in rows]
    good = [i for i, r in enumerate(rows) if np.isfinite(r[2]) and np.isfinite(r[4]).all()]
    # sample in bands of similar length so that one long edge does not inflate a batch
    good.sort(key=lambda i: rows[i][2])
    for i0 in range(0, len(good), 200):
        idx = good[i0 : i0 + 200]
        X = poses[[rows[i][0] for i in idx]]
        word = np.array([rows[i][3] for i in idx], dtype=np.intp)
        segs = np.array([rows[i][4] for i in idx]).reshape(-1, 3)
        samples = ctx.primitive.sample_batch(X, word, segs, ctx.rho_push, spacing)
        for n, i in enumerate(idx):
            out[i] = samples[n, :, :2].copy()
    return out


def _prerelocation_edges(plan: Plan, spacing: float) -> list[GraphEdge]:
    from relotamp.plan.trajectory import sample_plan

    samples = sample_plan(plan, spacing, merge_joins=False)
    edges = []
    for i, act in enumerate(plan.actions):
        if act.kind != "prerelocation":
            continue
        j = second_push(plan, i)
        legs = [i] if j is None else [i, j]
        for j in legs:
            rows = samples.action_slice(j)
            edges.append(
                GraphEdge("via_prerelocation", -1, -1, plan.actions[j].length, samples.pose[rows, :2].copy(), "")
            )
    return edges
