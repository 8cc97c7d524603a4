"""The run loop: the controller tracks the timed plan, the plant simulates, we measure.

Every control period (default 50 Hz) the loop measures the car's pose in the plant, asks
the tracker for a command, drives the car body with the bicycle model (`car.py`) and
advances the plant by one period (several time steps).  Between periods it reads the
plant's contact results and the blocks' poses:

* progress: its own `PathProgress` on the trajectory tells which action the car is in and
  which object (if any) the plan pushes there;
* slip: while the plan pushes object X, X's pose in the car frame is compared with the one
  it had when the push began; beyond `slip_distance` or `slip_angle` it left the bumper;
* unforeseen contacts: any contact other than a block on the floor, or the car on the
  object it pushes (or approaches or leaves: the push's neighbouring actions);
* locking: blocks far from the current action's planned sweep (car and carried block,
  `lock_margin` beyond their reach) have their floating joints locked, which removes their
  contacts with the floor from the solver.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from relotamp.geometry.se2 import angle_distance, wrap_angle
from relotamp.interfaces.simulator import ContactRecord, SlipRecord
from relotamp.physics.car import KinematicCar
from relotamp.physics.plant import CAR, FLOOR, PhysicsParams, SimModel, build_model
from relotamp.plan.model import PUSH_KINDS

if TYPE_CHECKING:
    from relotamp.interfaces.controller import Controller
    from relotamp.plan.model import Plan
    from relotamp.plan.timing import TimedTrajectory
    from relotamp.task.model import Task


@dataclass(frozen=True)
class RunParams:
    """How the run is driven and judged (docs/simulation.md)."""

    control_period: float = 0.02
    position_tol: float = 0.03
    heading_tol: float = 0.1
    slip_distance: float = 0.02
    slip_angle: float = 0.1
    lock_far: bool = True
    lock_margin: float = 0.3
    settle_time: float = 0.5
    timeout_factor: float = 2.0  # give up at this multiple of the plan's duration (+ 10 s)
    min_contact_force: float = 1e-3  # N; weaker contacts are numerical grazes

    def __post_init__(self) -> None:
        for name in ("control_period", "slip_distance", "slip_angle", "timeout_factor"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v}")
        for name in ("position_tol", "heading_tol", "lock_margin", "settle_time", "min_contact_force"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {v}")


APPROACH = 0.05  # m of travel next to a push in which the car may touch its object


@dataclass
class _OpenContact:
    """A contact being tracked while it lasts (frozen into a `ContactRecord` at the end)."""

    a: str
    b: str
    start: float
    end: float
    action: int
    max_force: float

    def record(self) -> ContactRecord:
        return ContactRecord(self.a, self.b, self.start, self.end, self.action, self.max_force)


@dataclass(frozen=True)
class PushEnd:
    """Where a push left its object and the car, against the plan: the object's distance
    (m) and heading difference (rad, modulo symmetry) from the action's `object_after`, and
    the car's from the action's last path pose, when the car moved on (simulated s);
    `start_offset` tells an object that was off the bumper's centre from the start (an
    approach or an earlier disturbance) from one that slipped during the push."""

    action: int
    object: str
    time: float
    object_error: float
    object_heading_error: float
    car_error: float
    car_heading_error: float
    start_offset: float = math.nan  # the object's distance from its nominal place on the bumper when the push began


def _push_end(
    model: SimModel, pc: Any, car_pose: np.ndarray, traj: Any, actions: list, ai: int, t: float, start: dict[int, float]
) -> PushEnd:
    action = actions[ai]
    name = action.object
    period = model.symmetry_period[name]
    X = _block_pose(model, pc, name)
    rows = np.flatnonzero(traj.action == ai)
    end = traj.pose[rows[-1]] if len(rows) else car_pose
    after = action.object_after.as_tuple() if action.object_after is not None else X
    return PushEnd(
        action=ai,
        object=name,
        time=t,
        object_error=float(math.hypot(X[0] - after[0], X[1] - after[1])),
        object_heading_error=float(angle_distance(X[2], after[2], period)),
        car_error=float(math.hypot(car_pose[0] - end[0], car_pose[1] - end[1])),
        car_heading_error=float(abs(wrap_angle(car_pose[2] - end[2]))),
        start_offset=start.get(ai, math.nan),
    )


@dataclass
class RunResult:
    """Everything the loop measured; `report.py` turns it into a `SimulationReport`."""

    final_poses: dict[str, tuple[float, float, float]]
    position_errors: dict[str, float]
    heading_errors: dict[str, float]
    within_tolerance: dict[str, bool]
    max_slip: dict[str, tuple[float, float]]  # object -> (m, rad) largest drift while pushed
    slips: list[SlipRecord]
    contacts: list[ContactRecord]
    tipped: list[str]
    max_cross_track: float
    finished: bool
    sim_time: float
    wall_time: float
    cpu_time: float
    plan_duration: float
    n_steps: int
    car_final_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pushes: list[PushEnd] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second of the run loop."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    @property
    def cpu_real_time_factor(self) -> float:
        """Simulated seconds per CPU second of this process: the one-core figure, which
        other load on the machine does not change."""
        return self.sim_time / self.cpu_time if self.cpu_time > 0 else math.inf


def heading_error(task: Task, name: str, theta: float) -> float:
    """The heading error to the assigned goal as the verifier measures it: against the
    goal's explicit orientations, or modulo the shape's symmetry period."""
    goal = task.goal(task.resolved_assignment()[name])
    if goal.orientations:
        return float(np.min(angle_distance(theta, np.asarray(goal.orientations, dtype=float))))
    period = task.object(name).shape.polygon().symmetry_period
    return float(angle_distance(theta, goal.pose.theta, period))


def _planned_states(task: Task, plan: Plan, traj: TimedTrajectory) -> list[dict[str, np.ndarray]]:
    """Per action, the planned pose of every object when the action starts (the carried
    object moves rigidly with the bumper, as the verifier tracks it)."""
    from relotamp.geometry.footprint import RobotFootprint

    fp = RobotFootprint(rear=task.robot.rear, front=task.robot.front, width=task.robot.width)
    state = {o.name: np.array(o.pose.as_tuple(), dtype=float) for o in task.objects}
    out = []
    for ai, action in enumerate(plan.actions):
        out.append({k: v.copy() for k, v in state.items()})
        if action.kind in PUSH_KINDS and action.object in state and action.face is not None:
            rows = np.flatnonzero(traj.action == ai)
            if len(rows):
                poly = task.object(action.object).shape.polygon()
                state[action.object] = fp.carried_object_pose(traj.pose[rows[-1]], poly, action.face)
    return out


def active_sets(task: Task, plan: Plan, traj: TimedTrajectory, margin: float) -> list[set[str]]:
    """Per action, the objects that must stay free: those within `margin` of the reach of
    the car's planned path, or of the carried object's, in that action or a neighbour."""
    r = task.robot
    car_reach = math.hypot(max(r.front, r.rear), r.width / 2)
    radius = {o.name: o.shape.polygon().circumradius for o in task.objects}
    states = _planned_states(task, plan, traj)
    near: list[set[str]] = []
    for ai, action in enumerate(plan.actions):
        rows = np.flatnonzero(traj.action == ai)
        keep: set[str] = set()
        if action.kind in PUSH_KINDS and action.object:
            keep.add(action.object)
        if len(rows):
            P = traj.pose[rows, :2]
            centres = [(P, car_reach)]
            if action.kind in PUSH_KINDS and action.object in radius and action.face is not None:
                from relotamp.geometry.footprint import RobotFootprint

                fp = RobotFootprint(rear=r.rear, front=r.front, width=r.width)
                poly = task.object(action.object).shape.polygon()
                centres.append(
                    (fp.carried_object_pose(traj.pose[rows], poly, action.face)[:, :2], radius[action.object])
                )
            for name, pose in states[ai].items():
                for pts, reach in centres:
                    d = np.min(np.hypot(*(pts - pose[:2]).T))
                    if d <= reach + radius[name] + margin:
                        keep.add(name)
                        break
        near.append(keep)
    return [
        near[i] | (near[i - 1] if i else set()) | (near[i + 1] if i + 1 < len(near) else set())
        for i in range(len(near))
    ]


class _Contacts:
    """Reads the plant's contact results into per-pair events."""

    def __init__(self, model: SimModel, plant_context: Any, min_force: float):
        self.model = model
        self.context = plant_context
        self.port = model.plant.get_contact_results_output_port()
        self.min_force = min_force
        self.open: dict[tuple[str, str], _OpenContact] = {}
        self.events: list[_OpenContact] = []

    def pairs(self) -> dict[tuple[str, str], float]:
        """(owner, owner) -> normal force (N) of every current contact, owners sorted."""
        results = self.port.Eval(self.context)
        owner = self.model.owner
        out: dict[tuple[str, str], float] = {}
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            a, b = owner.get(surface.id_M(), "?"), owner.get(surface.id_N(), "?")
            f = float(np.linalg.norm(info.F_Ac_W().translational()))
            key = (a, b) if a <= b else (b, a)
            out[key] = out.get(key, 0.0) + f
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            a, b = owner.get(pair.id_A, "?"), owner.get(pair.id_B, "?")
            f = float(np.linalg.norm(info.contact_force()))
            key = (a, b) if a <= b else (b, a)
            out[key] = out.get(key, 0.0) + f
        return out

    def update(self, t: float, action: int, allowed: Callable[[str, str], bool]) -> None:
        seen = set()
        for (a, b), f in self.pairs().items():
            if f < self.min_force or allowed(a, b):
                continue
            seen.add((a, b))
            ev = self.open.get((a, b))
            if ev is None:
                ev = _OpenContact(a, b, t, t, action, f)
                self.open[(a, b)] = ev
                self.events.append(ev)
            ev.end = t
            ev.max_force = max(ev.max_force, f)
        for key in [k for k in self.open if k not in seen]:
            del self.open[key]


