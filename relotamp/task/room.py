"""A task's room as geometry (`relotamp.geometry.room.Room`): the one place that turns the
task's workspace boundary, obstacles and occupancy map into what never moves.

The planner, the verifier, the checks of a task file, the figures, the viewer and the
simulator all take their fixed geometry from `room_of(task)`.
"""

from __future__ import annotations

import numpy as np

from relotamp import limits
from relotamp.geometry.room import FixedPiece, Room, outside_pieces

#: rooms of the tasks seen last (a task is frozen; the entry keeps it alive so its id is not reused)
_MEMO: dict[int, tuple[object, Room]] = {}


def check_boundary(vertices: list[tuple[float, float]]) -> None:
    """A boundary must be a simple polygon of positive area: ValueError says why not."""
    import shapely
    from shapely.validation import explain_validity

    lim = limits.current()
    if len(vertices) < 3:
        raise ValueError(f"a boundary needs at least 3 vertices, got {len(vertices)}")
    if len(vertices) > lim.max_polygon_vertices:
        raise ValueError(
            limits.limit_error(
                "the number of vertices", len(vertices), "max_polygon_vertices", lim.max_polygon_vertices
            )
        )
    poly = shapely.Polygon(vertices)
    if not poly.is_valid:
        raise ValueError(f"the boundary is not a simple polygon: {explain_validity(poly)}")
    if poly.area <= 0:
        raise ValueError("the boundary has no area")
    xs, ys = np.asarray(vertices, dtype=float).T
    for axis, q in (("x", xs), ("y", ys)):
        if q.max() - q.min() > lim.max_room_size:
            raise ValueError(
                limits.limit_error(
                    f"the boundary's extent along {axis}",
                    f"{q.max() - q.min():g} m",
                    "max_room_size",
                    f"{lim.max_room_size:g} m",
                )
            )


def boundary_of(task) -> np.ndarray:
    """(N, 2) the room's boundary, CCW: the rectangle, the given polygon, or the map's extent."""
    import shapely

    ws = task.workspace
    if ws.boundary is None:
        x0, y0, x1, y1 = ws.bounds
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
    poly = shapely.geometry.polygon.orient(shapely.Polygon(ws.boundary), 1.0)
    return np.asarray(poly.exterior.coords, dtype=float)[:-1]


def _pieces(task) -> list[FixedPiece]:
    pieces = [FixedPiece(o.name, "obstacle", o.shape.polygon().at(np.array(o.pose.as_tuple()))) for o in task.obstacles]
    occ = task.workspace.occupancy
    if occ is not None:
        for i, (x0, y0, x1, y1) in enumerate(occ.rectangles.tolist()):
            square = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
            pieces.append(FixedPiece(f"map[{i}]", "map", square))
    if task.workspace.boundary is not None:
        for i, v in enumerate(outside_pieces(boundary_of(task), task.workspace.bounds)):
            pieces.append(FixedPiece(f"wall[{i}]", "wall", v))
    return pieces


def room_of(task) -> Room:
    """The `Room` of a task (memoised per task object)."""
    entry = _MEMO.get(id(task))
    if entry is not None and entry[0] is task:
        return entry[1]
    room = Room(tuple(float(b) for b in task.workspace.bounds), boundary_of(task), tuple(_pieces(task)))
    if len(_MEMO) > 64:
        _MEMO.clear()
    _MEMO[id(task)] = (task, room)
    return room
