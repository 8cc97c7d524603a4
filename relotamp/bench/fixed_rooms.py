"""Generated rooms with fixed obstacles: room templates (a boundary and obstacles that
never move) filled with blocks, goals and a robot start in the layouts' style.

A template is a task fragment (`workspace`, `obstacles`).  Layout L of a family is drawn
from ``default_rng([S, 0, L])``: the objects in the open interior (clear of the walls and
the obstacles), the goals in a band along the boundary, each object a random goal, the
robot start at a free pose facing any direction; perturbation p adds the boss rooms'
±0.05 m / ±0.1 rad from ``[S, 1, L, p]`` (`relotamp.bench.scenarios.perturb_task`).  The
templates and draws below define the registered families: change them only under a new
name (the tests pin a few poses).
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np

from relotamp.bench.layouts import (
    HEADINGS,
    LAYOUT_STREAM,
    PERTURB_STREAM,
    POINT_DRAWS,
    RESTARTS,
    LayoutParams,
    first_valid_room,
)
from relotamp.task.model import Task


def _box(name: str, x: float, y: float, sx: float, sy: float) -> dict[str, Any]:
    hx, hy = sx / 2, sy / 2
    return {"name": name, "pose": [x, y, 0.0], "shape": {"vertices": [[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]]}}


#: the room templates: an aisle between two shelves, and an L-shaped room with a pillar
TEMPLATES: dict[str, dict[str, Any]] = {
    "aisle": {
        "workspace": {"width": 5.2, "height": 6.0},
        "obstacles": [_box("shelf_west", 1.7, 3.0, 0.4, 1.6), _box("shelf_east", 3.5, 3.0, 0.4, 1.6)],
    },
    "pillar-l": {
        "workspace": {"boundary": [[0, 0], [5.0, 0], [5.0, 3.0], [3.2, 3.0], [3.2, 5.4], [0, 5.4]]},
        "obstacles": [{"name": "pillar", "pose": [1.6, 2.3, 0.0], "shape": 0.4}],
    },
}
#: objects: at least this far (m) from the boundary and from every obstacle, and apart
OBJECT_WALL, OBJECT_OBSTACLE, OBJECT_SPACING = 0.9, 0.6, 0.6
#: goals: in this band (m) from the boundary, this far from obstacles, and apart
GOAL_BAND, GOAL_OBSTACLE, GOAL_SPACING = (0.3, 0.6), 0.35, 0.6
#: the robot start: its footprint inflated by this much clear of blocks, goals and obstacles
ROBOT_CLEARANCE = 0.15


@cache
def _regions(template: str):
    """(object region, goal region, room, obstacles) of a template, as shapely geometry."""
    import shapely

    from relotamp.task.room import boundary_of

    stub = {"objects": [{"name": "x", "pose": [0, 0]}], "goals": [{"name": "x", "pose": [0, 0]}]}
    base = Task.model_validate({**TEMPLATES[template], **stub})
    room = shapely.Polygon(boundary_of(base))
    obstacles = shapely.union_all(
        [shapely.Polygon(o.shape.polygon().at(np.array(o.pose.as_tuple()))) for o in base.obstacles]
    )
    objects = room.buffer(-OBJECT_WALL).difference(obstacles.buffer(OBJECT_OBSTACLE))
    band = room.buffer(-GOAL_BAND[0]).difference(room.buffer(-GOAL_BAND[1]))
    goals = band.difference(obstacles.buffer(GOAL_OBSTACLE))
    return objects, goals, room, obstacles


def _points(rng: np.random.Generator, region, n: int, spacing: float) -> list[np.ndarray] | None:
    """`n` poses in `region`, `spacing` apart, each at 0 or 45 deg; None when they do not fit."""
    import shapely

    x0, y0, x1, y1 = region.bounds
    placed: list[np.ndarray] = []
    for _ in range(n):
        for _ in range(POINT_DRAWS):
            p = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), HEADINGS[int(rng.integers(len(HEADINGS)))]])
            if region.contains(shapely.Point(p[0], p[1])) and all(
                np.hypot(*(p[:2] - q[:2])) >= spacing for q in placed
            ):
                placed.append(p)
                break
        else:
            return None
    return placed


def _robot_start(rng: np.random.Generator, room, taken) -> np.ndarray | None:
    """A free start: the footprint inside `room`, inflated by ROBOT_CLEARANCE clear of `taken`."""
    import shapely

    from relotamp.geometry import RobotFootprint
    from relotamp.task.model import Robot

    r, c = Robot(), ROBOT_CLEARANCE
    footprint = RobotFootprint(rear=r.rear, front=r.front, width=r.width).polygon
    x0, y0, x1, y1 = room.bounds
    for _ in range(POINT_DRAWS):
        pose = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)])
        body = shapely.Polygon(footprint.at(pose))
        if room.buffer(-0.05).contains(body) and not body.buffer(c).intersects(taken):
            return pose
    return None


def _draw(rng: np.random.Generator, template: str, m: int) -> dict[str, Any] | None:
    """One attempt at a room document; None when the points did not fit."""
    import shapely

    objects_region, goals_region, room, obstacles = _regions(template)
    objects = _points(rng, objects_region, m, OBJECT_SPACING)
    goals = _points(rng, goals_region, m, GOAL_SPACING)
    if objects is None or goals is None:
        return None
    goals = [goals[k] for k in rng.permutation(m)]
    doc = TEMPLATES[template]
    taken = [shapely.box(p[0] - 0.11, p[1] - 0.11, p[0] + 0.11, p[1] + 0.11) for p in objects + goals]
    start = _robot_start(rng, room, shapely.union_all([*taken, obstacles]))
    if start is None:
        return None

    def pose(p: np.ndarray) -> list[float]:
        return [round(float(p[0]), 4), round(float(p[1]), 4), float(p[2])]

    return {
        **doc,
        "robot": {"start": [round(float(start[0]), 4), round(float(start[1]), 4), round(float(start[2]), 4)]},
        "objects": [{"name": f"b{k + 1}", "pose": pose(p)} for k, p in enumerate(objects)],
        "goals": [{"name": f"d{k + 1}", "pose": pose(p)} for k, p in enumerate(goals)],
        "assignment": {f"b{k + 1}": f"d{k + 1}" for k in range(m)},
    }


@cache
def base_room(template: str, seed: int, m: int, layout: int) -> Task:
    """Base layout `layout` of the `template` family with generator seed `seed` (checked)."""
    rng = np.random.default_rng([seed, LAYOUT_STREAM, layout])
    failure = f"no {template} room with {m} objects fits the generator's spacing after {RESTARTS} tries"
    return first_valid_room(lambda: _draw(rng, template, m), f"{template} layout {layout}", failure)


def generated_room_task(name: str, template: str, params: LayoutParams, index: int) -> Task:
    """Instance `index` of the family `name` (template `template`): its layout, perturbed."""
    from relotamp.bench.scenarios import perturb_task

    layout, p = params.split(index)
    base = base_room(template, params.seed, params.objects, layout)
    return perturb_task(base, [params.seed, PERTURB_STREAM, layout, p], f"{name}#{index}")