class _Progress:
    """Which action the car is in, from its measured pose (part A's `PathProgress`)."""

    def __init__(self, traj: TimedTrajectory):
        from relotamp.plan.tracking import PathProgress

        self.traj = traj
        self.progress = PathProgress(traj)

    def update(self, pose: np.ndarray, speed: float) -> int:
        """The row the car is at; moves on to the next run once the car rests at a run's end."""
        p = self.progress
        p.update(pose[:2])
        while not p.done and p.remaining(pose) <= 0.02 and abs(speed) < 0.011:
            if not p.next_run():
                break
            p.update(pose[:2])
        return int(p.index) if not p.done else len(self.traj) - 1


def simulate_plan(
    task: Task,
    plan: Plan,
    controller: Controller,
    physics: PhysicsParams | None = None,
    params: RunParams | None = None,
    *,
    meshcat: Any = None,
    progress: Callable[[float, float], None] | None = None,
) -> RunResult:
    """Run `plan` in the plant with `controller` tracking its timed trajectory; the plan is
    not modified.  `progress(t_sim, t_expected)` is called about once per simulated second."""
    run = _Run(task, plan, controller, physics or PhysicsParams(), params or RunParams(), meshcat)
    return run.run(progress)


class _Run:
    """One simulation: the plant, the car, the tracker and what is measured on the way."""

    def __init__(
        self, task: Task, plan: Plan, controller: Controller, physics: PhysicsParams, params: RunParams, meshcat: Any
    ):
        from pydrake.systems.analysis import Simulator

        from relotamp.geometry.footprint import RobotFootprint
        from relotamp.plan.timing import time_plan

        self.task, self.plan, self.physics, self.params = task, plan, physics, params
        self.traj = traj = time_plan(plan, task.robot)
        limits = task.robot.car_limits()
        self.model = model = build_model(task, physics, meshcat=meshcat)
        self.simulator = Simulator(model.diagram)
        root = self.simulator.get_mutable_context()
        self.pc = model.plant.GetMyMutableContextFromRoot(root)
        self.sg_context = model.scene_graph.GetMyMutableContextFromRoot(root)
        self.car = KinematicCar(model.car_joint, self.pc, limits)
        self.tracker = controller.start(traj, limits)
        self.where = _Progress(traj)
        self.contacts = _Contacts(model, self.pc, params.min_contact_force)
        self.names = [o.name for o in task.objects]
        self.joints = {n: _floating_joint(model, n) for n in self.names}
        self.actions = plan.actions
        self.pushed = [a.object if a.kind in PUSH_KINDS else None for a in self.actions]
        self.active = active_sets(task, plan, traj, params.lock_margin) if params.lock_far else None
        self.locked: dict[str, Any] = {}  # object -> the transient filter of its floor contact
        self.spans = []  # travel span of each action, for the approach and departure allowances
        for i in range(len(self.actions)):
            rows = np.flatnonzero(traj.action == i)
            self.spans.append((float(traj.s[rows[0]]), float(traj.s[rows[-1]])) if len(rows) else (math.nan, math.nan))
        r = task.robot
        self.footprint = RobotFootprint(rear=r.rear, front=r.front, width=r.width)
        self.polygons = {o.name: o.shape.polygon() for o in task.objects}
        # measurements
        self.t = 0.0
        self.cur_action = -1
        self.slip_ref: dict[str, np.ndarray] = {}
        self.start_offset: dict[int, float] = {}  # push action -> its object's offset on the bumper at the start (m)
        self.max_slip = {n: (0.0, 0.0) for n in self.names}
        self.slips: list[SlipRecord] = []
        self.max_ct = 0.0
        self.push_log: list[PushEnd] = []
        self.n_steps = 0
        self.finished = False

    # ------------------------------------------------------------------ locking
    def set_locks(self, ai: int) -> None:
        """Lock the joints of the blocks far from action `ai` and drop their floor contact
        (a locked block cannot move, so its contact with the floor only costs time)."""
        from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

        if self.active is None:
            return
        want = {n for n in self.names if n not in self.active[ai]} if 0 <= ai < len(self.active) else set()
        if want == set(self.locked):
            return
        filters = self.model.scene_graph.collision_filter_manager(self.sg_context)
        for n in set(self.locked) - want:
            filters.RemoveDeclaration(self.locked.pop(n))
            self.joints[n].Unlock(self.pc)
        for n in want - set(self.locked):
            self.joints[n].Lock(self.pc)
            self.locked[n] = filters.ApplyTransient(
                CollisionFilterDeclaration().ExcludeBetween(
                    GeometrySet(self.model.base_geometry[n]), GeometrySet(self.model.floor_geometry)
                )
            )

    # ------------------------------------------------------------------ contacts
    def allowed(self, a: str, b: str) -> bool:
        """Foreseen: a block on the floor; the car on the object it pushes, on the object of
        the next push in the last `APPROACH` m of the action before it, and on the object of
        the last push in the first `APPROACH` m after it."""
        if FLOOR in (a, b):
            return True
        ai = self.cur_action
        if CAR not in (a, b) or not 0 <= ai < len(self.actions):
            return False
        other = b if a == CAR else a
        if self.pushed[ai] == other:
            return True
        s_now = float(self.where.progress.s)
        lo, hi = self.spans[ai]
        if ai + 1 < len(self.actions) and self.pushed[ai + 1] == other and s_now >= hi - APPROACH:
            return True
        return ai >= 1 and self.pushed[ai - 1] == other and s_now <= lo + APPROACH

    # ------------------------------------------------------------------ slip
    def measure_slip(self, pushing: str, ai: int) -> None:
        """The pushed object's pose in the car frame, against the one it had when its push
        began (and, once, against its nominal place on the bumper)."""
        for n in list(self.slip_ref):
            if n != pushing:
                del self.slip_ref[n]
        if not pushing:
            return
        X_RO = _in_car_frame(self.car.pose(), _block_pose(self.model, self.pc, pushing))
        if pushing not in self.slip_ref and ai >= 0:
            nominal = self.footprint.object_offset_in_robot(self.polygons[pushing], self.actions[ai].face)
            self.start_offset[ai] = float(np.hypot(*(X_RO[:2] - nominal[:2])))
        ref = self.slip_ref.setdefault(pushing, X_RO)
        d = float(np.hypot(*(X_RO[:2] - ref[:2])))
        a = float(abs(wrap_angle(X_RO[2] - ref[2])))
        m = self.max_slip[pushing]
        self.max_slip[pushing] = (max(m[0], d), max(m[1], a))
        first = not any(s.object == pushing and s.action == ai for s in self.slips)
        if (d > self.params.slip_distance or a > self.params.slip_angle) and first:
            self.slips.append(SlipRecord(pushing, ai, self.t, d, a))

    def log_push_end(self) -> None:
        ai = self.cur_action
        if 0 <= ai < len(self.actions) and self.pushed[ai]:
            self.push_log.append(
                _push_end(self.model, self.pc, self.car.pose(), self.traj, self.actions, ai, self.t, self.start_offset)
            )

    # ------------------------------------------------------------------ the loop
    def control_step(self) -> bool:
        """One control period; False once the tracker has finished and the car rests."""
        state = self.car.state()
        row = self.where.update(np.array([state.x, state.y, state.theta]), state.speed)
        ai = int(self.traj.action[row]) if len(self.traj) else -1
        if ai != self.cur_action:
            self.log_push_end()
            self.cur_action = ai
            self.set_locks(ai)
        command = self.tracker.command(self.t, state)
        self.max_ct = max(self.max_ct, float(self.tracker.cross_track_error))
        self.measure_slip(str(self.traj.pushing[row]) if len(self.traj) else "", ai)
        if self.tracker.finished and abs(state.speed) < 1e-9:
            self.finished = True
            return False
        self.car.apply(command, self.params.control_period)
        self.advance(self.t + self.params.control_period)
        self.n_steps += 1
        return True

    def advance(self, t: float) -> None:
        self.t = t
        self.simulator.AdvanceTo(t)
        self.contacts.update(t, self.cur_action, self.allowed)

    def run(self, progress: Callable[[float, float], None] | None) -> RunResult:
        params, traj = self.params, self.traj
        self.simulator.Initialize()
        if self.model.visualizer is not None:
            self.model.visualizer.StartRecording(set_transforms_while_recording=False)
        t_limit = params.timeout_factor * traj.duration + 10.0
        last_report = -1.0
        wall0, cpu0 = time.perf_counter(), time.process_time()
        while self.t < t_limit and self.control_step():
            if progress is not None and self.t - last_report >= 1.0:
                last_report = self.t
                progress(self.t, traj.duration)
        self.log_push_end()
        # let the blocks come to rest with the car stopped, then measure
        self.set_locks(-1)
        t_end = self.t + params.settle_time
        while self.t < t_end - 1e-12:
            self.car.stop()
            self.advance(min(self.t + params.control_period, t_end))
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        if progress is not None:
            progress(self.t, traj.duration)
        if self.model.visualizer is not None:
            self.model.visualizer.StopRecording()
            self.model.visualizer.PublishRecording()
        return self.result(wall, cpu)

    def result(self, wall: float, cpu: float) -> RunResult:
        task, params = self.task, self.params
        final, pos_err, head_err, ok, tipped = {}, {}, {}, {}, []
        assignment = task.resolved_assignment()
        for n in self.names:
            X = self.model.plant.GetFreeBodyPose(self.pc, self.model.blocks[n])
            p = X.translation()
            rpy = X.rotation().ToRollPitchYaw()
            if abs(rpy.roll_angle()) > 0.3 or abs(rpy.pitch_angle()) > 0.3:
                tipped.append(n)
            theta = float(wrap_angle(rpy.yaw_angle()))
            final[n] = (float(p[0]), float(p[1]), theta)
            goal = task.goal(assignment[n]).pose
            pos_err[n] = float(math.hypot(p[0] - goal.x, p[1] - goal.y))
            head_err[n] = heading_error(task, n, theta)
            ok[n] = pos_err[n] <= params.position_tol and head_err[n] <= params.heading_tol and n not in tipped
        return RunResult(
            final_poses=final,
            position_errors=pos_err,
            heading_errors=head_err,
            within_tolerance=ok,
            max_slip=self.max_slip,
            slips=self.slips,
            contacts=[_with_clearance(e.record(), task, self.plan, self.traj) for e in self.contacts.events],
            tipped=tipped,
            max_cross_track=self.max_ct,
            finished=self.finished,
            sim_time=self.t,
            wall_time=wall,
            cpu_time=cpu,
            plan_duration=self.traj.duration,
            n_steps=self.n_steps,
            car_final_pose=tuple(float(v) for v in self.car.pose()),
            pushes=self.push_log,
            params={"time_step": self.physics.time_step, "contact_model": self.physics.contact_model},
        )


