"""A transit query whose collision check keeps a preferred clearance from the objects.

A plan that passes an object with a few millimetres to spare is exact, but a car that
tracks a few millimetres off its path grazes and turns the object (docs/benchmarks.md,
"Physics validation").  `HybridAStar(preferred_clearance=c)` therefore searches every query
first with this stricter check and falls back to the exact one when that finds nothing;
`HybridAStar(refine_clearance=c)` leaves the search exact and uses the same check on the
transits of the found plan only (`HybridAStar.refine`): a transit that fails it is searched
again with it, and kept when that finds nothing.

A transit starts at the face of the object just pushed and ends at the face of the next,
so near its two ends no clearance can be had: poses whose rear axle is within
`END_ZONE_FACTOR * c` of the start's or the goal's are held to the exact check only (driving
straight off a face gains clearance as fast as the axle moves; on a transit arc the inner
bumper corner gains about 0.87 of it).  Walls keep the exact check's margin: the option is
about the objects the car may turn.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from relotamp.geometry.footprint import RobotFootprint
from relotamp.geometry.sweep import SweepChecker
from relotamp.interfaces.transit_planner import TransitQuery

#: the end zones' radius in multiples of the clearance (see the module doc)
END_ZONE_FACTOR = 2.0


def clearance_query(query: TransitQuery, clearance: float) -> TransitQuery | None:
    """`query` with a collision check that also keeps `clearance` (m) from every object
    outside the end zones; None when there is nothing to inflate (no footprint or objects)."""
    polys = np.asarray(query.obstacle_polygons, dtype=float)
    if clearance <= 0 or query.footprint is None or polys.size == 0:
        return None
    rear, front, width = query.footprint
    xmin, ymin, xmax, ymax = (float(b) for b in query.bounds)
    # the room widened by the clearance: the checker's margin then binds only at the objects
    wide = (xmin - clearance, ymin - clearance, xmax + clearance, ymax + clearance)
    checker = SweepChecker(wide, RobotFootprint(rear=rear, front=front, width=width), polys, clearance)
    ends = np.stack([np.asarray(query.start, float)[:2], np.asarray(query.goal, float)[:2]])
    zone2 = (END_ZONE_FACTOR * clearance) ** 2
    exact = query.collision_free

    def collision_free(poses: np.ndarray) -> np.ndarray:
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        d2 = np.square(poses[:, None, :2] - ends[None]).sum(axis=2).min(axis=1)
        free = np.ones(len(poses), dtype=bool)
        far = np.flatnonzero(d2 > zone2)
        if len(far):
            free[far] = checker.poses_free(poses[far])
        keep = np.flatnonzero(free)
        if len(keep):
            free[keep] = np.asarray(exact(poses[keep]), dtype=bool).reshape(len(keep))
        return free

    return replace(query, collision_free=collision_free)
