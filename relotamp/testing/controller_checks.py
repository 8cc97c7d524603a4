"""Conformance checks of a `Controller` (the contract of `relotamp/interfaces/controller.py`).

Each check drives a kinematic bicycle (`relotamp.geometry.bicycle`, the simulator's model)
closed loop at `RATE` Hz with the controller's commands along a hand-made timed trajectory
with the default robot's limits: a straight line, an arc at the pushing radius, and a
reverse stretch between two cusps.  The checks fail when a command breaks `CarLimits`, the
car ends farther than `END_POSITION_TOL` / `END_HEADING_TOL` from the end pose, strays more
than `CROSS_TRACK_TOL` from the path, skips a cusp, never reports `finished`, or when
`start` modifies the trajectory.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from relotamp.geometry.bicycle import BicycleCar
from relotamp.geometry.se2 import wrap_angle
from relotamp.interfaces.controller import CarLimits, CarState, Controller, DriveCommand
from relotamp.plan.timing import TimedTrajectory, time_plan

RATE = 50.0  # Hz, the control rate of the closed loop
END_POSITION_TOL = 0.03  # m
END_HEADING_TOL = 0.05  # rad
CROSS_TRACK_TOL = 0.04  # m, largest distance from the path during the run
CUSP_TOL = 0.03  # m, how close the car must come to every cusp
LIMIT_EPS = 1e-9
#: seconds past the trajectory's duration by which the tracker must have finished
FINISH_GRACE = 15.0


@dataclass
class DriveLog:
    """What happened in one closed-loop run."""

    times: list[float] = field(default_factory=list)
    states: list[CarState] = field(default_factory=list)
    commands: list[DriveCommand] = field(default_factory=list)
    finished_at: float | None = None
    final: CarState | None = None

    def poses(self) -> np.ndarray:
        return np.array([(s.x, s.y, s.theta) for s in self.states]).reshape(-1, 3)


def drive(
    controller: Controller,
    trajectory: TimedTrajectory,
    limits: CarLimits,
    *,
    rate: float = RATE,
    start_pose: np.ndarray | None = None,
    extra_ticks: int = 10,
) -> DriveLog:
    """Run `controller` on `trajectory` closed loop with a kinematic bicycle; stops
    `extra_ticks` commands after the tracker reports finished, or at the time limit."""
    dt = 1.0 / rate
    pose = trajectory.pose[0] if start_pose is None else np.asarray(start_pose, dtype=float)
    car = BicycleCar(limits, pose.copy())
    tracker = controller.start(trajectory, limits)
    log = DriveLog()
    limit = trajectory.duration + FINISH_GRACE
    after, t, tick = None, 0.0, 0
    while t <= limit and (after is None or tick < after):
        state = car.state()
        cmd = tracker.command(t, state)
        assert isinstance(cmd, DriveCommand), f"command() returned {type(cmd).__name__}, not a DriveCommand"
        log.times.append(t)
        log.states.append(state)
        log.commands.append(cmd)
        if tracker.finished and after is None:
            log.finished_at = t
            after = tick + extra_ticks
        cte = tracker.cross_track_error
        assert isinstance(cte, float) and math.isfinite(cte) and cte >= 0, (
            f"cross_track_error must be a finite float >= 0, got {cte!r}"
        )
        car.step(cmd.speed, cmd.steering, dt)
        tick += 1
        t = tick * dt
    log.final = car.state()
    return log


def _plan(start, pieces: list[tuple[float, int, float]], kind: str = "transit"):
    """A one-action plan along constant-curvature `pieces` (curvature, gear, length)."""
    from relotamp.plan.model import Action, PathSegment, Piece, Plan, PlanMeta, compute_metrics
    from relotamp.task.model import Pose2

    pose = Pose2(x=float(start[0]), y=float(start[1]), theta=float(start[2]))
    seg = PathSegment(
        primitive="conformance",
        start=pose,
        pieces=[Piece(curvature=float(k), gear=g, length=float(n)) for k, g, n in pieces],
    )
    action = Action(
        kind=kind, object="A" if kind != "transit" else None, face=0 if kind != "transit" else None, segments=[seg]
    )
    meta = PlanMeta(task_hash="", method="conformance", seed=0, wall_time=0.0, cpu_time=0.0, relotamp_version="test")
    return Plan(robot_start=pose, actions=[action], metrics=compute_metrics([action]), meta=meta)


def _robot():
    from relotamp.task.model import Robot

    return Robot()


def straight_trajectory() -> TimedTrajectory:
    """1.2 m straight ahead, transit."""
    return time_plan(_plan((0.5, 0.5, 0.3), [(0.0, 1, 1.2)]), _robot())


def push_arc_trajectory() -> TimedTrajectory:
    """A push: 0.3 m straight, a left arc of 100 deg at the pushing radius, 0.3 m straight."""
    robot = _robot()
    k = 1.0 / robot.rho_push
    arc = math.radians(100) / k
    return time_plan(_plan((1.0, 0.5, 0.0), [(0.0, 1, 0.3), (k, 1, arc), (0.0, 1, 0.3)], kind="push"), robot)


def cusp_trajectory() -> TimedTrajectory:
    """Forward 0.5 m, reverse on a right arc (transit radius) and straight, forward left arc."""
    robot = _robot()
    k = 1.0 / robot.rho_transit
    pieces = [(0.0, 1, 0.5), (-k, -1, 0.6), (0.0, -1, 0.3), (k, 1, 0.5)]
    return time_plan(_plan((1.0, 1.0, math.pi / 2), pieces), robot)


def _fresh(factory: Callable[[], Any]) -> Controller:
    controller = factory()
    assert isinstance(controller, Controller), f"the factory must build a Controller, got {type(controller).__name__}"
    return controller


def _path_distance(traj: TimedTrajectory, xy: np.ndarray) -> np.ndarray:
    """Distance of each point (M, 2) to the trajectory's polyline."""
    p0, p1 = traj.pose[:-1, :2], traj.pose[1:, :2]
    seg = p1 - p0
    l2 = np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-18)
    rel = xy[:, None, :] - p0[None]
    u = np.clip(np.einsum("mij,ij->mi", rel, seg) / l2, 0.0, 1.0)
    d = np.linalg.norm(rel - u[..., None] * seg[None], axis=2)
    return d.min(axis=1)