def planned_clearance(task: Task, plan: Plan, traj: TimedTrajectory, action: int, name: str) -> float:
    """The smallest distance (m) between the car's planned footprint in `action` and
    object `name` at its planned pose then (0 if they overlap), leaving out the travel in
    which touching it is foreseen (the first and last `APPROACH` m next to its pushes)."""
    from relotamp.geometry.collision import polygon_distance_paired
    from relotamp.geometry.footprint import RobotFootprint

    rows = np.flatnonzero(traj.action == action)
    if not len(rows) or name not in {o.name for o in task.objects}:
        return math.nan
    s = traj.s[rows]
    keep = np.ones(len(rows), dtype=bool)
    acts = plan.actions
    if action >= 1 and acts[action - 1].object == name and acts[action - 1].kind in PUSH_KINDS:
        keep &= s > s[0] + APPROACH
    if action + 1 < len(acts) and acts[action + 1].object == name and acts[action + 1].kind in PUSH_KINDS:
        keep &= s < s[-1] - APPROACH
    if not keep.any():
        return math.nan
    r = task.robot
    fp = RobotFootprint(rear=r.rear, front=r.front, width=r.width).polygon
    obj = task.object(name).shape.polygon().at(_planned_states(task, plan, traj)[action][name])
    A = np.stack([fp.at(X) for X in traj.pose[rows[keep]]])
    B = np.repeat(obj[None], len(A), axis=0)
    return float(np.min(polygon_distance_paired(A, B)))


