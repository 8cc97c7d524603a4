"""Exact 2-D geometry: SE(2) poses, convex polygons, pushing contact, collision checks.

Pure numpy, batched over leading axes.  Names follow Drake's monogram notation: `X_WR` is the
pose of robot R in world W, `p_BQ` is point Q in frame B.  Poses are float arrays (..., 3) of
(x, y, theta) in metres and radians.
"""

from relotamp.geometry.collision import (
    GEOMETRY_TOL,
    edge_normals,
    pad_polygons,
    polygon_distance_paired,
    polygon_penetration_paired,
    polygons_inside_rect,
    polygons_overlap,
    polygons_overlap_paired,
)
from relotamp.geometry.footprint import (
    DEFAULT_FOOTPRINT,
    RobotFootprint,
    all_pushing_poses,
    carried_object_pose,
    object_offset_in_robot,
    pushing_pose,
)
from relotamp.geometry.polygon import ConvexPolygon
from relotamp.geometry.se2 import (
    angle_distance,
    compose,
    inverse,
    pose_distance,
    rotate,
    transform_points,
    unit_vector,
    wrap_angle,
)
from relotamp.geometry.sweep import MAX_SAMPLE_SPACING, SweepChecker

__all__ = [
    "DEFAULT_FOOTPRINT",
    "GEOMETRY_TOL",
    "MAX_SAMPLE_SPACING",
    "ConvexPolygon",
    "RobotFootprint",
    "SweepChecker",
    "all_pushing_poses",
    "angle_distance",
    "carried_object_pose",
    "compose",
    "edge_normals",
    "inverse",
    "object_offset_in_robot",
    "pad_polygons",
    "polygon_distance_paired",
    "polygon_penetration_paired",
    "polygons_inside_rect",
    "polygons_overlap",
    "polygons_overlap_paired",
    "pose_distance",
    "pushing_pose",
    "rotate",
    "transform_points",
    "unit_vector",
    "wrap_angle",
]
