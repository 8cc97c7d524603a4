"""The 2-D content of a scene (room, objects, goals, robot, plan paths, PT-graph) and a
matplotlib figure of it for papers and reports (`relotamp draw`).

`build_scene` turns a task and an optional plan into plain numpy geometry; `draw` renders
it with matplotlib (Agg backend, imported only when drawing).  The Meshcat viewer plugin
uses the same `build_scene` and `PALETTE`, so the figure and the interactive view show the
same content in the same colours.

Colours follow the paper's figures: objects at their start poses yellow, goals teal; push
transfers (yellow-orange) and transits (blue) as in the path figure; prerelocation pushes
(P1) purple and obstacle relocations red.  PT-graph edges: direct pushes green, routes
through a blocking object's vertex orange, via a prerelocation purple, infeasible
candidates grey.

Robot paths come from `relotamp.plan.trajectory.sample_plan`, never from a sampler of
their own, so they are exactly what the verifier checks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from relotamp.errors import InputError

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task

#: every colour of the scene, as "#rrggbb" (the viewer converts them to Rgba)
PALETTE: dict[str, str] = {
    "floor": "#fafafa",
    "wall": "#4d4d4d",
    "object_start": "#f5c400",  # yellow, as the paper's "initial" poses
    "object_goal": "#1a9c9c",  # teal, as the paper's "goal" poses
    "object_edge": "#5a4a00",
    "goal_edge": "#0b5757",
    "assignment": "#9a9a9a",
    "robot": "#8c8fa3",
    "robot_edge": "#3d3f4d",
    "bumper": "#1f1f1f",
    "label": "#1a1a1a",
    "prerelocation_pose": "#7570b3",
}

#: robot path colour by action kind
PATH_COLOURS: dict[str, str] = {
    "push": "#f08c00",  # push transfer (the paper's yellow path)
    "transit": "#4575b4",  # transit (the paper's blue path)
    "prerelocation": "#7570b3",  # P1 of a prerelocation
    "obstacle_relocation": "#d7302f",  # clearing a blocking object
}

PATH_LABELS: dict[str, str] = {
    "push": "push transfer",
    "transit": "transit",
    "prerelocation": "prerelocation push (P1)",
    "obstacle_relocation": "obstacle relocation",
}

#: PT-graph edge colour by kind
GRAPH_COLOURS: dict[str, str] = {
    "direct": "#2ca02c",
    "through_blocking": "#d95f02",
    "via_prerelocation": "#7570b3",
    "infeasible": "#b0b0b0",
}

#: markers of an optimiser's seeds on a cost landscape
SEED_COLOUR = "#e7298a"

GRAPH_LABELS: dict[str, str] = {
    "direct": "direct push to the goal",
    "through_blocking": "through a blocking object",
    "via_prerelocation": "via prerelocation",
    "infeasible": "infeasible candidate",
}


def hex_to_rgb(colour: str) -> tuple[float, float, float]:
    """'#rrggbb' -> (r, g, b) in [0, 1]."""
    c = colour.lstrip("#")
    return tuple(int(c[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


# ----------------------------------------------------------------------------- content
@dataclass(frozen=True)
class SceneObject:
    """One object: its start and goal poses and outlines (K, 2) in the world."""

    name: str
    goal_name: str
    start: np.ndarray
    goal: np.ndarray
    body_xy: np.ndarray  # (K, 2) polygon in the object frame
    start_xy: np.ndarray
    goal_xy: np.ndarray


@dataclass(frozen=True)
class PathTrace:
    """The sampled rear-axle path of one segment of one action."""

    kind: str
    action: int
    segment: int
    object: str | None
    xy: np.ndarray  # (N, 2)


@dataclass(frozen=True)
class PrerelocationMark:
    """An intermediate object pose o_pre of a prerelocation, and the robot poses of P1's
    end (p^{pre,a}) and, when the plan has it, of P2's start (p^{pre,b})."""

    object: str
    action: int
    pose: np.ndarray
    xy: np.ndarray
    robot_poses: tuple[np.ndarray, ...]


@dataclass(frozen=True)
class GraphVertex:
    object: str
    at_goal: bool
    face: int
    pose: np.ndarray


