"""The kinematic world of `mushr-sim`: one car on the bicycle model and rigid blocks.

Blocks move only when the bumper drives them (the `kinematic` physics of docs/execution.md):
a block whose outline, in the car frame, reaches the bumper line (x = front) within the
bumper's width while the car drives forward becomes attached and then moves rigidly with
the car; when its centre is within the bumper's width it is first turned so that its face
nearest the bumper lies flush (keeping its lateral offset), as a flat pusher aligns a
block in a quasi-static push, else it is only shoved out to the bumper line; it is
released when the car backs up.  Side contacts and
block-block contacts are not modelled.  The mux: the last command holds for
`mux_timeout` seconds, after which the car is commanded to speed 0, as MuSHR's Ackermann
mux does when its input times out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from relotamp.geometry.bicycle import BicycleCar
from relotamp.geometry.polygon import ConvexPolygon
from relotamp.geometry.se2 import FloatArray, compose, inverse, transform_points

MUX_TIMEOUT = 0.2
"""MuSHR's Ackermann mux drops an input after 0.2 s without a message."""

_CONTACT = 0.003  # a block within 3 mm ahead of the bumper line is touched
_SHOVE = 0.03  # at most this deep behind the bumper line counts as a bumper contact


@dataclass
class Block:
    name: str
    polygon: ConvexPolygon
    pose: FloatArray
    X_RO: FloatArray | None = None  # pose in the car frame while attached to the bumper


@dataclass
class Mux:
    """The navigation input of the car's mux: last command and when it came (sim s)."""

    timeout: float = MUX_TIMEOUT
    speed: float = 0.0
    steering: float = 0.0
    received: float = -np.inf

    def command(self, speed: float, steering: float, t: float) -> None:
        self.speed, self.steering, self.received = float(speed), float(steering), float(t)

    def output(self, t: float) -> tuple[float, float]:
        """(speed, steering) the car applies at `t`: the input, or speed 0 after a timeout."""
        if t - self.received > self.timeout:
            return 0.0, self.steering
        return self.speed, self.steering


@dataclass
class KinematicWorld:
    """The car, the blocks, the mux; `step` advances them by `dt` seconds."""

    car: BicycleCar
    front: float
    width: float
    blocks: dict[str, Block]
    mux: Mux = field(default_factory=Mux)
    t: float = 0.0

    @classmethod
    def from_task(cls, task, car_pose: FloatArray | None = None) -> KinematicWorld:
        """The task's room: the car at its start (or `car_pose`), the blocks at theirs."""
        robot = task.robot
        pose = np.array(robot.start.as_tuple() if car_pose is None else car_pose, dtype=float)
        blocks = {
            o.name: Block(o.name, o.shape.polygon(), np.array(o.pose.as_tuple(), dtype=float)) for o in task.objects
        }
        return cls(BicycleCar(robot.car_limits(), pose), robot.front, robot.width, blocks)

    def step(self, dt: float) -> None:
        speed, steering = self.mux.output(self.t)
        self.car.step(speed, steering, dt)
        self.t += dt
        pose = self.car.pose
        bx = float(pose[0]) + self.front * math.cos(float(pose[2]))  # bumper centre
        by = float(pose[1]) + self.front * math.sin(float(pose[2]))
        for block in self.blocks.values():
            if block.X_RO is not None and self.car.speed < 0:
                block.X_RO = None  # backing away releases the block
            if block.X_RO is None and self.car.speed > 0:
                reach = 0.5 * self.width + block.polygon.circumradius + _CONTACT
                if math.hypot(float(block.pose[0]) - bx, float(block.pose[1]) - by) <= reach:
                    self._touch(block, pose)
            if block.X_RO is not None:
                block.pose = compose(pose, block.X_RO)

    def _touch(self, block: Block, pose: FloatArray) -> None:
        X_RO = compose(inverse(pose), block.pose)
        p = transform_points(X_RO, block.polygon.vertices)
        half = 0.5 * self.width
        if p[:, 1].max() < -half or p[:, 1].min() > half:
            return
        # the block's nearest point to the bumper among those within the bumper's width
        inside = np.abs(p[:, 1]) <= half
        xs = [p[inside, 0].min()] if inside.any() else []
        for i in range(len(p)):  # edges crossing y = +-half
            a, b = p[i], p[(i + 1) % len(p)]
            for edge_y in (-half, half):
                if (a[1] - edge_y) * (b[1] - edge_y) < 0:
                    u = (edge_y - a[1]) / (b[1] - a[1])
                    xs.append(a[0] + u * (b[0] - a[0]))
        gap = min(xs) - self.front
        if not -_SHOVE <= gap <= _CONTACT:
            return
        X_RO = X_RO.copy()
        if abs(X_RO[1]) <= half:
            # a flat bumper turns the block until its nearest face lies flush (the steady
            # state of a quasi-static push); the lateral offset stays (the bumper grips)
            poly = block.polygon
            normals = poly.face_normal_angles + X_RO[2]  # in the car frame
            k = int(np.argmin(np.abs(np.angle(np.exp(1j * (normals - np.pi))))))
            X_RO[2] = float(np.angle(np.exp(1j * (np.pi - poly.face_normal_angles[k]))))
            X_RO[0] = self.front + float(poly.apothems[k])
        else:
            X_RO[0] -= min(gap, 0.0)  # a grazing corner: shoved out, carried as it is
        block.X_RO = X_RO

    def nudge(self, name: str, dx: float, dy: float, dtheta: float = 0.0) -> None:
        """Move a block by a vector (a fault: someone kicked it); it leaves the bumper."""
        block = self.blocks[name]
        block.X_RO = None
        block.pose = block.pose + np.array([dx, dy, dtheta])
