"""The car driven kinematically: the plant's car body follows the kinematic bicycle model.

Each control period the car's pose is *measured* from the plant (the planar joint's
x, y, theta), the controller's command goes through the bicycle model with its speed,
steering-rate and acceleration limits (`relotamp.geometry.bicycle.bicycle_step`) from that
pose, and the joint's velocities are set so that the body reaches the bicycle's next pose
at the end of the period.  The plant then integrates the body with contact: the car is
heavy (`PhysicsParams.car_mass`), so a pushed block's reaction changes its motion by
micrometres, while the block feels a bumper moving exactly as the car would.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from relotamp.geometry.bicycle import bicycle_step
from relotamp.interfaces.controller import CarLimits, CarState, DriveCommand


class KinematicCar:
    """The bicycle model's actuator state (speed, steering) and the plant's car joint."""

    def __init__(self, joint: Any, plant_context: Any, limits: CarLimits):
        self.joint = joint
        self.context = plant_context
        self.limits = limits
        self.speed = 0.0
        self.steering = 0.0

    def pose(self) -> np.ndarray:
        """The measured rear-axle pose (x, y, theta) of the car body in the plant."""
        p = self.joint.get_translation(self.context)
        return np.array([float(p[0]), float(p[1]), float(self.joint.get_rotation(self.context))])

    def state(self) -> CarState:
        """What the tracker sees: the measured pose with the actuators' speed and steering."""
        x, y, th = self.pose()
        return CarState(x, y, math.remainder(th, 2 * math.pi), self.speed, self.steering)

    def apply(self, command: DriveCommand, period: float) -> None:
        """Drive toward `command` for `period` seconds: set the joint velocities that carry
        the body from its measured pose to the bicycle model's pose after the period."""
        pose = self.pose()
        nxt, v, d = bicycle_step(self.limits, pose, self.speed, self.steering, command.speed, command.steering, period)
        self.speed, self.steering = float(v), float(d)
        dxy = (nxt[:2] - pose[:2]) / period
        dth = math.remainder(float(nxt[2]) - float(pose[2]), 2 * math.pi) / period
        self.joint.set_translational_velocity(self.context, dxy)
        self.joint.set_angular_velocity(self.context, dth)

    def stop(self) -> None:
        """Zero the joint velocities (the car at rest)."""
        self.speed = 0.0
        self.joint.set_translational_velocity(self.context, np.zeros(2))
        self.joint.set_angular_velocity(self.context, 0.0)
