"""Obstacle relocation (paper §IV-B): push the blocker straight along one of its contact
normals to the nearest pose that clears the planned sweep and every other object."""

from __future__ import annotations

import numpy as np

from relotamp.geometry import SweepChecker
from relotamp.interfaces import ClearingResult, ObstacleClearing, PlanningContext, WorldState


class StraightLineClearing(ObstacleClearing):
    """Candidates every `step` metres (default: the map resolution) up to `max_distance`
    along each face's push direction; the nearest one that works wins (ties: face order)."""

    def __init__(self, step: float | None = None, max_distance: float = 2.0):
        if step is not None and step <= 0:
            raise ValueError("step must be positive")
        if max_distance <= 0:
            raise ValueError("max_distance must be positive")
        self.step = step
        self.max_distance = max_distance

    def clear(
        self,
        ctx: PlanningContext,
        state: WorldState,
        blocker: int,
        keep_clear: np.ndarray,
        carried: int,
        carried_face: int,
        deadline: float,
    ) -> ClearingResult:
        step = self.step or ctx.resolution
        distances = np.arange(1, int(self.max_distance / step) + 1) * step
        starts = ctx.pushing_poses(blocker, state.poses[blocker])
        poly = ctx.polygons[blocker]
        options = []
        for face, X_start in enumerate(starts):
            heading = X_start[2]
            u = np.array([np.cos(heading), np.sin(heading)])
            # new object poses along the push direction
            new_poses = np.repeat(state.poses[blocker][None], len(distances), axis=0)
            new_poses[:, :2] += distances[:, None] * u
            # 1. the push itself: robot + blocker, sampled to the farthest candidate
            n = int(np.ceil(distances[-1] / ctx.graph_spacing)) + 1
            t = np.linspace(0.0, distances[-1], n)
            samples = np.repeat(X_start[None], n, axis=0)
            samples[:, :2] += t[:, None] * u
            ok_prefix = self._free_prefix(ctx, state, samples, blocker, face)
            reach = t[ok_prefix - 1] if ok_prefix > 0 else -1.0
            # 2. the blocker at its new pose clear of the planned sweep (robot + carried object)
            verts = np.stack([poly.at(p) for p in new_poses])
            clear_sweep = self._clear_of_sweep(ctx, verts, keep_clear, carried, carried_face)
            for d, pose, clear in zip(distances, new_poses, clear_sweep, strict=True):
                if d <= reach + 1e-9 and clear:
                    options.append((float(d), face, pose))
                    break
        if not options:
            return ClearingResult(
                False, reason=f"no straight push of up to {self.max_distance:g} m along its faces frees the way"
            )
        d, face, pose = min(options, key=lambda o: (o[0], o[1]))
        return ClearingResult(True, new_pose=pose, face=face, push_start=starts[face], length=d)

    @staticmethod
    def _free_prefix(ctx, state, samples, blocker, face) -> int:
        """Number of leading samples at which the push is still free."""
        inside, blocked = ctx.sweep(samples[:, None, :], state, blocker, face)
        ok = inside & ~blocked.any(axis=1)
        bad = np.nonzero(~ok)[0]
        return int(bad[0]) if bad.size else len(samples)

    @staticmethod
    def _clear_of_sweep(ctx, verts, keep_clear, carried, carried_face) -> np.ndarray:
        """(C,) True where the blocker at candidate pose c touches neither the robot nor the
        carried object anywhere along `keep_clear`."""
        far = (-1e9, -1e9, 1e9, 1e9)  # containment is not the question here
        checker = SweepChecker(far, ctx.footprint, verts, ctx.margin)
        return ~checker.obstacles_hit(keep_clear, ctx.polygons[carried], carried_face).any(axis=0)
