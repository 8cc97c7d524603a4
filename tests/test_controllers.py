"""The controller kind: the built-in trackers (pure pursuit, sampling MPC), the run/cusp
logic they share, the conformance kit `check_controller`, and proof that it fails
controllers that break the contract."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import DATA
from relotamp_controllers.pure_pursuit import PurePursuit, PurePursuitTracker, pursuit_steering

from relotamp.errors import UnknownComponentError
from relotamp.geometry.bicycle import BicycleCar
from relotamp.geometry.se2 import wrap_angle
from relotamp.geometry.segments import integrate_pieces
from relotamp.interfaces import KIND_INTERFACES, CarLimits, CarState, Controller, DriveCommand, Tracker
from relotamp.plan.timing import time_plan
from relotamp.plan.tracking import create_controller
from relotamp.planner.planner import plan_task
from relotamp.plugin_manager import default_registry
from relotamp.task.loader import load_task
from relotamp.testing import check_controller, check_registered, parametrize_controller_checks
from relotamp.testing.controller_checks import cusp_trajectory, drive, push_arc_trajectory

BUILTINS = ("pure-pursuit", "sampling-mpc")
LIMITS = CarLimits(wheelbase=0.29, max_steering=0.34, max_steering_rate=2.0, max_speed=0.38, max_acceleration=0.73)


@pytest.fixture(scope="module")
def real():
    task = load_task(DATA / "rooms" / "needs_prerelocation.yaml")
    result = plan_task(task, method="relopush-b", budget=30, seed=0)
    assert result.success, result.message
    return task, time_plan(result.plan, task.robot)


def test_registry_lists_both_controllers():
    registry = default_registry()
    assert set(BUILTINS) <= set(registry.names("controller"))
    assert KIND_INTERFACES["controller"] is Controller
    for name in BUILTINS:
        assert isinstance(registry.create("controller", name), Controller)
        assert registry.get("controller", name).distribution == "relotamp"
    result = run_cli("plugins", "--kind", "controller")
    assert result.exit_code == 0 and all(name in result.output for name in BUILTINS)
    assert isinstance(create_controller(), PurePursuit)
    with pytest.raises(UnknownComponentError, match="pure-pursuit"):
        create_controller("no-such-tracker")


@parametrize_controller_checks({name: default_registry().get("controller", name).create for name in BUILTINS})
def test_builtin_conformance(check):
    check()


def test_check_registered_runs_the_controller_checks():
    check_registered("controller", "pure-pursuit", lookahead_min=0.2)


@pytest.mark.parametrize("name", BUILTINS)
def test_tracks_a_real_plan_end_to_end(name, real):
    task, traj = real
    limits = task.robot.car_limits()
    log = drive(create_controller(name), traj, limits)
    assert log.finished_at is not None and log.finished_at < traj.duration * 1.3 + 5
    end, final = traj.pose[-1], log.final
    assert math.hypot(final.x - end[0], final.y - end[1]) < 0.02
    assert abs(float(wrap_angle(final.theta - end[2]))) < 0.05
    xy = log.poses()[:, :2]
    # every run's end (each cusp and push end) is reached, in order
    k = 0
    for _, last in traj.runs:
        gaps = np.hypot(*(xy[k:] - traj.pose[last, :2]).T)
        assert gaps.min() < 0.02, f"run end at s={traj.s[last]:.2f} m missed by {gaps.min():.3f} m"
        k += int(np.argmin(gaps))
    cmds = np.array([(c.speed, c.steering) for c in log.commands])
    assert np.abs(cmds[:, 0]).max() <= limits.max_speed and np.abs(cmds[:, 1]).max() <= limits.max_steering


def test_a_lagging_car_is_not_hurried_into_cutting_corners(real):
    """The car reaches only 60 % of the commanded speed; the speed comes from the
    progress, so the path is still followed (a clock-driven reference would run away)."""
    task, traj = real
    limits = task.robot.car_limits()
    tracker = PurePursuit().start(traj, limits)
    car = BicycleCar(limits, traj.pose[0].copy())
    worst, t = 0.0, 0.0
    while not tracker.finished and t < 3 * traj.duration:
        cmd = tracker.command(t, car.state())
        car.step(0.6 * cmd.speed, cmd.steering, 0.02)
        worst = max(worst, tracker.cross_track_error)
        t += 0.02
    assert tracker.finished and worst < 0.02
    assert math.hypot(*(car.pose[:2] - traj.pose[-1, :2])) < 0.02


@pytest.mark.parametrize("gear", [1, -1])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_pursuit_steering_puts_the_axle_on_the_circle_through_the_target(gear, side):
    """Driving with the pursuit steering (constant) passes through the target, forward
    and in reverse, left and right."""
    pose = np.array([1.0, 2.0, 0.4])
    ahead = gear * np.array([math.cos(0.4), math.sin(0.4)])
    left = np.array([-math.sin(0.4), math.cos(0.4)])
    target = pose[:2] + 0.3 * ahead + side * 0.05 * left
    delta = pursuit_steering(pose, target, gear, 0.29)
    # backing up with the wheels turned left moves the rear axle to the left, as forward
    assert np.sign(delta) == side
    car = BicycleCar(CarLimits(0.29, 1.0, 1e6, 1.0, 1e6), pose.copy(), gear * 0.1, delta)
    gap = math.inf
    for _ in range(400):
        car.step(gear * 0.1, delta, 0.01)
        gap = min(gap, float(np.hypot(*(car.pose[:2] - target))))
    assert gap < 1e-3


class _FlippedReverseTracker(PurePursuitTracker):
    """Broken on purpose: the forward formula in reverse (the classic sign error)."""

    def steer(self, state, pose, speed):
        delta = super().steer(state, pose, speed)
        return -delta if self.progress.gear < 0 else delta


class FlippedReverse(PurePursuit):
    def start(self, trajectory, limits):
        return _FlippedReverseTracker(
            trajectory, limits, lookahead_min=self.lookahead_min, lookahead_gain=self.lookahead_gain
        )


class _Wrapped(Tracker):
    def __init__(self, inner: Tracker, edit):
        self.inner, self.edit = inner, edit

    @property
    def finished(self) -> bool:
        return self.inner.finished

    @property
    def cross_track_error(self) -> float:
        return self.inner.cross_track_error

    def command(self, t: float, state: CarState) -> DriveCommand:
        return self.edit(self.inner.command(t, state))


class IgnoresLimits(Controller):
    """Broken on purpose: bang-bang steering, no servo rate limit."""

    def start(self, trajectory, limits):
        inner = PurePursuit().start(trajectory, limits)
        return _Wrapped(inner, lambda c: DriveCommand(c.speed, math.copysign(limits.max_steering, c.steering)))


class Speeding(Controller):
    """Broken on purpose: 30 % above the speed limit on the straights."""

    def start(self, trajectory, limits):
        return _Wrapped(PurePursuit().start(trajectory, limits), lambda c: DriveCommand(1.3 * c.speed, c.steering))


class SkipsCusps(PurePursuit):
    """Broken on purpose: treats the whole trajectory as one run, so it never stops and
    reverses at a cusp."""

    def start(self, trajectory, limits):
        one_run = dataclasses.replace(trajectory, runs=np.array([[0, len(trajectory) - 1]]))
        return super().start(one_run, limits)


@pytest.mark.parametrize(
    "broken, message",
    [
        (FlippedReverse, r"\[reverse-cusp\] reverse with cusps: the car strays from the path"),
        (IgnoresLimits, r"beyond max_steering_rate"),
        (Speeding, r"exceeds max_speed"),
        (SkipsCusps, r"\[reverse-cusp\] reverse with cusps"),
    ],
)
def test_the_kit_rejects_broken_controllers(broken, message):
    with pytest.raises(AssertionError, match=message):
        check_controller(broken)


def test_the_kit_rejects_a_tracker_that_edits_the_trajectory():
    class Editor(PurePursuit):
        def start(self, trajectory, limits):
            trajectory.pose[3, 0] += 0.01
            return super().start(trajectory, limits)

    with pytest.raises(AssertionError, match=r"modified trajectory.pose"):
        check_controller(Editor)


def test_the_kit_rejects_a_factory_that_builds_something_else():
    with pytest.raises(AssertionError, match="must build a Controller"):
        check_controller(lambda: object())


def test_tracker_finishes_each_run_before_the_next():
    """On the forward-reverse-forward trajectory the progress never leaves a run before
    the car has stopped at its end."""
    traj = cusp_trajectory()
    tracker = PurePursuit().start(traj, LIMITS)
    car = BicycleCar(LIMITS, traj.pose[0].copy())
    run, t = 0, 0.0
    while not tracker.finished and t < 60:
        cmd = tracker.command(t, car.state())
        if tracker.progress.run != run:
            end = traj.pose[traj.runs[run, 1]]
            assert abs(car.speed) <= 0.01 and math.hypot(*(car.pose[:2] - end[:2])) < 0.015
            run = tracker.progress.run
        car.step(cmd.speed, cmd.steering, 0.02)
        t += 0.02
    assert tracker.finished and run == len(traj.runs) - 1


@pytest.mark.parametrize(
    "name, options",
    [
        ("pure-pursuit", {"lookahead_min": 0.0}),
        ("pure-pursuit", {"lookahead_gain": math.nan}),
        ("sampling-mpc", {"horizon": 1}),
        ("sampling-mpc", {"step": -0.1}),
        ("sampling-mpc", {"w_steering": -1.0}),
        ("sampling-mpc", {"stop_speed": 0.0}),
        ("pure-pursuit", {"end_tolerance": math.inf}),
    ],
)
def test_bad_options_are_rejected(name, options):
    with pytest.raises(ValueError):
        create_controller(name, **options)


# ------------------------------------------------------------------ pure pursuit's feed-forward
def _errors(log, traj) -> tuple[float, float]:
    """(largest distance from the path, final heading error) of a closed-loop run."""
    from relotamp.testing.controller_checks import _path_distance

    cte = _path_distance(traj, log.poses()[:, :2]).max()
    return float(cte), abs(float(wrap_angle(log.final.theta - traj.pose[-1, 2])))


def _push_ending_on_an_arc():
    """A push of 0.3 m straight and 100 deg at the pushing radius, released on the arc."""
    from relotamp.task.model import Robot
    from relotamp.testing.controller_checks import _plan

    robot = Robot()
    k = 1.0 / robot.rho_push
    return time_plan(_plan((1.0, 0.5, 0.0), [(0.0, 1, 0.3), (k, 1, math.radians(100) / k)], kind="push"), robot)


@pytest.mark.parametrize(
    "make, plain_worse",
    [
        # plain pure pursuit straightens early out of an arc and ends a push released on it
        # about 0.02 rad behind (9 mm at the block)
        (_push_ending_on_an_arc, (0.001, 0.015)),
        # forward, a reverse arc, forward again
        (cusp_trajectory, (0.003, 0.02)),
    ],
)
def test_feed_forward_ends_on_the_path(make, plain_worse):
    """(largest distance from the path, final heading error): plain pure pursuit beyond
    `plain_worse`, the feed-forward within 1 mm and 0.001 rad."""
    traj = make()
    plain = _errors(drive(PurePursuit(feed_forward=False, align_steering=0.0), traj, LIMITS), traj)
    ff = _errors(drive(PurePursuit(), traj, LIMITS), traj)
    assert plain[0] > plain_worse[0] and plain[1] > plain_worse[1]
    assert ff[0] < 0.001 and ff[1] < 0.001


def test_feed_forward_recovers_from_an_offset_start():
    """The pure-pursuit correction still pulls a car that starts off the path onto it."""
    traj = push_arc_trajectory()
    p = traj.pose[0]
    start = p + np.array([-0.02 * math.sin(p[2]), 0.02 * math.cos(p[2]), 0.03])
    log = drive(PurePursuit(), traj, LIMITS, start_pose=start)
    tail = np.array([s for s, t in zip(log.states, log.times, strict=True) if t > 0.6 * traj.duration])
    from relotamp.testing.controller_checks import _path_distance

    assert _path_distance(traj, np.array([(s.x, s.y) for s in tail])).max() < 0.002


def test_wheels_are_turned_before_the_car_sets_off():
    """With `align_steering` the first moving command of every run already steers within
    the tolerance (plus one period's servo travel) of what the run wants."""
    traj = cusp_trajectory()
    log = drive(PurePursuit(align_steering=0.02), traj, LIMITS)
    moving = [c.speed != 0.0 for c in log.commands]
    starts = [i for i in range(1, len(moving)) if moving[i] and not moving[i - 1]]
    assert len(starts) == len(traj.runs)
    for i in starts:
        run = next(k for k, (a, b) in enumerate(traj.runs) if np.hypot(*(log.poses()[i, :2] - traj.pose[a, :2])) < 0.02)
        want = traj.steering[traj.runs[run, 0]]
        assert abs(log.commands[i].steering - want) <= 0.02 + LIMITS.max_steering_rate / 50 + 0.01
    # without it the car sets off with the old steering at the cusps
    log0 = drive(PurePursuit(align_steering=0.0), traj, LIMITS)
    assert log0.finished_at < log.finished_at


def _transit_into_push(k_transit: float, k_push: float):
    """0.4 m of transit on `k_transit` straight into a 0.5 m push on `k_push` (no stop)."""
    from relotamp.plan.model import Action, PathSegment, Piece, Plan, PlanMeta, compute_metrics
    from relotamp.task.model import Pose2, Robot

    start = Pose2(x=1.0, y=1.0, theta=0.3)
    transit = PathSegment(primitive="t", start=start, pieces=[Piece(curvature=k_transit, gear=1, length=0.4)])
    end = integrate_pieces(np.array(start.as_tuple()), np.array(k_transit), np.array(0.4))
    face = Pose2(x=float(end[0]), y=float(end[1]), theta=float(end[2]))
    push = PathSegment(primitive="p", start=face, pieces=[Piece(curvature=k_push, gear=1, length=0.5)])
    actions = [Action(kind="transit", segments=[transit]), Action(kind="push", object="A", face=0, segments=[push])]
    meta = PlanMeta(task_hash="", method="test", seed=0, wall_time=0.0, cpu_time=0.0, relotamp_version="test")
    plan = Plan(robot_start=start, actions=actions, metrics=compute_metrics(actions), meta=meta)
    return time_plan(plan, Robot()), end


def test_the_car_meets_the_face_on_the_planned_pose_when_the_push_turns_the_other_way():
    """A steering reversal at the object's face: the ramp is not begun in the transit, so
    the car reaches the face on the transit's own path and heading (a ramp centred on the
    face turned the car 0.01 rad early and put the block 8.6 mm sideways in Drake)."""
    traj, face = _transit_into_push(-1 / 1.09, 1 / 1.43)
    from relotamp.plan.tracking import PathProgress

    log = drive(PurePursuit(), traj, LIMITS)
    poses = log.poses()
    i = int(np.argmin(np.hypot(*(poses[:, :2] - face[:2]).T)))
    assert math.hypot(*(poses[i, :2] - face[:2])) < 0.004  # within one period's travel
    prog, worst = PathProgress(traj), 0.0
    for pose in poses[: i + 1]:  # the approach: heading against the path at the car's progress
        prog.update(pose[:2])
        if traj.action[prog.index] == 0:
            worst = max(worst, abs(float(wrap_angle(pose[2] - prog.pose_at(np.array(prog.s))[2]))))
    assert worst < 0.001  # 0.020 with the ramp centred on the face


class _Fickle(PurePursuitTracker):
    """Broken on purpose: wants full lock left and right by turns, so the wheels are never
    aligned with what it wants."""

    def steer(self, state, pose, speed):
        super().steer(state, pose, speed)
        self._wanted = 0.26 if round(self._last_t / 0.02) % 2 else -0.26
        return self._wanted


def test_turning_the_wheels_at_rest_never_stalls_the_car():
    """However the wanted steering moves, the car is held at rest for at most the servo's
    lock-to-lock time before it sets off (a preview that flipped with the servo's angle
    once held a car turning to and fro for ever)."""
    traj = cusp_trajectory()
    tracker = _Fickle(traj, LIMITS, lookahead_min=0.15, lookahead_gain=0.5, feed_forward=True, align_steering=0.02)
    car = BicycleCar(LIMITS, traj.pose[0].copy())
    t = 0.0
    while car.speed == 0.0 and t < 5.0:
        cmd = tracker.command(t, car.state())
        car.step(cmd.speed, cmd.steering, 0.02)
        t += 0.02
    assert car.speed != 0.0 and t <= 2 * LIMITS.max_steering / LIMITS.max_steering_rate + 0.1