@dataclass(frozen=True)
class GraphEdge:
    """A PT-graph edge (or an infeasible candidate, with its `reason`)."""

    kind: str  # one of GRAPH_COLOURS
    src: int  # vertex indices into Scene.graph_vertices (-1 for prerelocation legs)
    dst: int
    length: float
    xy: np.ndarray  # (N, 2), empty when no path exists
    reason: str = ""


@dataclass(frozen=True)
class Landscape:
    """The prerelocation cost L(P1) + L(P2) over object positions (x, y) at one heading.

    For the prerelocation of `object` in action `action`: P1 pushes it on face
    `start_face` from its pose before the action to (x, y, heading); P2 leaves on
    `departure_face` and pushes to the end pose of the object's next push.  Both are the
    shortest Dubins paths at rho_p of the task's motion primitive.  `cost` (ny, nx) is NaN
    where the object would not fit in the room.  `seeds` are the optimiser's seeds, when
    its records in `plan.meta.optimizer_records` give their poses (`seed_pose`)."""

    object: str
    action: int
    heading: float
    start_face: int
    departure_face: int
    xs: np.ndarray
    ys: np.ndarray
    cost: np.ndarray
    o_pre: np.ndarray
    cost_at_o_pre: float
    plan_cost: float
    seeds: tuple[tuple[str, np.ndarray], ...] = ()

    @property
    def finite_range(self) -> tuple[float, float]:
        """(min, 90th percentile) of the finite costs: the colour range of a heat map."""
        c = self.cost[np.isfinite(self.cost)]
        if c.size == 0:
            return (0.0, 1.0)
        lo, hi = float(c.min()), float(np.percentile(c, 90))
        return lo, max(hi, lo + 1e-6)


@dataclass
class Scene:
    """Everything a figure or a viewer draws, in world coordinates (m)."""

    name: str
    bounds: tuple[float, float, float, float]
    objects: list[SceneObject]
    robot_start: np.ndarray
    robot_body_xy: np.ndarray  # (4, 2) footprint in the robot frame
    bumper_body_xy: np.ndarray  # (2, 2) bumper edge in the robot frame
    paths: list[PathTrace] = field(default_factory=list)
    prerelocations: list[PrerelocationMark] = field(default_factory=list)
    graph_vertices: list[GraphVertex] = field(default_factory=list)
    graph_edges: list[GraphEdge] = field(default_factory=list)
    landscape: Landscape | None = None

    @property
    def robot_start_xy(self) -> np.ndarray:
        from relotamp.geometry.se2 import transform_points

        return transform_points(self.robot_start, self.robot_body_xy)

    @property
    def bumper_start_xy(self) -> np.ndarray:
        from relotamp.geometry.se2 import transform_points

        return transform_points(self.robot_start, self.bumper_body_xy)


def check_plan_for_task(task: Task, plan: Plan) -> None:
    """InputError when the plan was made for another problem (its task hash differs)."""
    from relotamp.plan.model import task_hash

    if plan.meta.task_hash != task_hash(task):
        raise InputError(
            "the plan was made for another task (its task_hash does not match this task file); "
            "give the task file the plan was planned from"
        )


