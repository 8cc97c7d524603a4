"""Robot footprint and the robot-object contact geometry of pushing (DESIGN.md section 2).

Frames: W world, R robot (origin at the rear-axle centre, x forward), O object (origin at
the object's reference point).  A push keeps the object rigidly at the bumper, so the pose
of the object in the robot frame, X_RO, is a constant per pushing face.

Contact point choice.  The bumper centre touches face k at the foot of the perpendicular
from the object's origin to the face line, `c(o) + a_k n_k` (`ConvexPolygon.contact_points`),
so the push line passes through the object's reference point and the robot pose is
p_R = c(o) - (LF + a_k) u(theta_R), exactly as in the paper.  For regular polygons and
rectangles (all benchmark objects) this is the face midpoint.  For an irregular polygon it
may differ from the midpoint, and for a very obtuse face it may even lie outside the face
segment (`ConvexPolygon.contact_on_face` is then False): the bumper would miss the face, so
callers that allow such shapes should not push on those faces.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from relotamp.geometry.polygon import ConvexPolygon
from relotamp.geometry.se2 import FloatArray, compose, inverse, wrap_angle


def _face_indices(polygon: ConvexPolygon, face_index: ArrayLike) -> np.ndarray:
    k = np.asarray(face_index)
    if not np.issubdtype(k.dtype, np.integer):
        if k.dtype == bool or not np.all(np.mod(k, 1) == 0):
            raise ValueError(f"face_index must be an integer, got {face_index!r}")
        k = k.astype(np.intp)
    if np.any(k < 0) or np.any(k >= polygon.num_faces):
        raise ValueError(f"face_index must be in [0, {polygon.num_faces}), got {face_index!r}")
    return k


@dataclass(frozen=True)
class RobotFootprint:
    """Rectangular footprint of the car in its rear-axle frame R.

    `rear` = LB (m behind the axle), `front` = LF (axle to bumper), `width` = w.  Defaults are
    the MuSHR values of the reference code.
    """

    rear: float = 0.12
    front: float = 0.375
    width: float = 0.285

    def __post_init__(self) -> None:
        for name in ("rear", "front", "width"):
            value = float(getattr(self, name))
            if not (value > 0 and np.isfinite(value)):
                raise ValueError(f"RobotFootprint.{name} must be positive and finite, got {value}")
            object.__setattr__(self, name, value)

    @cached_property
    def polygon(self) -> ConvexPolygon:
        """Footprint rectangle x in [-LB, LF], y in [-w/2, w/2]; face 0 is the bumper (+x)."""
        hw = 0.5 * self.width
        return ConvexPolygon.from_vertices([[self.front, -hw], [self.front, hw], [-self.rear, hw], [-self.rear, -hw]])

    def object_offset_in_robot(self, polygon: ConvexPolygon, face_index: int) -> FloatArray:
        """X_RO (3,): the carried object's pose in the robot frame when pushing face k.

        The object sits LF + a_k ahead of the axle on the robot's axis, rotated so that its
        face k normal points back at the robot.
        """
        k = int(_face_indices(polygon, face_index))
        return np.array(
            [
                self.front + polygon.apothems[k],
                0.0,
                wrap_angle(-polygon.face_normal_angles[k] - np.pi),
            ]
        )

    def _robot_in_object(self, polygon: ConvexPolygon) -> FloatArray:
        """X_OR (K, 3) for every face: the pushing poses of an object at the identity."""
        r = self.front + polygon.apothems
        phi = polygon.face_normal_angles
        return np.stack([r * np.cos(phi), r * np.sin(phi), wrap_angle(phi + np.pi)], axis=-1)

    def pushing_pose(self, X_WO: ArrayLike, polygon: ConvexPolygon, face_index: ArrayLike) -> FloatArray:
        """X_WR (..., 3): robot pose whose bumper centre touches face k of the object at X_WO,
        heading along the face's inward normal (theta_R = theta_O + phi_k + pi).

        `face_index` is an int or an integer array broadcasting against X_WO's batch shape.
        """
        k = _face_indices(polygon, face_index)
        return compose(X_WO, self._robot_in_object(polygon)[k])

    def all_pushing_poses(self, X_WO: ArrayLike, polygon: ConvexPolygon) -> FloatArray:
        """X_WR (..., K, 3): pushing poses of every face for objects at X_WO (..., 3)."""
        X_WO = np.asarray(X_WO, dtype=float)
        return compose(X_WO[..., None, :], self._robot_in_object(polygon))

    def carried_object_pose(self, X_WR: ArrayLike, polygon: ConvexPolygon, face_index: ArrayLike) -> FloatArray:
        """X_WO (..., 3) of an object pushed on face k by the robot at X_WR (inverse of
        `pushing_pose`: the object rigidly at the bumper)."""
        k = _face_indices(polygon, face_index)
        X_RO = inverse(self._robot_in_object(polygon))[k]
        return compose(X_WR, X_RO)


DEFAULT_FOOTPRINT = RobotFootprint()


def pushing_pose(
    X_WO: ArrayLike,
    polygon: ConvexPolygon,
    face_index: ArrayLike,
    footprint: RobotFootprint = DEFAULT_FOOTPRINT,
) -> FloatArray:
    """Module-level form of `RobotFootprint.pushing_pose` (default footprint)."""
    return footprint.pushing_pose(X_WO, polygon, face_index)


def all_pushing_poses(
    X_WO: ArrayLike, polygon: ConvexPolygon, footprint: RobotFootprint = DEFAULT_FOOTPRINT
) -> FloatArray:
    """Module-level form of `RobotFootprint.all_pushing_poses` (default footprint)."""
    return footprint.all_pushing_poses(X_WO, polygon)


def carried_object_pose(
    X_WR: ArrayLike,
    polygon: ConvexPolygon,
    face_index: ArrayLike,
    footprint: RobotFootprint = DEFAULT_FOOTPRINT,
) -> FloatArray:
    """Module-level form of `RobotFootprint.carried_object_pose` (default footprint)."""
    return footprint.carried_object_pose(X_WR, polygon, face_index)


def object_offset_in_robot(
    polygon: ConvexPolygon, face_index: int, footprint: RobotFootprint = DEFAULT_FOOTPRINT
) -> FloatArray:
    """Module-level form of `RobotFootprint.object_offset_in_robot` (default footprint)."""
    return footprint.object_offset_in_robot(polygon, face_index)
