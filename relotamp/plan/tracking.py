"""Progress along a timed trajectory, run by run, and the tracker skeleton built on it.

Shared by every built-in controller (and free for plugins): a tracker follows one motion
run at a time (`TimedTrajectory.runs`: the car is at rest at both ends of a run), keeps its
progress monotone inside the run, stops at the run's end within a tolerance and only then
starts the next, so it never skips across a cusp.  The speed comes from the trajectory's
profile at the car's progress, not from the clock, so a lagging car is not hurried into
cutting corners.  Subclasses of `RunTracker` choose only the steering.
"""

from __future__ import annotations

import math
from abc import abstractmethod

import numpy as np

from relotamp.geometry.se2 import FloatArray, wrap_angle
from relotamp.interfaces.controller import CarLimits, CarState, Controller, DriveCommand, Tracker
from relotamp.plan.timing import TimedTrajectory

_DS_TOL = 1e-12


class PathProgress:
    """The car's progress along the runs of a trajectory.

    `s` is the travel of the car's projection on the current run's polyline; it never
    decreases within a run.  The projection searches `window` metres of path ahead of the
    last progress (and one sample behind), so a path that passes near itself is not jumped.
    """

    def __init__(self, trajectory: TimedTrajectory, window: float = 0.6):
        self.traj = trajectory
        self.window = float(window)
        self.run = 0
        self.done = len(trajectory.runs) == 0
        self.cross_track = 0.0
        self._enter_run()

    def _enter_run(self) -> None:
        if self.done:
            self.first = self.last = len(self.traj) - 1
        else:
            self.first, self.last = (int(i) for i in self.traj.runs[self.run])
        self.index = self.first
        self.s = float(self.traj.s[self.first])

    @property
    def gear(self) -> int:
        """The gear of the current run (+1 / -1)."""
        return int(self.traj.gear[min(self.first + 1, self.last)])

    @property
    def s_end(self) -> float:
        return float(self.traj.s[self.last])

    def next_run(self) -> bool:
        """Move on to the next run; False (and `done`) after the last one."""
        if self.run + 1 >= len(self.traj.runs):
            self.done = True
            return False
        self.run += 1
        self._enter_run()
        return True

    def update(self, xy: FloatArray) -> None:
        """Project the car's rear axle `xy` (2,) on the run's path near the progress."""
        tr = self.traj
        if self.last <= self.first:  # no motion (a plan without actions): stay put
            self.cross_track = float(np.hypot(*(tr.pose[self.last, :2] - xy)))
            return
        lo = max(self.first, self.index - 1)
        hi = int(np.searchsorted(tr.s, self.s + self.window, side="right"))
        hi = max(min(hi, self.last), lo + 1)
        p0 = tr.pose[lo:hi, :2]
        seg = tr.pose[lo + 1 : hi + 1, :2] - p0
        l2 = np.einsum("ij,ij->i", seg, seg)
        u = np.where(l2 > 0, np.einsum("ij,ij->i", xy - p0, seg) / np.where(l2 > 0, l2, 1.0), 0.0)
        u = np.clip(u, 0.0, 1.0)
        d = np.hypot(*(p0 + u[:, None] * seg - xy).T)
        j = int(np.argmin(d))
        self.cross_track = float(d[j])
        s_new = float(tr.s[lo + j] + u[j] * (tr.s[lo + j + 1] - tr.s[lo + j]))
        if s_new >= self.s:
            self.s = s_new
            self.index = lo + j
        self.index = max(self.index, lo)

    def remaining(self, pose: FloatArray) -> float:
        """Signed travel left to the run's end (negative once past it): along the path, and
        along the end heading near the end so that an overshoot counts."""
        left = self.s_end - self.s
        if left > 0.05:
            return left
        end = self.traj.pose[self.last]
        axis = np.array([math.cos(end[2]), math.sin(end[2])]) * self.gear
        return float(np.dot(end[:2] - pose[:2], axis))

    def pose_at(self, s: FloatArray) -> FloatArray:
        """Reference poses (..., 3) at travel `s` on the current run; past the run's end the
        path goes on straight along the end heading (in the run's gear)."""
        tr = self.traj
        s = np.asarray(s, dtype=float)
        ss = tr.s[self.first : self.last + 1]
        ps = tr.pose[self.first : self.last + 1]
        sc = np.clip(s, ss[0], ss[-1])
        i = np.clip(np.searchsorted(ss, sc, side="right") - 1, 0, max(len(ss) - 2, 0))
        j = np.minimum(i + 1, len(ss) - 1)
        ds = ss[j] - ss[i]
        f = np.where(ds > _DS_TOL, (sc - ss[i]) / np.where(ds > _DS_TOL, ds, 1.0), 0.0)
        out = np.empty(s.shape + (3,))
        out[..., :2] = ps[i, :2] + f[..., None] * (ps[j, :2] - ps[i, :2])
        out[..., 2] = ps[i, 2] + f * wrap_angle(ps[j, 2] - ps[i, 2])
        beyond = np.maximum(s - ss[-1], 0.0) * self.gear
        out[..., 0] += beyond * math.cos(ps[-1, 2])
        out[..., 1] += beyond * math.sin(ps[-1, 2])
        out[..., 2] = wrap_angle(out[..., 2])
        return out

    def _interp(self, values: FloatArray, s: FloatArray) -> FloatArray:
        ss = self.traj.s[self.first : self.last + 1]
        return np.interp(s, ss, values[self.first : self.last + 1])

    def speed_at(self, s: FloatArray) -> FloatArray:
        """The profile's speed (>= 0) at travel `s` (v^2 is linear in s at constant
        acceleration); zero past the run's end."""
        v2 = self._interp(np.square(self.traj.v), s)
        return np.where(np.asarray(s) >= self.s_end, 0.0, np.sqrt(np.maximum(v2, 0.0)))

    def steering_at(self, s: FloatArray) -> FloatArray:
        """The trajectory's (feed-forward) steering at travel `s`; zero past the run's end."""
        ss = self.traj.s[self.first : self.last + 1]
        st = self.traj.steering[self.first : self.last + 1]
        i = np.clip(np.searchsorted(ss, s, side="right") - 1, 0, len(ss) - 1)
        return np.where(np.asarray(s) >= self.s_end, 0.0, st[i])