def build_scene(
    task: Task,
    plan: Plan | None = None,
    *,
    graph: bool = False,
    infeasible: bool = False,
    spacing: float = 0.02,
    landscape: str | int | None = None,
    registry=None,
) -> Scene:
    """The scene of `task` (and `plan`): plain geometry for figures and viewers.

    `graph` adds the PT-graph of the start state (needs the task's motion primitive, so it
    loads the plugins); `infeasible` adds its infeasible candidate edges with the reason;
    `landscape` (an object name or action index) adds the cost landscape of that
    prerelocation of the plan (`cost_landscape`).
    """
    from relotamp.geometry import RobotFootprint

    assignment = task.resolved_assignment()
    objects = []
    for o in task.objects:
        poly = o.shape.polygon()
        goal = task.goal(assignment[o.name])
        start = np.array(o.pose.as_tuple())
        goal_pose = np.array(goal.pose.as_tuple())
        objects.append(
            SceneObject(o.name, goal.name, start, goal_pose, poly.vertices, poly.at(start), poly.at(goal_pose))
        )
    r = task.robot
    fp = RobotFootprint(rear=r.rear, front=r.front, width=r.width)
    body = fp.polygon.vertices
    scene = Scene(
        name=task.name,
        bounds=task.workspace.bounds,
        objects=objects,
        robot_start=np.array(r.start.as_tuple()),
        robot_body_xy=np.array(body),
        bumper_body_xy=np.array(body[[0, 1]]),
    )
    if plan is not None:
        scene.paths, scene.prerelocations = _plan_content(task, plan, spacing)
    if graph:
        scene.graph_vertices, scene.graph_edges = ptgraph_content(task, plan, infeasible=infeasible, registry=registry)
    if landscape is not None:
        if plan is None:
            raise InputError("a cost landscape needs a plan with a prerelocation")
        scene.landscape = cost_landscape(task, plan, landscape, registry=registry)
    return scene


def _prerelocation_action(plan: Plan, which: str | int | None) -> int:
    pre = [i for i, a in enumerate(plan.actions) if a.kind == "prerelocation"]
    if not pre:
        raise InputError("the plan has no prerelocation, so there is no cost landscape to show")
    if which is None:
        return pre[0]
    text = str(which)
    if text.isdigit():
        i = int(text)
        if i not in pre:
            raise InputError(
                f"action {i} is not a prerelocation; prerelocations are actions {', '.join(map(str, pre))}"
            )
        return i
    for i in pre:
        if plan.actions[i].object == text:
            return i
    names = ", ".join(sorted({plan.actions[i].object or "" for i in pre}))
    raise InputError(f"no prerelocation of {text!r} in the plan; prerelocated objects: {names}")


def _seed_poses(plan: Plan, obj: str, start_face: int | None = None, departure_face: int | None = None):
    """Seeds named in the optimiser's records of `obj`: any record or run (the entries of
    a record's `runs`) with a `seed_pose` [x, y, theta]; labelled by its `seed` kind.  With
    faces given, only the records of that problem (start face) and departure face."""
    seeds = []
    for rec in plan.meta.optimizer_records:
        if rec.get("object") != obj:
            continue
        if start_face is not None and rec.get("start_face", start_face) != start_face:
            continue
        for run in [rec, *(r for r in rec.get("runs", []) if isinstance(r, dict))]:
            if departure_face is not None and run.get("departure_face", departure_face) != departure_face:
                continue
            pose = run.get("seed_pose")
            if isinstance(pose, list | tuple) and len(pose) >= 2 and all(isinstance(v, int | float) for v in pose):
                p = np.array([*pose[:3], *([0.0] * (3 - len(pose[:3])))], dtype=float)
                label = str(run.get("seed", f"seed {len(seeds) + 1}"))
                if not any(np.allclose(p, q) for _, q in seeds):
                    seeds.append((label, p))
    return tuple(seeds)


