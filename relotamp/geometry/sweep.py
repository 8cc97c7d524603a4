"""Collision checking of robot poses and sampled paths against the walls and other objects.

One `SweepChecker` holds the static scene for a planning query (workspace, footprint, the
other objects' world polygons, safety margin) with their separating axes precomputed, and
answers batched queries: many poses, or many sampled paths at once.
"""

from __future__ import annotations

import operator
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from relotamp.geometry.collision import (
    PolygonBatch,
    _check_margin,
    _matmul,
    batch_from_vertices,
    overlap_any,
    overlap_pairwise_batches,
    pad_polygons,
    pose_coefficients,
    pose_features,
    rect_limits,
)
from relotamp.geometry.footprint import RobotFootprint
from relotamp.geometry.polygon import ConvexPolygon
from relotamp.geometry.room import FixedScene
from relotamp.geometry.se2 import FloatArray

MAX_SAMPLE_SPACING = 0.02
"""Largest allowed path sample spacing (m): sampled checks are only as good as their density."""

_SPACING_RTOL = 1e-9


@dataclass(frozen=True, eq=False)
class SweepChecker:
    """Is the robot (optionally pushing an object) inside the workspace and clear of obstacles?

    `bounds` = (xmin, ymin, xmax, ymax) of the workspace, m.  `obstacles`: world polygons
    (M, K, 2), CCW, of the *other* objects (a list of (K_i, 2) arrays with different K is
    padded).  `fixed`: the room's fixed pieces (`relotamp.geometry.room`: obstacles, map
    cells, the outside of a non-rectangular boundary), which count like the walls: a pose
    near one is not inside.  `margin`: required clearance (m) from the walls, the fixed
    pieces and every obstacle, for the robot footprint and for the carried object.  `max_spacing`: the largest path sample
    spacing the caller may use, at most `MAX_SAMPLE_SPACING`.  Use `dataclasses.replace` to
    get a checker for a changed scene.
    """

    bounds: tuple[float, float, float, float]
    footprint: RobotFootprint = field(default_factory=RobotFootprint)
    obstacles: FloatArray = field(default_factory=lambda: np.zeros((0, 4, 2)))
    margin: float = 0.0
    max_spacing: float = MAX_SAMPLE_SPACING
    fixed: FixedScene | None = None
    _batch: PolygonBatch = field(init=False, repr=False)
    _limits: tuple[FloatArray, FloatArray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        b = tuple(float(v) for v in self.bounds)
        if len(b) != 4 or not all(np.isfinite(b)) or not (b[0] < b[2] and b[1] < b[3]):
            raise ValueError(f"bounds must be finite (xmin, ymin, xmax, ymax), got {self.bounds}")
        object.__setattr__(self, "bounds", b)
        object.__setattr__(self, "margin", _check_margin(self.margin))
        spacing = float(self.max_spacing)
        if not (0.0 < spacing <= MAX_SAMPLE_SPACING):
            raise ValueError(f"max_spacing must be in (0, {MAX_SAMPLE_SPACING}] m, got {self.max_spacing}")
        object.__setattr__(self, "max_spacing", spacing)

        obs = self.obstacles
        if isinstance(obs, Sequence) and not isinstance(obs, np.ndarray):
            obs = pad_polygons(obs) if len(obs) else np.zeros((0, 4, 2))
        obs = np.array(obs, dtype=float)
        if obs.ndim != 3 or obs.shape[-1] != 2 or obs.shape[1] < 3:
            raise ValueError(f"obstacles must have shape (M, K, 2) with K >= 3, got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            raise ValueError("obstacle vertices must be finite")
        x, y = obs[..., 0], obs[..., 1]
        area2 = np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
        bad = np.flatnonzero(area2 <= 0)
        if bad.size:
            raise ValueError(
                f"obstacle {int(bad[0])} is not a counter-clockwise polygon "
                "(use ConvexPolygon.at to get world vertices)"
            )
        obs.setflags(write=False)
        object.__setattr__(self, "obstacles", obs)
        object.__setattr__(self, "_batch", batch_from_vertices(obs))
        object.__setattr__(self, "_limits", rect_limits(b, self.margin))

    @property
    def num_obstacles(self) -> int:
        """M, the number of obstacle polygons."""
        return int(self.obstacles.shape[0])

    def _active(self, ignore: ArrayLike) -> np.ndarray:
        """Boolean mask (M,) of the obstacles that count, from indices or a mask to ignore."""
        ig = np.asarray(ignore)
        M = self.num_obstacles
        if ig.dtype == bool:
            if ig.shape != (M,):
                raise ValueError(f"boolean ignore mask must have shape ({M},), got {ig.shape}")
            return ~ig
        if ig.size and not np.issubdtype(ig.dtype, np.integer):
            raise ValueError(f"ignore must hold integer indices or be a boolean mask, got {ignore!r}")
        ig = ig.astype(np.intp).ravel()
        if np.any((ig < 0) | (ig >= M)):
            raise ValueError(f"ignore indices must be in [0, {M}), got {ignore!r}")
        keep = np.ones(M, dtype=bool)
        keep[ig] = False
        return keep

    def poses_free(
        self,
        X_WR: ArrayLike,
        carried: ConvexPolygon | None = None,
        carried_face: int | None = None,
        ignore: ArrayLike | None = None,
    ) -> np.ndarray:
        """(...,) bool for robot poses X_WR (..., 3): True iff the footprint (and the object
        `carried` on its face `carried_face`, if given) lies inside the workspace with
        clearance `margin` and comes no closer than `margin` to any obstacle not in `ignore`
        (indices or a boolean mask over obstacles).

        The robot and its carried object touch at the bumper by construction; that contact is
        not a collision, and the carried object must not be among the (non-ignored)
        obstacles.
        """
        X, batch = self._flat_poses(X_WR)
        parts = self._parts(X, carried, carried_face)
        free = self._inside(parts)

        obstacles = self._batch if ignore is None else self._batch.take(self._active(ignore))
        n_free = int(np.count_nonzero(free))
        if obstacles.size and n_free:
            if 4 * n_free >= 3 * free.size:
                free &= ~overlap_any(parts, obstacles, self.margin)
            else:  # many poses already failed at the walls: test only the others
                idx = np.flatnonzero(free)
                free[idx] = ~overlap_any([p.take(idx) for p in parts], obstacles, self.margin)
        return free.reshape(batch)

    def _inside(self, parts: list[PolygonBatch]) -> np.ndarray:
        """(P,) bool: every part inside the workspace (walls and fixed pieces) with clearance
        `margin`."""
        lo, hi = self._limits
        free = parts[0].inside_rect(lo, hi)
        for part in parts[1:]:
            free &= part.inside_rect(lo, hi)
        if self.fixed is not None:
            free = self.fixed.clear(parts, self.margin, free)
        return free

    def _hits(self, parts: list[PolygonBatch]) -> np.ndarray:
        """(P, M) bool: which obstacles some part comes within `margin` of."""
        hit = np.zeros((parts[0].size, self.num_obstacles), dtype=bool)
        for part in parts:
            hit |= overlap_pairwise_batches(part, self._batch, self.margin)
        return hit

    @staticmethod
    def _flat_poses(X_WR: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        X = np.asarray(X_WR, dtype=float)
        if X.ndim == 0 or X.shape[-1] != 3:
            raise ValueError(f"X_WR must have shape (..., 3), got {X.shape}")
        return X.reshape(-1, 3), X.shape[:-1]

    def _parts(self, X: FloatArray, carried: ConvexPolygon | None, carried_face: int | None) -> list[PolygonBatch]:
        """Robot footprint (and carried object) polygons at robot poses X (P, 3)."""
        if (carried is None) != (carried_face is None):
            raise ValueError("give both carried and carried_face, or neither")
        if carried_face is not None:
            if isinstance(carried_face, bool | np.bool_):
                raise ValueError(f"carried_face must be an integer, got {carried_face!r}")
            try:
                carried_face = operator.index(carried_face)
            except TypeError:
                raise ValueError(f"carried_face must be an integer, got {carried_face!r}") from None
        coef, ks = _part_coefficients(self.footprint, carried, carried_face)
        data = _matmul(coef, pose_features(X))  # one product for the robot and its load
        parts, row = [], 0
        for k in ks:
            parts.append(PolygonBatch(data[row : row + 5 * k + 3], k))
            row += 5 * k + 3
        return parts

    def _check_paths(self, poses: ArrayLike) -> FloatArray:
        P = np.asarray(poses, dtype=float)
        if P.ndim != 3 or P.shape[-1] != 3 or P.shape[1] < 1:
            raise ValueError(f"poses must have shape (N, S, 3) with S >= 1, got {P.shape}")
        if P.shape[0] and P.shape[1] > 1:
            step = np.hypot(*np.moveaxis(np.diff(P[..., :2], axis=1), -1, 0))
            worst = float(step.max())
            if worst > self.max_spacing * (1 + _SPACING_RTOL):
                raise ValueError(
                    f"path samples are up to {worst:.4g} m apart, more than "
                    f"max_spacing = {self.max_spacing} m; sample the path more densely"
                )
        return P

    def path_free(
        self,
        poses: ArrayLike,
        carried: ConvexPolygon | None = None,
        carried_face: int | None = None,
        ignore: ArrayLike | None = None,
    ) -> np.ndarray:
        """(N,) bool for N sampled robot paths `poses` (N, S, 3): free iff every sample is.

        This is a sampled check: the caller must include both end poses and keep consecutive
        samples at most `max_spacing` of travel apart (`segments.sample_pieces` does); a
        chord longer than that raises ValueError.  Motion between samples is not checked, so
        choose `margin` to cover it (points of the robot move at most about
        spacing * (1 + circumradius / turning radius) between samples).  Paths of different
        length can share a batch by repeating their last pose.
        """
        P = self._check_paths(poses)
        N, S, _ = P.shape
        return self.poses_free(P, carried, carried_face, ignore).reshape(N, S).all(axis=1)

    def first_collision(
        self,
        poses: ArrayLike,
        carried: ConvexPolygon | None = None,
        carried_face: int | None = None,
        ignore: ArrayLike | None = None,
    ) -> np.ndarray:
        """(N,) int: index of the first non-free sample of each path (N, S, 3), -1 if free.

        For diagnostics; same contract as `path_free`.
        """
        P = self._check_paths(poses)
        N, S, _ = P.shape
        bad = ~self.poses_free(P, carried, carried_face, ignore).reshape(N, S)
        return np.where(bad.any(axis=1), bad.argmax(axis=1), -1)

    def obstacles_hit(
        self,
        X_WR: ArrayLike,
        carried: ConvexPolygon | None = None,
        carried_face: int | None = None,
    ) -> np.ndarray:
        """(..., M) bool: which obstacles the robot (or its carried object) comes within
        `margin` of, ignoring walls.  For diagnostics and for finding blocking objects."""
        X, batch = self._flat_poses(X_WR)
        return self._hits(self._parts(X, carried, carried_face)).reshape(*batch, self.num_obstacles)

    def inside_and_hits(
        self,
        X_WR: ArrayLike,
        carried: ConvexPolygon | None = None,
        carried_face: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """`(inside (...,), hit (..., M))`: `poses_free` without obstacles and `obstacles_hit`
        from one placement of the polygons (the planner's sweeps need both)."""
        X, batch = self._flat_poses(X_WR)
        parts = self._parts(X, carried, carried_face)
        return self._inside(parts).reshape(batch), self._hits(parts).reshape(*batch, self.num_obstacles)


@lru_cache(maxsize=256)
def _part_coefficients(
    footprint: RobotFootprint, carried: ConvexPolygon | None, carried_face: int | None
) -> tuple[FloatArray, tuple[int, ...]]:
    """Stacked pose coefficients of the robot footprint and the carried object (in R)."""
    coefs = [pose_coefficients(footprint.polygon)]
    ks = [footprint.polygon.num_faces]
    if carried is not None:
        X_RO = footprint.object_offset_in_robot(carried, carried_face)
        coefs.append(pose_coefficients(carried, tuple(float(q) for q in X_RO)))
        ks.append(carried.num_faces)
    coef = np.vstack(coefs)
    coef.setflags(write=False)
    return coef, tuple(ks)


def sweep_failure(inside: bool, blocked: np.ndarray, names) -> str:
    """Why a swept path is not free, in the words every check uses ("leaves the workspace",
    "hits A, B"); "" when it is free.  `blocked` (m,) marks the objects it touches."""
    if not inside:
        return "leaves the workspace"
    hit = np.flatnonzero(blocked)
    return "hits " + ", ".join(names[i] for i in hit) if hit.size else ""
