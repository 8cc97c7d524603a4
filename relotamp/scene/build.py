"""Building a `Scene` from a task and an optional plan (paths, prerelocation poses, the
PT-graph, a cost landscape).

Robot paths come from `relotamp.plan.trajectory.sample_plan`, never from a sampler of their
own, so they are exactly what the verifier checks.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from relotamp.errors import InputError
from relotamp.plan.model import second_push
from relotamp.scene.graph import ptgraph_content
from relotamp.scene.landscape import cost_landscape
from relotamp.scene.model import ExecutedTrace, PathTrace, PrerelocationMark, Scene, SceneFixed, SceneObject

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.run_record import ExecutedRun
    from relotamp.task.model import Task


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
    run: ExecutedRun | None = None,
) -> Scene:
    """The scene of `task` (and `plan`): plain geometry for figures and viewers.

    `graph` adds the PT-graph of the start state (needs the task's motion primitive, so it
    loads the plugins); `infeasible` adds its infeasible candidate edges with the reason;
    `landscape` (an object name or action index) adds the cost landscape of that
    prerelocation of the plan (`cost_landscape`); `run` adds an executed run
    (`relotamp.run_record.load_run`) beside the plan.
    """
    from relotamp.geometry import RobotFootprint
    from relotamp.task.room import room_of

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
    room = room_of(task)
    scene.boundary = room.boundary.copy()
    scene.fixed = [SceneFixed(p.name, p.kind, p.vertices.copy()) for p in room.pieces]
    if plan is not None:
        scene.paths, scene.prerelocations = _plan_content(task, plan, spacing)
    if graph:
        scene.graph_vertices, scene.graph_edges = ptgraph_content(task, plan, infeasible=infeasible, registry=registry)
    if landscape is not None:
        if plan is None:
            raise InputError("a cost landscape needs a plan with a prerelocation")
        scene.landscape = cost_landscape(task, plan, landscape, registry=registry)
    if run is not None:
        scene.executed = executed_trace(task, run)
    return scene


def executed_trace(task: Task, run: ExecutedRun) -> ExecutedTrace:
    """The run's car path and final poses in scene form (objects the task does not have
    are left out)."""
    finals = {n: np.array(p) for n, p in run.final_objects().items() if n in {o.name for o in task.objects}}
    outlines = {n: task.object(n).shape.polygon().at(p) for n, p in finals.items()}
    return ExecutedTrace(run.car[:, 1:3].copy(), np.array(run.final_car), finals, outlines, run.summary())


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
        j = second_push(plan, i)
        if j is not None and plan.actions[j].segments:
            robots.append(np.array(plan.actions[j].segments[0].start.as_tuple()))  # p^{pre,b}
        marks.append(PrerelocationMark(act.object, i, pose, poly.at(pose), tuple(robots)))
    return paths, marks