def cost_landscape(
    task: Task, plan: Plan, which: str | int | None = None, *, resolution: float = 0.04, registry=None
) -> Landscape:
    """L(P1) + L(P2) over (x, y) at the heading of the plan's o_pre (see `Landscape`).

    `which` picks the prerelocation: an object name (its first prerelocation) or the
    action index; None takes the plan's first prerelocation."""
    from relotamp.geometry import RobotFootprint
    from relotamp.plan.trajectory import sample_plan

    if not (resolution > 0 and np.isfinite(resolution)):
        raise InputError(f"the landscape resolution must be positive, got {resolution}")
    i = _prerelocation_action(plan, which)
    act = plan.actions[i]
    if act.object_before is None or act.object_after is None or act.face is None or act.object is None:
        raise InputError(f"prerelocation action {i} does not say where its object was and went")
    nxt = next(
        (
            j
            for j in range(i + 1, len(plan.actions))
            if plan.actions[j].object == act.object and plan.actions[j].kind != "transit"
        ),
        None,
    )
    if nxt is None or plan.actions[nxt].face is None:
        raise InputError(f"the prerelocation in action {i} is not followed by a push of {act.object} (P2)")
    samples = sample_plan(plan, 0.05, merge_joins=False)
    rows = samples.action_slice(nxt)
    p_goal = samples.pose[rows.stop - 1]
    poly = task.object(act.object).shape.polygon()
    fp = RobotFootprint(rear=task.robot.rear, front=task.robot.front, width=task.robot.width)
    k, b = int(act.face), int(plan.actions[nxt].face)
    o_s = np.array(act.object_before.as_tuple())
    o_pre = np.array(act.object_after.as_tuple())
    heading = float(o_pre[2])
    p_s = fp.pushing_pose(o_s, poly, k)

    x0, y0, x1, y1 = task.workspace.bounds
    xs = np.arange(x0 + 0.5 * resolution, x1, resolution)
    ys = np.arange(y0 + 0.5 * resolution, y1, resolution)
    X, Y = np.meshgrid(xs, ys)
    X_WO = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, heading)])
    O_all = np.vstack([X_WO, o_pre[None]])
    primitive = _primitive(plan, registry)
    rho = task.robot.rho_push
    L1 = primitive.shortest(np.repeat(p_s[None], len(O_all), 0), fp.pushing_pose(O_all, poly, k), rho).length
    L2 = primitive.shortest(fp.pushing_pose(O_all, poly, b), np.repeat(p_goal[None], len(O_all), 0), rho).length
    total = L1 + L2
    verts = poly.at(X_WO)
    fits = (
        (verts[..., 0] >= x0).all(1)
        & (verts[..., 0] <= x1).all(1)
        & (verts[..., 1] >= y0).all(1)
        & (verts[..., 1] <= y1).all(1)
    )
    cost = np.where(fits & np.isfinite(total[:-1]), total[:-1], np.nan).reshape(X.shape)
    return Landscape(
        object=act.object,
        action=i,
        heading=heading,
        start_face=k,
        departure_face=b,
        xs=xs,
        ys=ys,
        cost=cost,
        o_pre=o_pre,
        cost_at_o_pre=float(total[-1]),
        plan_cost=float(act.length + plan.actions[nxt].length),
        seeds=_seed_poses(plan, act.object, k, b),
    )


def _primitive(plan: Plan, registry=None):
    """The plan's motion primitive (by the name in its metadata; 'dubins' by default)."""
    from relotamp.errors import UnknownComponentError

    if registry is None:
        from relotamp.plugin_manager import default_registry

        registry = default_registry()
    info = plan.meta.components.get("primitive")
    name = info.name if info is not None else "dubins"
    try:
        return registry.create("motion_primitive", name)
    except UnknownComponentError as exc:
        raise InputError(f"the landscape needs the plan's motion primitive: {exc}") from None


def _plan_content(task: Task, plan: Plan, spacing: float) -> tuple[list[PathTrace], list[PrerelocationMark]]:
    from relotamp.plan.trajectory import sample_plan

    try:
        samples = sample_plan(plan, spacing, merge_joins=False)
    except ValueError as exc:
        raise InputError(f"the plan cannot be sampled: {exc}") from None
    paths = []
    key = samples.action * 100_000 + samples.segment
    if len(samples) and samples.action[0] >= 0:
        cuts = np.flatnonzero(np.diff(key)) + 1
        for rows in np.split(np.arange(len(samples)), cuts):
            a, s = int(samples.action[rows[0]]), int(samples.segment[rows[0]])
            act = plan.actions[a]
            paths.append(PathTrace(act.kind, a, s, act.object, samples.pose[rows, :2].copy()))
    marks = []
    names = {o.name for o in task.objects}
    for i, act in enumerate(plan.actions):
        if act.kind != "prerelocation" or act.object not in names or act.object_after is None:
            continue
        poly = task.object(act.object).shape.polygon()
        pose = np.array(act.object_after.as_tuple())
        robots = []
        rows = samples.action_slice(i)
        if rows.stop > rows.start:
            robots.append(samples.pose[rows.stop - 1].copy())  # p^{pre,a}: end of P1
        for later in plan.actions[i + 1 :]:
            if later.kind in ("push", "prerelocation") and later.object == act.object and later.segments:
                robots.append(np.array(later.segments[0].start.as_tuple()))  # p^{pre,b}
                break
        marks.append(PrerelocationMark(act.object, i, pose, poly.at(pose), tuple(robots)))
    return paths, marks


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
    for src, edges in graph._edges.items():
        vs = graph.vertices[src]
        for dst, length, word, segs in edges:
            vd = graph.vertices[dst]
            kind = "direct" if vd.obj == vs.obj else "through_blocking"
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
        if not finite:
            reason = "no Dubins path"
        elif not batch.inside[i]:
            reason = "leaves the workspace"
        else:
            reason = "hits " + ", ".join(ctx.names[j] for j in np.flatnonzero(hits[i]))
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
        legs = [i]
        for j in range(i + 1, len(plan.actions)):
            later = plan.actions[j]
            if later.kind in ("push", "prerelocation") and later.object == act.object:
                legs.append(j)
                break
        for j in legs:
            rows = samples.action_slice(j)
            edges.append(
                GraphEdge("via_prerelocation", -1, -1, plan.actions[j].length, samples.pose[rows, :2].copy(), "")
            )
    return edges


