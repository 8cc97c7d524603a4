"""The executor's options, checked once, with the safe defaults of docs/execution.md."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from relotamp.errors import InputError
from relotamp.rosbridge.client import check_url
from relotamp.rosbridge.topics import DEFAULT_CAR, DEFAULT_POSE_PATTERN, CarTopics


@dataclass(frozen=True)
class ExecConfig:
    """Everything a run needs besides the task and the plan.

    Rates and durations are in the executor's clock: wall seconds times `time_scale` (1 on a
    real car; `mushr-sim --speedup X` needs `time_scale=X`, and the pre-flight check refuses
    a mismatch between the pose stamps and this clock).
    """

    url: str = "ws://127.0.0.1:9090"
    ros: int = 1
    car: str = DEFAULT_CAR
    command_topic: str | None = None
    pose_topic: str | None = None
    object_pattern: str = DEFAULT_POSE_PATTERN
    controller: str = "pure-pursuit"
    controller_options: dict[str, Any] = field(default_factory=dict)
    command_rate: float = 30.0  # Hz; MuSHR's mux needs >= 20 (0.2 s timeout)
    min_pose_rate: float = 10.0  # Hz of fresh poses needed to start
    pose_timeout: float = 0.2  # s without a pose: stop
    preflight_time: float = 0.5  # s of poses watched before starting
    start_position_tol: float = 0.05  # m between the observed and the planned start
    start_heading_tol: float = 0.1  # rad
    max_cross_track: float = 0.1  # m
    bounds_margin: float = 0.05  # m the footprint may leave the room before a stop
    stop_duration: float = 0.3  # s of zero-speed commands before going silent
    latency: float = 0.03  # s from a command to its effect, compensated by prediction
    frame: tuple[float, float, float] = (0.0, 0.0, 0.0)  # pose frame origin in the room frame
    time_scale: float = 1.0
    object_feedback: bool = False
    object_position_tol: float = 0.03  # m from where the plan put an object: re-plan
    object_heading_tol: float = 0.1  # rad
    max_replans: int = 2
    replan_budget: float | None = None  # s; default: the task's planner budget
    dry_run: bool = False
    record: Path | None = None
    force: bool = False  # overwrite the record file

    def __post_init__(self) -> None:
        check_url(self.url)
        positive = ("command_rate", "min_pose_rate", "pose_timeout", "preflight_time", "max_cross_track", "time_scale")
        for name in positive:
            _check(name, getattr(self, name), positive=True)
        for name in ("start_position_tol", "start_heading_tol", "bounds_margin", "stop_duration", "latency"):
            _check(name, getattr(self, name))
        for name in ("object_position_tol", "object_heading_tol"):
            _check(name, getattr(self, name))
        if self.command_rate < 20.0:
            raise InputError(
                f"command_rate must be >= 20 Hz (the mux drops inputs after 0.2 s), got {self.command_rate:g}"
            )
        if not (isinstance(self.max_replans, int) and self.max_replans >= 0):
            raise InputError(f"max_replans must be a non-negative integer, got {self.max_replans!r}")
        if len(self.frame) != 3 or not all(math.isfinite(float(v)) for v in self.frame):
            raise InputError(f"frame must be three finite numbers x, y, theta, got {self.frame!r}")
        if self.replan_budget is not None:
            _check("replan_budget", self.replan_budget, positive=True)
        try:
            self.topics()
        except ValueError as exc:
            raise InputError(str(exc)) from None
        if self.record is not None and Path(self.record).exists() and not self.force:
            raise InputError(f"{self.record} exists; pass --force to overwrite it")

    def topics(self) -> CarTopics:
        return CarTopics.make(self.ros, self.car, self.command_topic, self.pose_topic, self.object_pattern)


def _check(name: str, value: Any, positive: bool = False) -> None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise InputError(f"{name} must be a finite {'positive' if positive else 'non-negative'} number, got {value!r}")