def _assert_limits(log: DriveLog, limits: CarLimits, label: str) -> None:
    v = np.array([c.speed for c in log.commands], dtype=float)
    d = np.array([c.steering for c in log.commands], dtype=float)
    t = np.array(log.times)
    assert np.isfinite(v).all() and np.isfinite(d).all(), f"{label}: a command is not finite"
    i = int(np.argmax(np.abs(v)))
    assert abs(v[i]) <= limits.max_speed + LIMIT_EPS, (
        f"{label}: speed {v[i]:.4f} m/s at t={t[i]:.2f} s exceeds max_speed {limits.max_speed}"
    )
    i = int(np.argmax(np.abs(d)))
    assert abs(d[i]) <= limits.max_steering + LIMIT_EPS, (
        f"{label}: steering {d[i]:.4f} rad at t={t[i]:.2f} s exceeds max_steering {limits.max_steering}"
    )
    # the first command may move one control period away from the car's initial state
    dt = np.diff(np.concatenate([[t[0] - 1.0 / RATE], t]))
    v0, d0 = log.states[0].speed, log.states[0].steering
    acc = np.abs(np.diff(np.concatenate([[v0], v]))) - limits.max_acceleration * dt
    rate = np.abs(np.diff(np.concatenate([[d0], d]))) - limits.max_steering_rate * dt
    i = int(np.argmax(acc))
    assert acc[i] <= 1e-6, (
        f"{label}: speed command changes by {acc[i] + limits.max_acceleration * dt[i]:.4f} m/s in {dt[i]:.3f} s "
        f"at t={t[i]:.2f} s, beyond max_acceleration {limits.max_acceleration} m/s^2"
    )
    i = int(np.argmax(rate))
    assert rate[i] <= 1e-6, (
        f"{label}: steering command changes by {rate[i] + limits.max_steering_rate * dt[i]:.4f} rad in "
        f"{dt[i]:.3f} s at t={t[i]:.2f} s, beyond max_steering_rate {limits.max_steering_rate} rad/s"
    )


