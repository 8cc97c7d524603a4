"""Pure pursuit on the rear axle, forward and in reverse."""

from __future__ import annotations

import math

import numpy as np

from relotamp.geometry.se2 import FloatArray
from relotamp.interfaces.controller import CarLimits, CarState, Controller, Tracker
from relotamp.plan.timing import TimedTrajectory
from relotamp.plan.tracking import RunTracker, run_options


def pursuit_steering(pose: FloatArray, target: FloatArray, gear: int, wheelbase: float) -> float:
    """The steering that puts the rear axle on the circle through `target` (x, y).

    Forward: delta = atan(2 L sin(alpha) / l) with alpha from the heading to the target.
    In reverse the car pursues a point behind it: alpha is measured from the backward
    axis (heading + pi) and delta = -atan(2 L sin(alpha) / l), because backing up with
    steering delta turns the backward axis by -tan(delta) / L per metre.
    """
    dx, dy = float(target[0] - pose[0]), float(target[1] - pose[1])
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        return 0.0
    axis = pose[2] if gear > 0 else pose[2] + math.pi
    alpha = math.atan2(dy, dx) - axis
    return gear * math.atan(2.0 * wheelbase * math.sin(alpha) / dist)


class PurePursuitTracker(RunTracker):
    def __init__(self, trajectory, limits, *, lookahead_min, lookahead_gain, **kw):
        super().__init__(trajectory, limits, **kw)
        self.lookahead_min = lookahead_min
        self.lookahead_gain = lookahead_gain

    def steer(self, state: CarState, pose: FloatArray, speed: float) -> float:
        prog = self.progress
        lookahead = max(self.lookahead_min, self.lookahead_gain * abs(speed))
        target = prog.pose_at(np.array(prog.s + lookahead))
        return pursuit_steering(pose, target, prog.gear, self.limits.wheelbase)


class PurePursuit(Controller):
    """Pure pursuit with a speed-scaled look-ahead `max(lookahead_min, lookahead_gain * |v|)`
    (m, s) on the current motion run; past a run's end it pursues the end heading's line.

    `end_tolerance` (m): how close to a run's end the car stops; `stop_speed` (m/s): the
    measured speed below which the car counts as at rest there (see `RunTracker`)."""

    def __init__(
        self,
        lookahead_min: float = 0.15,
        lookahead_gain: float = 0.5,
        end_tolerance: float = 0.005,
        stop_speed: float = 0.01,
    ):
        for name, value in (("lookahead_min", lookahead_min), ("lookahead_gain", lookahead_gain)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite non-negative number, got {value}")
        if not lookahead_min > 0:
            raise ValueError(f"lookahead_min must be positive, got {lookahead_min}")
        self.lookahead_min = float(lookahead_min)
        self.lookahead_gain = float(lookahead_gain)
        self.run_options = run_options(end_tolerance, stop_speed)

    def start(self, trajectory: TimedTrajectory, limits: CarLimits) -> Tracker:
        return PurePursuitTracker(
            trajectory,
            limits,
            lookahead_min=self.lookahead_min,
            lookahead_gain=self.lookahead_gain,
            **self.run_options,
        )
