"""The kinematic bicycle on the rear axle, with the car's actuator limits, batched.

One model serves the sampling MPC's rollouts, the controller conformance check and the
physics simulator (which drives the car body kinematically with it), so they all agree on
what a command does.

A step of `dt` seconds: the actuators first move toward the command — speed by at most
`max_acceleration * dt`, steering by at most `max_steering_rate * dt`, both clamped to
their limits — then the car drives the exact arc of the new steering,
theta' = v tan(delta) / L, for the trapezoidal travel (v_old + v_new) / 2 * dt (v signed,
negative in reverse).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from relotamp.geometry.se2 import FloatArray, wrap_angle
from relotamp.interfaces.controller import CarLimits, CarState
from relotamp.interfaces.segments import integrate_pieces


def limit_commands(
    limits: CarLimits,
    speed: ArrayLike,
    steering: ArrayLike,
    cmd_speed: ArrayLike,
    cmd_steering: ArrayLike,
    dt: float,
) -> tuple[FloatArray, FloatArray]:
    """The speed and steering the actuators reach in `dt` from (`speed`, `steering`)
    toward the command, within the rate and magnitude limits (broadcast)."""
    speed = np.asarray(speed, dtype=float)
    steering = np.asarray(steering, dtype=float)
    dv = limits.max_acceleration * dt
    dd = limits.max_steering_rate * dt
    v = np.clip(np.clip(cmd_speed, -limits.max_speed, limits.max_speed), speed - dv, speed + dv)
    d = np.clip(np.clip(cmd_steering, -limits.max_steering, limits.max_steering), steering - dd, steering + dd)
    return np.clip(v, -limits.max_speed, limits.max_speed), np.clip(d, -limits.max_steering, limits.max_steering)


def bicycle_step(
    limits: CarLimits,
    pose: ArrayLike,
    speed: ArrayLike,
    steering: ArrayLike,
    cmd_speed: ArrayLike,
    cmd_steering: ArrayLike,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One step of `dt` s: (pose (..., 3) with wrapped heading, speed (...), steering (...))."""
    pose = np.asarray(pose, dtype=float)
    v0 = np.asarray(speed, dtype=float)
    v1, d1 = limit_commands(limits, v0, steering, cmd_speed, cmd_steering, dt)
    travel = 0.5 * (v0 + v1) * dt
    out = integrate_pieces(pose, np.tan(d1) / limits.wheelbase, travel)
    out[..., 2] = wrap_angle(out[..., 2])
    return out, v1, d1


def rollout(
    limits: CarLimits,
    pose: ArrayLike,
    speed: ArrayLike,
    steering: ArrayLike,
    cmd_speed: ArrayLike,
    cmd_steering: ArrayLike,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Roll K cars out over H steps of command sequences, batched over K.

    `pose` (K, 3) or (3,), `speed`/`steering` (K,) or scalars, `cmd_*` (K, H).  Returns
    poses (K, H, 3), speeds (K, H), steerings (K, H): the state after each step.
    """
    cmd_speed = np.atleast_2d(np.asarray(cmd_speed, dtype=float))
    cmd_steering = np.atleast_2d(np.asarray(cmd_steering, dtype=float))
    k, h = np.broadcast_shapes(cmd_speed.shape, cmd_steering.shape)
    cmd_speed = np.broadcast_to(cmd_speed, (k, h))
    cmd_steering = np.broadcast_to(cmd_steering, (k, h))
    p = np.broadcast_to(np.asarray(pose, dtype=float), (k, 3)).copy()
    v = np.broadcast_to(np.asarray(speed, dtype=float), (k,)).copy()
    d = np.broadcast_to(np.asarray(steering, dtype=float), (k,)).copy()
    poses = np.empty((k, h, 3))
    speeds = np.empty((k, h))
    steers = np.empty((k, h))
    for j in range(h):  # H is short (tens); each step is batched over the K rollouts
        p, v, d = bicycle_step(limits, p, v, d, cmd_speed[:, j], cmd_steering[:, j], dt)
        poses[:, j], speeds[:, j], steers[:, j] = p, v, d
    return poses, speeds, steers


@dataclass
class BicycleCar:
    """A single simulated car: the state the simulator and the conformance check advance."""

    limits: CarLimits
    pose: FloatArray
    speed: float = 0.0
    steering: float = 0.0

    def step(self, cmd_speed: float, cmd_steering: float, dt: float) -> None:
        """Apply one command for `dt` seconds."""
        p, v, d = bicycle_step(self.limits, self.pose, self.speed, self.steering, cmd_speed, cmd_steering, dt)
        self.pose, self.speed, self.steering = p, float(v), float(d)

    def state(self) -> CarState:
        """The measured state a tracker receives."""
        return CarState(float(self.pose[0]), float(self.pose[1]), float(self.pose[2]), self.speed, self.steering)