def run_options(end_tolerance: float, stop_speed: float) -> dict[str, float]:
    """Checked `RunTracker` options of a controller's constructor."""
    for name, value in (("end_tolerance", end_tolerance), ("stop_speed", stop_speed)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive finite number, got {value}")
    return {"end_tolerance": float(end_tolerance), "stop_speed": float(stop_speed)}


class RunTracker(Tracker):
    """A tracker that follows the runs of a trajectory; subclasses choose the steering.

    Each command: project the car on the run; if it is within `end_tolerance` of the run's
    end (or past it), brake to a stop and, once the car is at rest, start the next run;
    otherwise drive at the profile's speed at the car's progress (at least `creep_speed`,
    so the car does not stall short of a stop).  Speed and steering are clamped to the
    limits and rate-limited against the previous command.
    """

    def __init__(
        self,
        trajectory: TimedTrajectory,
        limits: CarLimits,
        *,
        end_tolerance: float = 0.005,
        creep_speed: float = 0.02,
        stop_speed: float = 0.01,
    ):
        self.trajectory = trajectory
        self.limits = limits
        self.progress = PathProgress(trajectory)
        self.end_tolerance = float(end_tolerance)
        self.creep_speed = float(creep_speed)
        self.stop_speed = float(stop_speed)
        self._finished = False
        self._last_t: float | None = None
        self._period = 0.0  # the time between the last two commands (s)
        self._last = DriveCommand(0.0, 0.0)

    @property
    def finished(self) -> bool:
        return self._finished

    @property
    def cross_track_error(self) -> float:
        return self.progress.cross_track

    @abstractmethod
    def steer(self, state: CarState, pose: FloatArray, speed: float) -> float:
        """The steering (rad) wanted now on the current run, for a signed target `speed`."""

    def _target(self, pose: FloatArray, state: CarState) -> tuple[float, bool]:
        """(signed speed target, at the run's end) on the current run."""
        prog = self.progress
        prog.update(pose[:2])
        if prog.done or prog.remaining(pose) <= self.end_tolerance:
            return 0.0, True
        # The profile one control period ahead: a command holds for a period, so the
        # profile's speed at the car's own progress would start every braking one period
        # late and overshoot each stop by about v * period (5.9 mm at 0.295 m/s and 50 Hz).
        ahead = prog.s + abs(state.speed) * self._period
        speed = max(self.creep_speed, float(prog.speed_at(ahead)))
        return prog.gear * min(speed, self.limits.max_speed), False

    def command(self, t: float, state: CarState) -> DriveCommand:
        dt = 0.0 if self._last_t is None else max(0.0, float(t) - self._last_t)
        self._period = dt
        self._last_t = float(t)
        pose = np.array([state.x, state.y, state.theta], dtype=float)
        steering = self._last.steering
        if self._finished:
            speed = 0.0
        else:
            speed, at_end = self._target(pose, state)
            while at_end and abs(state.speed) <= self.stop_speed and self._last.speed == 0.0:
                if not self.progress.next_run():
                    self._finished = True
                    break
                speed, at_end = self._target(pose, state)
            if not self._finished and not at_end:
                steering = self.steer(state, pose, speed)
        return self._limited(speed, steering, dt)

    def _limited(self, speed: float, steering: float, dt: float) -> DriveCommand:
        lim = self.limits
        dv, dd = lim.max_acceleration * dt, lim.max_steering_rate * dt
        v = float(np.clip(speed, -lim.max_speed, lim.max_speed))
        v = float(np.clip(v, self._last.speed - dv, self._last.speed + dv))
        d = float(np.clip(steering, -lim.max_steering, lim.max_steering))
        d = float(np.clip(d, self._last.steering - dd, self._last.steering + dd))
        if abs(v) < 1e-12:
            v = 0.0
        self._last = DriveCommand(v, d)
        return self._last


DEFAULT_CONTROLLER = "pure-pursuit"


def create_controller(name: str = DEFAULT_CONTROLLER, registry=None, **options) -> Controller:
    """The registered controller `name` built with `options` (default registry: the
    installed plugins); UnknownComponentError lists what is installed."""
    from relotamp.plugin_manager import default_registry

    registry = default_registry() if registry is None else registry
    controller = registry.create("controller", name, **options)
    if not isinstance(controller, Controller):
        raise TypeError(f"controller '{name}' built a {type(controller).__name__}, not a Controller")
    return controller
