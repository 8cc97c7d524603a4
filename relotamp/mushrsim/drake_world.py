"""`mushr-sim --physics drake`: the drake-sim plugin's MultibodyPlant behind the same
interface as `KinematicWorld` (car, blocks, mux, step, nudge).

The plant is the simulation issue's model (`relotamp.physics.plant.build_model`: blocks
with floor and bumper friction, the car body on a planar joint) and its car is driven the
same way (`relotamp.physics.car.KinematicCar`: each step the bicycle model's velocities
from the measured pose), so the blocks feel real contact: they slide, turn and may leave
the bumper.  The simulator does not know the plan, so blocks far from the car (beyond
`lock_distance` from the bumper) have their joints locked and their floor contact
filtered, re-decided every `lock_period` simulated seconds; that is what lets 8 blocks run
faster than real time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from relotamp.errors import InputError
from relotamp.mushrsim.world import Mux


@dataclass
class _CarView:
    """What `MushrSim` reads of the car: pose (x, y, theta) and signed speed."""

    owner: DrakeWorld

    @property
    def pose(self) -> np.ndarray:
        return self.owner._car.pose()

    @property
    def speed(self) -> float:
        return self.owner._car.speed


@dataclass
class _BlockView:
    owner: DrakeWorld
    name: str

    @property
    def pose(self) -> np.ndarray:
        plant, pc = self.owner._model.plant, self.owner._pc
        X = plant.GetFreeBodyPose(pc, self.owner._model.blocks[self.name])
        p = X.translation()
        return np.array([float(p[0]), float(p[1]), float(X.rotation().ToRollPitchYaw().yaw_angle())])


class DrakeWorld:
    """The plant, stepped by `step(dt)` with the mux's output as the car's command."""

    fixed_step = True  # MushrSim steps it by whole `SimConfig.step`s (a multiple of the plant's)
    step_in_thread = True  # MushrSim steps it in a worker thread: the link is read meanwhile

    def __init__(
        self,
        task: Any,
        car_pose: Any = None,
        lock_distance: float = 0.6,
        lock_period: float = 0.1,
        physics: dict | None = None,
    ):
        try:
            from pydrake.systems.analysis import Simulator

            from relotamp.physics.car import KinematicCar
            from relotamp.physics.plant import PhysicsParams, build_model
        except ImportError as exc:
            raise InputError(f"--physics drake needs pydrake: {exc}") from None
        if car_pose is not None:
            from relotamp.task.model import Pose2

            x, y, th = (float(v) for v in car_pose)
            task = task.model_copy(update={"robot": task.robot.model_copy(update={"start": Pose2(x=x, y=y, theta=th)})})
        self.task = task
        self.params = PhysicsParams(**(physics or {}))  # the plugin's defaults (hydroelastic)
        self._model = build_model(task, self.params)
        self._sim = Simulator(self._model.diagram)
        root = self._sim.get_mutable_context()
        self._pc = self._model.plant.GetMyMutableContextFromRoot(root)
        self._sg = self._model.scene_graph.GetMyMutableContextFromRoot(root)
        self._car = KinematicCar(self._model.car_joint, self._pc, task.robot.car_limits())
        self._sim.Initialize()
        self.front = task.robot.front
        self.mux = Mux()
        self.t = 0.0
        self.car = _CarView(self)
        self.blocks = {o.name: _BlockView(self, o.name) for o in task.objects}
        self._joints = {n: self._floating_joint(n) for n in self.blocks}
        self._locked: dict[str, Any] = {}
        self.lock_distance = lock_distance
        self.lock_period = lock_period
        self._next_lock = 0.0
        self._reach = {o.name: o.shape.polygon().circumradius for o in task.objects}

    def _floating_joint(self, name: str) -> Any:
        from pydrake.multibody.tree import JointIndex

        plant, body = self._model.plant, self._model.blocks[name]
        for j in range(plant.num_joints()):
            joint = plant.get_joint(JointIndex(j))
            if joint.child_body().index() == body.index():
                return joint
        raise RuntimeError(f"block {name} has no floating joint")

    def _update_locks(self) -> None:
        from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

        pose = self.car.pose
        bx = pose[0] + self.front * math.cos(pose[2])
        by = pose[1] + self.front * math.sin(pose[2])
        reach = self.lock_distance + 0.5 * self.task.robot.width + self.task.robot.front + self.task.robot.rear
        want = set()
        for name, block in self.blocks.items():
            p = block.pose if name not in self._locked else self._locked[name][1]
            near_car = math.hypot(p[0] - pose[0], p[1] - pose[1]) <= reach
            near_bumper = math.hypot(p[0] - bx, p[1] - by) <= self.lock_distance + self._reach[name]
            if not (near_car or near_bumper):
                want.add(name)
        if want == set(self._locked):
            return
        filters = self._model.scene_graph.collision_filter_manager(self._sg)
        for name in set(self._locked) - want:
            filters.RemoveDeclaration(self._locked.pop(name)[0])
            self._joints[name].Unlock(self._pc)
        for name in want - set(self._locked):
            pose_now = self.blocks[name].pose
            self._joints[name].Lock(self._pc)
            decl = filters.ApplyTransient(
                CollisionFilterDeclaration().ExcludeBetween(
                    GeometrySet(self._model.base_geometry[name]), GeometrySet(self._model.floor_geometry)
                )
            )
            self._locked[name] = (decl, pose_now)

    def step(self, dt: float) -> None:
        from relotamp.interfaces.controller import DriveCommand

        if self.t >= self._next_lock:
            self._update_locks()
            self._next_lock = self.t + self.lock_period
        speed, steering = self.mux.output(self.t)
        self._car.apply(DriveCommand(speed, steering), dt)
        self.t += dt
        self._sim.AdvanceTo(self.t)

    def nudge(self, name: str, dx: float, dy: float, dtheta: float = 0.0) -> None:
        """Move a block by a vector (unlocked first), at rest."""
        from pydrake.math import RigidTransform, RollPitchYaw

        if name in self._locked:
            filters = self._model.scene_graph.collision_filter_manager(self._sg)
            filters.RemoveDeclaration(self._locked.pop(name)[0])
            self._joints[name].Unlock(self._pc)
        x, y, th = self.blocks[name].pose
        body = self._model.blocks[name]
        plant = self._model.plant
        z = float(plant.GetFreeBodyPose(self._pc, body).translation()[2])
        X = RigidTransform(RollPitchYaw(0.0, 0.0, th + dtheta), [x + dx, y + dy, z])
        plant.SetFreeBodyPose(self._pc, body, X)
        plant.SetFreeBodySpatialVelocity(body, _zero_velocity(), self._pc)


def _zero_velocity() -> Any:
    from pydrake.multibody.math import SpatialVelocity

    return SpatialVelocity(np.zeros(3), np.zeros(3))