def _with_clearance(record: ContactRecord, task: Task, plan: Plan, traj: TimedTrajectory) -> ContactRecord:
    if CAR not in record.parties or not 0 <= record.action < len(plan.actions):
        return record
    other = record.b if record.a == CAR else record.a
    return replace(record, planned_clearance=planned_clearance(task, plan, traj, record.action, other))


def _floating_joint(model: SimModel, name: str) -> Any:
    """The floating joint Drake gave the free block `name` at Finalize."""
    plant = model.plant
    body = model.blocks[name]
    for j in range(plant.num_joints()):
        joint = plant.get_joint(_joint_index(j))
        if joint.child_body().index() == body.index():
            return joint
    raise RuntimeError(f"block {name} has no floating joint")


def _joint_index(i: int) -> Any:
    from pydrake.multibody.tree import JointIndex

    return JointIndex(i)


def _block_pose(model: SimModel, pc: Any, name: str) -> np.ndarray:
    X = model.plant.GetFreeBodyPose(pc, model.blocks[name])
    p = X.translation()
    return np.array([float(p[0]), float(p[1]), float(X.rotation().ToRollPitchYaw().yaw_angle())])


def _in_car_frame(X_WR: np.ndarray, X_WO: np.ndarray) -> np.ndarray:
    c, s = math.cos(X_WR[2]), math.sin(X_WR[2])
    d = X_WO[:2] - X_WR[:2]
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], float(wrap_angle(X_WO[2] - X_WR[2]))])


__all__ = ["RunParams", "RunResult", "simulate_plan", "active_sets", "heading_error"]
