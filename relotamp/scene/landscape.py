"""The cost landscape of one prerelocation of a plan: L(P1) + L(P2) over object positions."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from relotamp.errors import InputError
from relotamp.plan.model import second_push
from relotamp.scene.model import Landscape

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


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
    """L(P1) + L(P2) over (x, y) at the heading of the plan's o_pre (see `Landscape`);
    NaN where the object would not fit in the room (its bounds, boundary and fixed pieces).

    `which` picks the prerelocation: an object name (its first prerelocation) or the
    action index; None takes the plan's first prerelocation."""
    from relotamp.geometry import RobotFootprint, polygons_inside_rect
    from relotamp.geometry.collision import batch_from_vertices
    from relotamp.plan.trajectory import sample_plan
    from relotamp.task.room import room_of

    if not (resolution > 0 and np.isfinite(resolution)):
        raise InputError(f"the landscape resolution must be positive, got {resolution}")
    i = _prerelocation_action(plan, which)
    act = plan.actions[i]
    if act.object_before is None or act.object_after is None or act.face is None or act.object is None:
        raise InputError(f"prerelocation action {i} does not say where its object was and went")
    nxt = second_push(plan, i)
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
    fits = polygons_inside_rect(poly.at(X_WO), task.workspace.bounds)
    scene = room_of(task).scene  # fixed obstacles, map cells, walls of a non-rectangular room
    if scene is not None:
        fits = scene.clear([batch_from_vertices(poly.at(X_WO))], 0.0, fits)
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
