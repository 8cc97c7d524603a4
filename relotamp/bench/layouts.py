"""Generated rooms in the style of the paper's benchmark: base layouts, then perturbed instances.

The six built-in rooms were designed by hand; a planner tuned on them can be tuned to them.
This module draws rooms nobody designed, with the paper's ingredients (DESIGN.md §8,
Sec. VII of the paper): the 4.0 x 5.2 m room, 0.15 m blocks at 0 or 45 deg, objects in the
interior (one row of blocks across the room, like the paper's wall of four, and the rest
scattered), goals in a band along the walls and a few on an inner ring, each object assigned
a random goal, and the robot start drawn among the free poses facing any direction.

A generated scenario is (m, layouts K, perturbations N, seed S); instance i is layout
i // N, perturbation i % N.  Layout L is drawn from ``default_rng([S, 0, L])`` and depends
only on (S, m, L), so a larger K or N only adds instances.  Perturbation p of layout L is the
boss rooms' ±0.05 m / ±0.1 rad of every object and goal (`perturb_task`) from the key
``[S, 1, L, p]``.  Changing anything here changes the registered ``layouts-mM`` families:
publish new names instead (the tests pin a few poses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from relotamp.errors import InputError
from relotamp.task.model import Task

#: the room (m): the paper's, and the model's defaults
WIDTH, HEIGHT = 4.0, 5.2
#: objects' centres lie in this rectangle (xmin, ymin, xmax, ymax): the interior
OBJECT_REGION = (0.95, 1.1, 3.05, 4.2)
#: the row: 3 or more blocks (as many as fit, at most m // 2) at theta 0, this far apart,
#: its centre line at y in ROW_Y
ROW_SPACING = (0.6, 0.7)
ROW_Y = (1.9, 3.3)
#: least distance between object centres, and between goal centres (m).  With ±0.05 m
#: perturbations both keep the design's 0.2 m clear gap between blocks.
OBJECT_SPACING = 0.6
GOAL_SPACING = 0.7
#: goal rings: distance of a goal's centre from the nearest wall (m), each goal on the inner
#: ring with this probability; the wall goals are spread evenly around the room (random
#: phase, each shifted by up to RING_JITTER of the even spacing), like the paper's goals on
#: all four walls, the inner-ring goals anywhere on their ring
WALL_BAND = (0.3, 0.6)
INNER_RING = (0.8, 1.0)
INNER_FRACTION = 0.2
RING_JITTER = 0.3
#: base orientations of blocks and goals (rad); the perturbation adds ±0.1 rad
HEADINGS = (0.0, math.pi / 4)
#: the robot start: its footprint this far from every block and goal, and from the walls (m)
ROBOT_CLEARANCE = 0.15
ROBOT_WALL_MARGIN = 0.05
#: the most objects whose rooms the spacing above still fits (m = 15 does not)
MAX_OBJECTS = 14
#: draws of one point before a layout restarts, and restarts before giving up
POINT_DRAWS = 2000
RESTARTS = 200
#: rng stream tags: [seed, LAYOUT_STREAM, L] draws layout L, [seed, PERTURB_STREAM, L, p] perturbs it
LAYOUT_STREAM, PERTURB_STREAM = 0, 1


@dataclass(frozen=True)
class LayoutParams:
    """A generated scenario: `objects` per room, `layouts` rooms, `perturbations` instances each."""

    objects: int
    layouts: int
    perturbations: int
    seed: int

    def __post_init__(self) -> None:
        for field, low, high in (("objects", 1, MAX_OBJECTS), ("layouts", 1, 10_000), ("perturbations", 1, 10_000)):
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise InputError(f"--{field} must be an integer from {low} to {high}, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise InputError(f"--seed must be a non-negative integer, got {self.seed!r}")

    @property
    def n_instances(self) -> int:
        return self.layouts * self.perturbations

    def split(self, index: int) -> tuple[int, int]:
        """(layout, perturbation) of instance `index`."""
        return divmod(int(index), self.perturbations)


def _wall_distance(p: np.ndarray) -> float:
    return float(min(p[0], WIDTH - p[0], p[1], HEIGHT - p[1]))


def _far_from(p: np.ndarray, others: list[np.ndarray], spacing: float) -> bool:
    return all(float(np.hypot(*(p - q))) >= spacing for q in others)


def _row(rng: np.random.Generator, m: int) -> list[np.ndarray]:
    """The paper's wall of blocks: 3 or more (at most m // 2, and as many as fit in the
    interior) blocks at theta 0 across the room."""
    gap = rng.uniform(*ROW_SPACING)
    x0, x1 = OBJECT_REGION[0], OBJECT_REGION[2]
    fits = 1 + int((x1 - x0) // gap)
    count = min(m, int(rng.integers(3, max(3, min(fits, m // 2)) + 1)))
    y = rng.uniform(*ROW_Y)
    start = rng.uniform(x0, x1 - gap * (count - 1))
    return [np.array([start + k * gap, y, 0.0]) for k in range(count)]


def _scatter(rng: np.random.Generator, placed: list[np.ndarray], n: int, sample, spacing: float) -> bool:
    """Add `n` points from `sample(rng)` at least `spacing` from each other and from `placed`."""
    for _ in range(n):
        for _ in range(POINT_DRAWS):
            p = sample(rng)
            if _far_from(p[:2], [q[:2] for q in placed], spacing):
                placed.append(p)
                break
        else:
            return False
    return True


def _object_point(rng: np.random.Generator) -> np.ndarray:
    x0, y0, x1, y1 = OBJECT_REGION
    return np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), HEADINGS[int(rng.integers(len(HEADINGS)))]])


def _ring_point(s: float, d: float) -> np.ndarray:
    """The point at arc length fraction `s` in [0, 1) around the rectangle `d` inside the walls."""
    w, h = WIDTH - 2 * d, HEIGHT - 2 * d
    t = (s % 1.0) * 2 * (w + h)
    for length, start, step in ((w, (d, d), (1, 0)), (h, (d + w, d), (0, 1)), (w, (d + w, d + h), (-1, 0))):
        if t <= length:
            return np.array([start[0] + step[0] * t, start[1] + step[1] * t])
        t -= length
    return np.array([d, d + h - t])


def _ring(rng: np.random.Generator, n: int, band: tuple[float, float]) -> list[np.ndarray]:
    """`n` goals spread evenly around the ring `band` from the walls, each at 0 or 45 deg."""
    phase = rng.uniform()
    goals = []
    for k in range(n):
        s = (k + phase + rng.uniform(-RING_JITTER, RING_JITTER)) / n
        p = _ring_point(s, rng.uniform(*band))
        goals.append(np.array([p[0], p[1], HEADINGS[int(rng.integers(len(HEADINGS)))]]))
    return goals


def _inner_point(rng: np.random.Generator) -> np.ndarray:
    p = _ring_point(rng.uniform(), rng.uniform(*INNER_RING))
    return np.array([p[0], p[1], HEADINGS[int(rng.integers(len(HEADINGS)))]])


def _goals(rng: np.random.Generator, m: int) -> list[np.ndarray] | None:
    """Wall goals spread evenly (re-drawn until GOAL_SPACING apart), then the inner-ring goals
    at random places on their ring, GOAL_SPACING from every goal; None when they do not fit."""
    inner = int(rng.binomial(m, INNER_FRACTION))
    for _ in range(POINT_DRAWS):
        goals = _ring(rng, m - inner, WALL_BAND)
        if all(_far_from(p[:2], [q[:2] for q in goals[:k]], GOAL_SPACING) for k, p in enumerate(goals)):
            break
    else:
        return None
    return goals if _scatter(rng, goals, inner, _inner_point, GOAL_SPACING) else None


def _robot_start(rng: np.random.Generator, blocks: np.ndarray) -> np.ndarray | None:
    """A free start facing any direction: the footprint inflated by ROBOT_CLEARANCE clear of
    every block and goal (`blocks`, (n, 4, 2)) and the footprint ROBOT_WALL_MARGIN inside."""
    from relotamp.geometry import RobotFootprint, polygons_inside_rect, polygons_overlap
    from relotamp.task.model import Robot

    r, c = Robot(), ROBOT_CLEARANCE
    footprint = RobotFootprint(rear=r.rear, front=r.front, width=r.width).polygon
    inflated = RobotFootprint(rear=r.rear + c, front=r.front + c, width=r.width + 2 * c).polygon
    for _ in range(POINT_DRAWS):
        pose = np.array([rng.uniform(0.0, WIDTH), rng.uniform(0.0, HEIGHT), rng.uniform(-math.pi, math.pi)])
        if not polygons_inside_rect(footprint.at(pose)[None], (0.0, 0.0, WIDTH, HEIGHT), ROBOT_WALL_MARGIN)[0]:
            continue
        if not polygons_overlap(inflated.at(pose)[None], blocks).any():
            return pose
    return None


def _draw(rng: np.random.Generator, m: int) -> dict[str, Any] | None:
    """One attempt at a room document; None when the points did not fit."""
    from relotamp.geometry import ConvexPolygon

    goals = _goals(rng, m)
    objects = _row(rng, m)
    if goals is None or not _scatter(rng, objects, m - len(objects), _object_point, OBJECT_SPACING):
        return None
    order = rng.permutation(m)  # which object goes to which goal
    goals = [goals[k] for k in order]
    square = ConvexPolygon.square(0.15)
    start = _robot_start(rng, np.array([square.at(p) for p in objects + goals]))
    if start is None:
        return None

    def pose(p: np.ndarray) -> dict[str, float]:
        return {"x": round(float(p[0]), 4), "y": round(float(p[1]), 4), "theta": float(p[2])}

    return {
        "robot": {"start": {**pose(start), "theta": round(float(start[2]), 4)}},
        "objects": [{"name": f"b{k + 1}", "pose": pose(p)} for k, p in enumerate(objects)],
        "goals": [{"name": f"d{k + 1}", "pose": pose(p)} for k, p in enumerate(goals)],
        "assignment": {f"b{k + 1}": f"d{k + 1}" for k in range(m)},
    }


@cache
def base_layout(seed: int, m: int, layout: int) -> Task:
    """Base layout `layout` of generator seed `seed` with m objects (a checked task)."""

    rng = np.random.default_rng([seed, LAYOUT_STREAM, layout])
    failure = f"no room with {m} objects fits the generator's spacing after {RESTARTS} tries; use fewer"
    return first_valid_room(lambda: _draw(rng, m), f"layout {layout}", failure)


def first_valid_room(draw, name: str, failure: str) -> Task:
    """The first of up to RESTARTS documents `draw()` makes (None: did not fit) that is a
    valid task, named `name`; InputError(`failure`) when none is."""
    from relotamp.task.checks import task_issues

    for _ in range(RESTARTS):
        doc = draw()
        if doc is None:
            continue
        task = Task.model_validate({"name": name, **doc})
        if not task_issues(task):
            return task
    raise InputError(failure)


def generated_task(name: str, params: LayoutParams, index: int) -> Task:
    """Instance `index` of the generated scenario `name`: its layout, perturbed."""
    from relotamp.bench.scenarios import perturb_task

    layout, p = params.split(index)
    base = base_layout(params.seed, params.objects, layout)
    return perturb_task(base, [params.seed, PERTURB_STREAM, layout, p], f"{name}#{index}")