# ----------------------------------------------------------------------------- drawing
#: colour map of cost landscapes: dark = low cost, as in the paper's figure; neutral, so the
#: yellow objects and teal goals stay distinct on it
LANDSCAPE_CMAP = "bone"


def landscape_colours(landscape: Landscape) -> np.ndarray:
    """RGB (ny, nx, 3) in [0, 1] of a landscape's costs; NaN cells light grey."""
    from matplotlib import colormaps

    lo, hi = landscape.finite_range
    t = np.clip((landscape.cost - lo) / (hi - lo), 0.0, 1.0)
    rgb = colormaps[LANDSCAPE_CMAP](np.nan_to_num(t, nan=1.0))[..., :3]
    rgb[~np.isfinite(landscape.cost)] = 0.85
    return rgb


def figure(
    task: Task,
    plan: Plan | None = None,
    *,
    scene: Scene | None = None,
    graph: bool = False,
    infeasible: bool = False,
    landscape: str | int | None = None,
    labels: bool = True,
    legend: bool = True,
    title: str | None = None,
    width: float = 5.0,
    arrows: bool = False,
):
    """A matplotlib (Figure, Axes) of the scene, in data coordinates = metres.

    The axes keep an equal aspect; `fig.dpi` and `ax.transData` map metres to pixels of a
    PNG saved at that dpi without a tight bounding box (as `draw` does).  `arrows` draws
    each object's start-goal connection as an arrow towards the goal (scenario pictures)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Polygon

    if scene is None:
        scene = build_scene(task, plan, graph=graph, infeasible=infeasible, landscape=landscape)
    x0, y0, x1, y1 = scene.bounds
    margin = 0.25
    w, h = x1 - x0 + 2 * margin, y1 - y0 + 2 * margin
    land = scene.landscape
    bar_band = 0.6 if land is not None else 0.0  # inches for the landscape's colour bar
    band = (0.75 if legend else 0.0) + bar_band
    fig_h = width * h / w + band
    fig = Figure(figsize=(width, fig_h), dpi=150)
    FigureCanvasAgg(fig)  # the Agg backend, without pyplot's global state
    bottom = band / fig_h
    ax = fig.add_axes((0.0, bottom, 1.0, 1.0 - bottom))
    ax.set_xlim(x0 - margin, x1 + margin)
    ax.set_ylim(y0 - margin, y1 + margin)
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()

    wall = 0.05
    ax.add_patch(
        Polygon(
            [[x0 - wall, y0 - wall], [x1 + wall, y0 - wall], [x1 + wall, y1 + wall], [x0 - wall, y1 + wall]],
            closed=True,
            facecolor=PALETTE["wall"],
            edgecolor="none",
            zorder=0,
        )
    )
    ax.add_patch(Polygon([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], closed=True, facecolor=PALETTE["floor"], zorder=0.5))

    if land is not None:
        lo, hi = land.finite_range
        mesh = ax.pcolormesh(
            land.xs,
            land.ys,
            np.ma.masked_invalid(land.cost),
            cmap=LANDSCAPE_CMAP,
            vmin=lo,
            vmax=hi,
            shading="nearest",
            zorder=0.6,
            rasterized=True,
        )
        cax = fig.add_axes((0.12, 0.36 / fig_h, 0.76, 0.09 / fig_h))
        bar = fig.colorbar(mesh, cax=cax, orientation="horizontal", extend="max")
        bar.ax.tick_params(labelsize=6)
        bar.set_label(
            f"L(P1) + L(P2) of {land.object} (m) at heading {np.degrees(land.heading):.0f} deg "
            f"(P1 on face {land.start_face}, P2 on face {land.departure_face}); dark = low",
            fontsize=6,
        )
    room = Polygon([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], closed=True, transform=ax.transData)
    for e in scene.graph_edges:
        if len(e.xy):
            (line,) = ax.plot(
                *e.xy.T, color=GRAPH_COLOURS[e.kind], lw=0.6 if e.kind == "infeasible" else 0.9, alpha=0.7, zorder=1
            )
            line.set_clip_path(room)  # infeasible candidates may leave the room
    for v in scene.graph_vertices:
        colour = PALETTE["goal_edge"] if v.at_goal else PALETTE["object_edge"]
        ax.plot(*v.pose[:2], marker=(3, 0, np.degrees(v.pose[2]) - 90), ms=3, color=colour, zorder=1.1, lw=0)

    for o in scene.objects:  # dotted lines connect start and goal, as in the paper
        if arrows:
            ax.annotate(
                "",
                xy=tuple(o.goal[:2]),
                xytext=tuple(o.start[:2]),
                arrowprops={"arrowstyle": "-|>", "ls": ":", "lw": 0.8, "color": PALETTE["assignment"], "shrinkB": 6},
                zorder=1.2,
            )
            continue
        ax.plot(
            [o.start[0], o.goal[0]], [o.start[1], o.goal[1]], ls=":", lw=0.8, color=PALETTE["assignment"], zorder=1.2
        )
    for o in scene.objects:
        ax.add_patch(
            Polygon(
                o.goal_xy,
                closed=True,
                facecolor=PALETTE["object_goal"],
                edgecolor=PALETTE["goal_edge"],
                lw=0.6,
                zorder=2,
            )
        )
    for t in scene.paths:
        ax.plot(*t.xy.T, color=PATH_COLOURS[t.kind], lw=1.4, zorder=3, solid_capstyle="round")
    for m in scene.prerelocations:
        ax.add_patch(
            Polygon(
                m.xy,
                closed=True,
                facecolor="none",
                edgecolor=PALETTE["prerelocation_pose"],
                lw=1.2,
                ls="--",
                zorder=3.5,
            )
        )
        for p in m.robot_poses:
            ax.annotate(
                "",
                xy=(p[0] + 0.12 * np.cos(p[2]), p[1] + 0.12 * np.sin(p[2])),
                xytext=(p[0], p[1]),
                arrowprops={"arrowstyle": "->", "color": PALETTE["prerelocation_pose"], "lw": 1.0},
                zorder=3.6,
            )
    for o in scene.objects:
        ax.add_patch(
            Polygon(
                o.start_xy,
                closed=True,
                facecolor=PALETTE["object_start"],
                edgecolor=PALETTE["object_edge"],
                lw=0.6,
                zorder=4,
            )
        )
    ax.add_patch(
        Polygon(
            scene.robot_start_xy,
            closed=True,
            facecolor=PALETTE["robot"],
            edgecolor=PALETTE["robot_edge"],
            lw=0.6,
            zorder=4,
        )
    )
    ax.plot(*scene.bumper_start_xy.T, color=PALETTE["bumper"], lw=2.5, zorder=4.1, solid_capstyle="butt")

    if land is not None:
        ax.plot(*land.o_pre[:2], marker="*", ms=9, color="white", mec="black", mew=0.6, lw=0, zorder=6)
        for label, p in land.seeds:
            ax.plot(*p[:2], marker="X", ms=7, color=SEED_COLOUR, mec="white", mew=0.5, lw=0, zorder=6)
            if labels:
                ax.text(p[0] + 0.06, p[1] + 0.06, label, fontsize=5, color=SEED_COLOUR, zorder=6)
    if labels:
        for o in scene.objects:
            top = o.start_xy[:, 1].max()
            ax.text(
                o.start[0], top + 0.03, o.name, ha="center", va="bottom", fontsize=7, color=PALETTE["label"], zorder=5
            )
            gbottom = o.goal_xy[:, 1].min()  # below the goal: an arriving object's name stays clear
            ax.text(
                o.goal[0],
                gbottom - 0.03,
                o.goal_name,
                ha="center",
                va="top",
                fontsize=7,
                color=PALETTE["goal_edge"],
                zorder=5,
            )
        for m in scene.prerelocations:
            ax.text(
                m.pose[0],
                m.xy[:, 1].min() - 0.03,
                f"{m.object} pre",
                ha="center",
                va="top",
                fontsize=6,
                color=PALETTE["prerelocation_pose"],
                zorder=5,
            )
    if title is None:
        title = scene.name
    if title:
        ax.text(x0, y1 + wall + 0.04, title, ha="left", va="bottom", fontsize=8, color=PALETTE["label"])

    if legend:
        handles = [
            Patch(facecolor=PALETTE["object_start"], edgecolor=PALETTE["object_edge"], label="object (start)"),
            Patch(facecolor=PALETTE["object_goal"], edgecolor=PALETTE["goal_edge"], label="goal"),
            Patch(facecolor=PALETTE["robot"], edgecolor=PALETTE["robot_edge"], label="robot (start)"),
        ]
        kinds = sorted({t.kind for t in scene.paths}, key=list(PATH_COLOURS).index)
        handles += [Line2D([], [], color=PATH_COLOURS[k], lw=1.6, label=PATH_LABELS[k]) for k in kinds]
        if scene.prerelocations:
            handles.append(
                Patch(facecolor="none", edgecolor=PALETTE["prerelocation_pose"], ls="--", label="prerelocation pose")
            )
        gkinds = sorted({e.kind for e in scene.graph_edges}, key=list(GRAPH_COLOURS).index)
        handles += [
            Line2D([], [], color=GRAPH_COLOURS[k], lw=1.0, label="PT-graph: " + GRAPH_LABELS[k]) for k in gkinds
        ]
        if land is not None:
            handles.append(
                Line2D(
                    [], [], marker="*", color="white", mec="black", lw=0, ms=8, label="prerelocation o_pre (optimum)"
                )
            )
            if land.seeds:
                handles.append(Line2D([], [], marker="X", color=SEED_COLOUR, mec="white", lw=0, ms=7, label="seeds"))
        fig.legend(
            handles=handles,
            loc="lower center",
            ncol=2,
            fontsize=6,
            frameon=False,
            borderaxespad=0.2,
            bbox_to_anchor=(0.5, bar_band / fig_h),
        )
    return fig, ax


def draw(
    task: Task,
    plan: Plan | None = None,
    path: str | Path | None = None,
    *,
    overwrite: bool = False,
    graph: bool = False,
    infeasible: bool = False,
    landscape: str | int | None = None,
    labels: bool = True,
    legend: bool = True,
    title: str | None = None,
    width: float = 5.0,
    dpi: int = 150,
    arrows: bool = False,
) -> Path:
    """Write a PNG (or any matplotlib format, by suffix) figure of the scene to `path`.

    Refuses to replace an existing file unless `overwrite`.  Returns the path."""
    if path is None:
        raise ValueError("draw() needs the output path")
    path = Path(path)
    if path.exists() and not overwrite:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    if path.is_dir():
        raise InputError(f"{path} is a directory")
    if plan is not None:
        check_plan_for_task(task, plan)
    fig, _ = figure(
        task,
        plan,
        graph=graph,
        infeasible=infeasible,
        landscape=landscape,
        labels=labels,
        legend=legend,
        title=title,
        width=width,
        arrows=arrows,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(path, dpi=dpi)
    except ValueError as exc:  # unknown format suffix
        raise InputError(f"{path}: {exc}") from None
    return path
