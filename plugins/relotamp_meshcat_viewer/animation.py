"""The plan as a timeline of robot and object poses, and its Meshcat animation.

`plan_timeline` is pure numpy: it samples the plan with `relotamp.plan.trajectory.sample_plan`
(the verifier's sampler), gives every sample a time (constant travel `speed`, with a short
`pause` between actions so that each action reads as one step), and resamples robot and
object poses at the animation's frame rate.  While an object is pushed its pose is the
carried pose at the bumper (`RobotFootprint.carried_object_pose`), so it moves rigidly with
the robot; otherwise it stays where the last push left it.

`add_animation` writes those poses into a `pydrake.geometry.MeshcatAnimation`: the robot
gets a keyframe every frame; an object and its label only where they move (and at the
frames bracketing a move), which Meshcat interpolates linearly in between.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from relotamp.geometry import RobotFootprint
from relotamp.geometry.se2 import wrap_angle
from relotamp.plan.model import PUSH_KINDS, Plan
from relotamp.plan.trajectory import sample_plan
from relotamp.task.model import Task

if TYPE_CHECKING:
    from relotamp.run_record import ExecutedRun


@dataclass(frozen=True)
class Timeline:
    """Poses at F frames, `fps` frames per second: robot (F, 3), objects (F, m, 3)."""

    fps: float
    times: np.ndarray  # (F,)
    robot: np.ndarray  # (F, 3)
    objects: np.ndarray  # (F, m, 3)
    names: tuple[str, ...]
    action: np.ndarray  # (F,) index of the action under way (-1 before the first)

    @property
    def duration(self) -> float:
        return float(self.times[-1]) if len(self.times) else 0.0

    @property
    def n_frames(self) -> int:
        return int(self.times.shape[0])


def plan_timeline(
    task: Task,
    plan: Plan,
    *,
    speed: float = 0.5,
    fps: float = 20.0,
    pause: float = 0.4,
    spacing: float = 0.01,
    timed: bool = False,
) -> Timeline:
    """Robot and object poses of `plan` at `fps` frames per second (see module doc).

    `timed` puts the samples on the timed plan's clock (`relotamp.plan.timing.time_plan`
    with the task's robot limits) instead of constant `speed` with pauses: the clock an
    executor or the simulator drives by, so an executed run can play beside the plan."""
    if not (speed > 0 and np.isfinite(speed)):
        raise ValueError(f"speed must be a positive number of m/s, got {speed}")
    if not (fps > 0 and np.isfinite(fps)):
        raise ValueError(f"fps must be positive, got {fps}")
    if not (pause >= 0 and np.isfinite(pause)):
        raise ValueError(f"pause must be a non-negative number of seconds, got {pause}")
    names = tuple(o.name for o in task.objects)
    polys = [o.shape.polygon() for o in task.objects]
    index = {n: i for i, n in enumerate(names)}
    footprint = RobotFootprint(rear=task.robot.rear, front=task.robot.front, width=task.robot.width)

    if timed:
        from relotamp.plan.timing import time_plan

        samples = time_plan(plan, task.robot, spacing)
        act, t = samples.action, samples.t
        duration = float(t[-1]) if len(t) else 0.0
    else:
        samples = sample_plan(plan, spacing, merge_joins=False)
        act = samples.action
        # time of each sample: travel / speed, plus a pause before every action
        t = samples.s / speed + pause * (np.maximum(act, 0) + 1) * (act >= 0)
        duration = float(t[-1]) + pause if len(t) else 0.0
    n_frames = int(np.ceil(duration * fps)) + 1
    times = np.arange(n_frames) / fps

    # robot: interpolate between the samples that bracket each frame time
    theta = np.unwrap(samples.pose[:, 2])
    hi = np.clip(np.searchsorted(t, times, side="right"), 1, max(len(t) - 1, 1))
    lo = hi - 1
    if len(t) > 1:
        dt = t[hi] - t[lo]
        w = np.where(dt > 0, (times - t[lo]) / np.where(dt > 0, dt, 1.0), 1.0)
        w = np.clip(w, 0.0, 1.0)
        xy = samples.pose[lo, :2] + w[:, None] * (samples.pose[hi, :2] - samples.pose[lo, :2])
        th = theta[lo] + w * (theta[hi] - theta[lo])
        before = times < t[0]
        xy[before] = samples.pose[0, :2]
        th[before] = theta[0]
        frame_action = np.where(times < t[0], -1, act[np.where(w > 0, hi, lo)])
    else:
        xy = np.repeat(samples.pose[:1, :2], n_frames, axis=0)
        th = np.repeat(theta[:1], n_frames)
        frame_action = np.full(n_frames, -1)
    robot = np.column_stack([xy, wrap_angle(th)])

    # action time windows
    n_act = len(plan.actions)
    t_start = np.full(n_act, np.inf)
    t_end = np.full(n_act, -np.inf)
    for a in range(n_act):
        rows = _action_rows(act, a)
        if rows.stop > rows.start:
            t_start[a], t_end[a] = t[rows.start], t[rows.stop - 1]

    objects = np.empty((n_frames, len(names), 3))
    objects[:] = np.array([o.pose.as_tuple() for o in task.objects])[None]
    for a, action in enumerate(plan.actions):
        if action.kind not in PUSH_KINDS or action.object not in index or action.face is None:
            continue
        j = index[action.object]
        if not np.isfinite(t_start[a]):
            continue
        during = (times >= t_start[a]) & (times <= t_end[a])
        if during.any():
            objects[during, j] = footprint.carried_object_pose(robot[during], polys[j], action.face)
        after = times > t_end[a]
        if action.object_after is not None:
            final = np.array(action.object_after.as_tuple())
        else:
            rows = _action_rows(act, a)
            final = footprint.carried_object_pose(samples.pose[rows.stop - 1], polys[j], action.face)
        objects[after, j] = final
        # before this push the object is wherever the previous push left it (already set)
    return Timeline(float(fps), times, robot, objects, names, frame_action)


def _action_rows(action: np.ndarray, a: int) -> slice:
    """The rows of action `a` (contiguous in a sampled or timed plan)."""
    rows = np.flatnonzero(action == a)
    return slice(int(rows[0]), int(rows[-1]) + 1) if len(rows) else slice(0, 0)


def run_timeline(run: ExecutedRun, names: tuple[str, ...], fps: float = 20.0) -> Timeline:
    """The executed run's car and observed objects at `fps`, time 0 at the motion's start
    (the timed plan's origin); before its first pose a track holds that pose, after its
    last the last.  `names` are the objects to include (those the record observed)."""
    duration = run.duration
    n_frames = int(np.ceil(duration * fps)) + 1
    times = np.arange(n_frames) / fps

    def resample(track: np.ndarray) -> np.ndarray:
        t = track[:, 0] - run.t0
        theta = np.unwrap(track[:, 3])
        out = np.column_stack(
            [np.interp(times, t, track[:, 1]), np.interp(times, t, track[:, 2]), np.interp(times, t, theta)]
        )
        out[:, 2] = wrap_angle(out[:, 2])
        return out

    objects = np.stack([resample(run.objects[n]) for n in names], axis=1) if names else np.empty((n_frames, 0, 3))
    return Timeline(float(fps), times, resample(run.car), objects, tuple(names), np.full(n_frames, -1))


def keyframes(poses: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Frame indices where a (F, 3) pose track needs a key for linear interpolation to
    reproduce it: the first and last frame and every frame next to a change."""
    F = len(poses)
    if F <= 2:
        return np.arange(F)
    d = np.abs(np.diff(poses, axis=0))
    d[:, 2] = np.abs(wrap_angle(np.diff(poses[:, 2])))
    moved = (d > tol).any(axis=1)  # between f and f+1
    need = np.zeros(F, dtype=bool)
    need[[0, -1]] = True
    need[:-1] |= moved
    need[1:] |= moved
    return np.flatnonzero(need)


def add_animation(
    meshcat,
    timeline: Timeline,
    robot_path: str,
    object_paths: dict[str, str],
    label_paths: dict[str, tuple[str, np.ndarray]] | None = None,
    *,
    z: dict[str, float] | None = None,
    autoplay: bool = False,
    loop: bool = False,
    also: tuple[tuple[Timeline, str, dict[str, str]], ...] = (),
) -> object:
    """Build and set the MeshcatAnimation of `timeline`; returns it.

    `object_paths` maps object names to their Meshcat paths; `label_paths` maps them to
    (label path, label offset (2,)) so labels follow their objects without rotating.
    `also` adds more (timeline, robot path, object paths) on the same clock (an executed
    run beside the plan); their fps must be the timeline's."""
    from pydrake.geometry import MeshcatAnimation

    anim = MeshcatAnimation(frames_per_second=timeline.fps)
    anim.set_autoplay(autoplay)
    anim.set_loop_mode(MeshcatAnimation.LoopMode.kLoopRepeat if loop else MeshcatAnimation.LoopMode.kLoopOnce)
    anim.set_clamp_when_finished(True)
    _add_tracks(anim, timeline, robot_path, object_paths, label_paths, z or {})
    for other, other_robot, other_objects in also:
        if other.fps != timeline.fps:
            raise ValueError("timelines of one animation need one frame rate")
        _add_tracks(anim, other, other_robot, other_objects, None, z or {})
    meshcat.SetAnimation(anim)
    return anim


def _add_tracks(
    anim,
    timeline: Timeline,
    robot_path: str,
    object_paths: dict[str, str],
    label_paths: dict[str, tuple[str, np.ndarray]] | None,
    z: dict[str, float],
) -> None:
    from pydrake.math import RigidTransform, RotationMatrix

    zr = z.get(robot_path, 0.0)
    for f, (x, y, th) in enumerate(timeline.robot):
        anim.SetTransform(f, robot_path, RigidTransform(RotationMatrix.MakeZRotation(th), [x, y, zr]))
    for j, name in enumerate(timeline.names):
        path = object_paths.get(name)
        if path is None:
            continue
        track = timeline.objects[:, j]
        zo = z.get(path, 0.0)
        frames = keyframes(track)
        for f in frames.tolist():
            x, y, th = track[f]
            anim.SetTransform(f, path, RigidTransform(RotationMatrix.MakeZRotation(th), [x, y, zo]))
        if label_paths and name in label_paths:
            lpath, offset = label_paths[name]
            zl = z.get(lpath, 0.0)
            for f in frames.tolist():
                x, y, _ = track[f]
                anim.SetTransform(f, lpath, RigidTransform([x + offset[0], y + offset[1], zl]))