def _assert_tracked(log: DriveLog, traj: TimedTrajectory, label: str) -> None:
    xy = log.poses()[:, :2]
    cte = _path_distance(traj, xy)
    off = np.flatnonzero(cte > CROSS_TRACK_TOL)
    assert len(off) == 0, (
        f"{label}: the car strays from the path from t={log.times[off[0]]:.2f} s on, up to "
        f"{cte.max() * 100:.1f} cm (allowed {CROSS_TRACK_TOL * 100:.0f} cm)"
    )
    assert log.finished_at is not None, (
        f"{label}: the tracker never reported finished within {traj.duration + FINISH_GRACE:.1f} s "
        f"(trajectory duration {traj.duration:.1f} s)"
    )
    after = [c for c, t in zip(log.commands, log.times, strict=True) if t > log.finished_at]
    assert all(c.speed == 0.0 for c in after), f"{label}: commands after finished must stop the car (speed 0)"
    end, final = traj.pose[-1], log.final
    dist = math.hypot(final.x - end[0], final.y - end[1])
    head = abs(float(wrap_angle(final.theta - end[2])))
    assert dist <= END_POSITION_TOL and head <= END_HEADING_TOL, (
        f"{label}: the car ends {dist * 100:.1f} cm and {head:.3f} rad from the end pose "
        f"(allowed {END_POSITION_TOL * 100:.0f} cm, {END_HEADING_TOL} rad)"
    )


def _run_case(factory, traj: TimedTrajectory, label: str, start_pose=None) -> DriveLog:
    limits = _robot().car_limits()
    controller = _fresh(factory)
    before = {name: np.array(getattr(traj, name), copy=True) for name in _ARRAYS}
    log = drive(controller, traj, limits, start_pose=start_pose)
    for name, copy in before.items():
        assert np.array_equal(getattr(traj, name), copy), f"{label}: start() or the tracker modified trajectory.{name}"
    _assert_limits(log, limits, label)
    _assert_tracked(log, traj, label)
    return log


_ARRAYS = ("t", "s", "pose", "gear", "v", "steering", "curvature", "action", "pushing", "runs")


def check_straight(factory: Callable[[], Any], registry=None) -> None:
    """Straight ahead: limits, end pose, finished, trajectory untouched."""
    _run_case(factory, straight_trajectory(), "straight")


def check_push_arc(factory: Callable[[], Any], registry=None) -> None:
    """An arc at the pushing radius, at pushing speed."""
    _run_case(factory, push_arc_trajectory(), "push arc")


def check_reverse_cusp(factory: Callable[[], Any], registry=None) -> None:
    """Forward, reverse and forward again: the car must back up, reach both cusps and
    stay on the path."""
    traj = cusp_trajectory()
    log = _run_case(factory, traj, "reverse with cusps")
    speeds = np.array([s.speed for s in log.states])
    assert speeds.min() < -0.05, "reverse with cusps: the car never drove backwards"
    xy = log.poses()[:, :2]
    cusps = np.flatnonzero(traj.gear[1:] != traj.gear[:-1])
    for i in cusps:
        gap = float(np.hypot(*(xy - traj.pose[i, :2]).T).min())
        assert gap <= CUSP_TOL, (
            f"reverse with cusps: the car passes {gap * 100:.1f} cm from the cusp at s={traj.s[i]:.2f} m "
            f"(allowed {CUSP_TOL * 100:.0f} cm): it must finish each run before the next"
        )


def check_initial_offset(factory: Callable[[], Any], registry=None) -> None:
    """The car starts 2 cm to the side and 0.03 rad off the path's start and must converge."""
    traj = push_arc_trajectory()
    p = traj.pose[0]
    start = p + np.array([-0.02 * math.sin(p[2]), 0.02 * math.cos(p[2]), 0.03])
    _run_case(factory, traj, "initial offset", start_pose=start)


CONTROLLER_CHECKS = [
    ("straight", check_straight),
    ("push-arc", check_push_arc),
    ("reverse-cusp", check_reverse_cusp),
    ("initial-offset", check_initial_offset),
]
