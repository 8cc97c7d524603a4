"""The ROS messages the MuSHR executor and simulator exchange, as rosbridge JSON dicts.

ROS 1 and ROS 2 differ in the type names (`pkg/Type` vs `pkg/msg/Type`) and in the
header: ROS 1 has `seq` and a stamp of `secs`/`nsecs`, ROS 2 no `seq` and `sec`/`nanosec`.
Parsers accept both stamp spellings, so a client reads either bridge.
"""

from __future__ import annotations

import math
from typing import Any, Literal

RosVersion = Literal[1, 2]

Msg = dict[str, Any]


def check_ros(ros: int) -> RosVersion:
    """`ros` as a ROS major version, 1 or 2 (ValueError otherwise)."""
    if ros not in (1, 2):
        raise ValueError(f"ROS version must be 1 or 2, got {ros!r}")
    return ros  # type: ignore[return-value]


def type_name(package: str, name: str, ros: int) -> str:
    """`geometry_msgs/PoseStamped` (ROS 1) or `geometry_msgs/msg/PoseStamped` (ROS 2)."""
    return f"{package}/{name}" if check_ros(ros) == 1 else f"{package}/msg/{name}"


def pose_type(ros: int) -> str:
    return type_name("geometry_msgs", "PoseStamped", ros)


def drive_type(ros: int) -> str:
    return type_name("ackermann_msgs", "AckermannDriveStamped", ros)


def stamp(t: float, ros: int) -> Msg:
    """A time stamp of `t` seconds (non-negative) in the version's field names."""
    t = max(0.0, float(t))
    secs = int(math.floor(t))
    nsecs = min(int(round((t - secs) * 1e9)), 999_999_999)
    return {"secs": secs, "nsecs": nsecs} if check_ros(ros) == 1 else {"sec": secs, "nanosec": nsecs}


def stamp_seconds(value: Msg) -> float:
    """Seconds of a stamp in either spelling (KeyError/TypeError on a malformed one)."""
    if "secs" in value:
        return float(value["secs"]) + float(value["nsecs"]) * 1e-9
    return float(value["sec"]) + float(value["nanosec"]) * 1e-9


def header(t: float, frame_id: str, ros: int, seq: int = 0) -> Msg:
    h: Msg = {"stamp": stamp(t, ros), "frame_id": frame_id}
    if ros == 1:
        h = {"seq": int(seq), **h}
    return h


def pose_stamped(x: float, y: float, theta: float, t: float, frame_id: str, ros: int, seq: int = 0) -> Msg:
    """A planar pose as `geometry_msgs/PoseStamped` (z = 0, rotation about z)."""
    half = 0.5 * float(theta)
    return {
        "header": header(t, frame_id, ros, seq),
        "pose": {
            "position": {"x": float(x), "y": float(y), "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)},
        },
    }


def yaw(q: Msg) -> float:
    """The heading (rotation about z) of a quaternion dict, whatever its tilt."""
    x, y, z, w = (float(q[k]) for k in ("x", "y", "z", "w"))
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def parse_pose_stamped(msg: Msg) -> tuple[float, float, float, float]:
    """(stamp seconds, x, y, heading) of a `PoseStamped` dict; ValueError if malformed."""
    try:
        t = stamp_seconds(msg["header"]["stamp"])
        p = msg["pose"]["position"]
        values = (t, float(p["x"]), float(p["y"]), yaw(msg["pose"]["orientation"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"not a PoseStamped message: {exc!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError("PoseStamped with a non-finite value")
    return values


def drive_stamped(speed: float, steering: float, t: float, ros: int, frame_id: str = "base_link", seq: int = 0) -> Msg:
    """An `ackermann_msgs/AckermannDriveStamped`: speed (m/s) and steering angle (rad);
    zero rates mean 'as fast as the car can' in the MuSHR stack."""
    return {
        "header": header(t, frame_id, ros, seq),
        "drive": {
            "steering_angle": float(steering),
            "steering_angle_velocity": 0.0,
            "speed": float(speed),
            "acceleration": 0.0,
            "jerk": 0.0,
        },
    }


def parse_drive_stamped(msg: Msg) -> tuple[float, float, float]:
    """(stamp seconds, speed, steering) of an `AckermannDriveStamped` dict; ValueError if
    malformed or not finite."""
    try:
        t = stamp_seconds(msg["header"]["stamp"])
        values = (t, float(msg["drive"]["speed"]), float(msg["drive"]["steering_angle"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"not an AckermannDriveStamped message: {exc!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError("AckermannDriveStamped with a non-finite value")
    return values
