"""Batched collision of robot paths (with or without an object at the bumper) against the
objects of a state: the one implementation the PT-graph, prerelocation, clearing and the
planner's final checks all use.

Each body (footprint, carried object) gets a fixed bounding circle in its own frame; the
circle centres of all samples cost one cos/sin each.  Only samples whose circle comes near
a wall or an obstacle get their vertices placed and the exact separating-axis test.
"""

from __future__ import annotations

import numpy as np

from relotamp.geometry import polygons_inside_rect, polygons_overlap_paired


def _circle(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    return centre, float(np.sqrt(((vertices - centre) ** 2).sum(-1)).max())


def _place(local: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """World vertices (N, K, 2) of a polygon `local` (K, 2) at poses (N, 3)."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = poses[:, 0:1] + c * local[None, :, 0] - s * local[None, :, 1]
    y = poses[:, 1:2] + s * local[None, :, 0] + c * local[None, :, 1]
    return np.stack([x, y], -1)


def _bodies(flat: np.ndarray, robot_vertices, carried_vertices, X_RO):
    """(body poses (N, 3), local vertices (K, 2)) for the robot and the carried object."""
    bodies = [(flat, robot_vertices)]
    if carried_vertices is not None:
        c, s = np.cos(flat[:, 2]), np.sin(flat[:, 2])
        pose = np.empty_like(flat)
        pose[:, 0] = flat[:, 0] + c * X_RO[0] - s * X_RO[1]
        pose[:, 1] = flat[:, 1] + s * X_RO[0] + c * X_RO[1]
        pose[:, 2] = flat[:, 2] + X_RO[2]
        bodies.append((pose, carried_vertices))
    return bodies


def path_blockers(
    samples: np.ndarray,
    robot_vertices: np.ndarray,
    carried_vertices: np.ndarray | None,
    X_RO: np.ndarray | None,
    obstacles: np.ndarray,
    obstacle_radius: np.ndarray,
    bounds: tuple[float, float, float, float],
    margin: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Which paths leave the workspace and which objects each path hits.

    `samples` (E, S, 3) robot poses along E paths; `robot_vertices` (Kr, 2) the footprint in
    the robot frame; `carried_vertices` (Kc, 2) the carried object in its own frame and
    `X_RO` (3,) its pose in the robot frame (or None for transit); `obstacles` (M, K, 2)
    world vertices with bounding radii `obstacle_radius` (M,) about their vertex centroid
    (any radius that bounds the polygon about that point).  Returns `(inside (E,), blocked
    (E, M))`, exact at the samples.
    """
    E, S, _ = samples.shape
    xmin, ymin, xmax, ymax = bounds
    M = obstacles.shape[0]
    blocked = np.zeros((E, M), dtype=bool)
    # Cheap rejection first: a path whose rear axle (a point of the footprint) leaves the
    # room is infeasible whatever the obstacles; most Dubins paths in a cramped room do.
    x, y = samples[..., 0], samples[..., 1]
    keep = ~((x < xmin) | (x > xmax) | (y < ymin) | (y > ymax)).any(axis=1)
    result_inside = np.zeros(E, dtype=bool)
    if not keep.any():
        return result_inside, blocked
    kept = np.nonzero(keep)[0]
    sub_inside, sub_blocked = _exact(samples[kept], robot_vertices, carried_vertices, X_RO, obstacles, obstacle_radius, bounds, margin)
    result_inside[kept] = sub_inside
    blocked[kept] = sub_blocked
    return result_inside, blocked


def _exact(samples, robot_vertices, carried_vertices, X_RO, obstacles, obstacle_radius, bounds, margin):
    E, S, _ = samples.shape
    flat = samples.reshape(-1, 3)
    xmin, ymin, xmax, ymax = bounds
    inside = np.ones(E * S, dtype=bool)
    M = obstacles.shape[0]
    blocked = np.zeros((E, M), dtype=bool)
    obs_centre = obstacles.mean(axis=1) if M else np.zeros((0, 2))
    for pose, local in _bodies(flat, robot_vertices, carried_vertices, X_RO):
        centre_B, radius = _circle(local)
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        cx = pose[:, 0] + c * centre_B[0] - s * centre_B[1]
        cy = pose[:, 1] + s * centre_B[0] + c * centre_B[1]
        r = radius + margin
        near_wall = (cx - r < xmin) | (cx + r > xmax) | (cy - r < ymin) | (cy + r > ymax)
        idx = np.nonzero(near_wall & inside)[0]
        if idx.size:
            inside[idx] = polygons_inside_rect(_place(local, pose[idx]), bounds, margin)
        if M == 0:
            continue
        reach = (r + obstacle_radius) ** 2
        d2 = (cx[:, None] - obs_centre[None, :, 0]) ** 2 + (cy[:, None] - obs_centre[None, :, 1]) ** 2
        near_i, near_m = np.nonzero(d2 < reach[None, :])
        if near_i.size == 0:
            continue
        path_i = near_i // S
        todo = ~blocked[path_i, near_m]
        near_i, near_m, path_i = near_i[todo], near_m[todo], path_i[todo]
        if near_i.size == 0:
            continue
        hit = polygons_overlap_paired(_place(local, pose[near_i]), obstacles[near_m], margin)
        blocked[path_i[hit], near_m[hit]] = True
    return inside.reshape(E, S).all(axis=1), blocked
