"""Pure pursuit on the rear axle with curvature feed-forward, forward and in reverse.

Plain pure pursuit steers onto the circle through a look-ahead point, so it turns early
into every arc and straightens early out of it: on the pushing radius it tracks 7-10 mm
off the path and ends each arc about 0.02 rad behind in heading (docs/benchmarks.md).
With `feed_forward` (the default) the steering is the reference's own curvature plus a
pure-pursuit *correction*: the pursuit curvature from the car to the look-ahead point
minus the pursuit curvature from the reference pose at the car's progress to the same
point.  On the path the correction is zero whatever the path's shape, so the car follows
the reference's curvature; off it, the correction is pure pursuit's linear feedback
(-2 e / l^2 - 2 psi / l for lateral error e and heading error psi), which is damped.

The feed-forward anticipates the actuators: the command holds for a control period, so it
takes the reference half a period ahead, and the servo turns at a limited rate, so a
coming step in the reference's steering is started early enough that the ramp is centred
on it -- except across the start of an action: a transit ends at the face of the object
the push then carries, and a car that begins the push's steering before it meets the face
with a heading error that leaves the block off the bumper's centre (measured in Drake: a
steering reversal at the face, 0.46 rad, put the block 8.6 mm sideways with the centred
ramp, 27.6 mm with the ramp finished before the face, 0.1 mm with the ramp begun there).

At rest before a run the car first turns its wheels to the run's steering, then drives
(`align_steering`), so a cusp does not begin with a curvature error.
"""

from __future__ import annotations

import math

import numpy as np

from relotamp.geometry.se2 import FloatArray
from relotamp.interfaces.controller import CarLimits, CarState, Controller, DriveCommand, Tracker
from relotamp.plan.timing import TimedTrajectory
from relotamp.plan.tracking import RunTracker, run_options


def pursuit_curvature(pose: FloatArray, target: FloatArray, gear: int) -> float:
    """Curvature (1/m of signed travel) of the circle that takes the rear axle at `pose`,
    driving in `gear`, through `target` (x, y).

    Forward: 2 sin(alpha) / l with alpha from the heading to the target.  In reverse the
    car pursues a point behind it: alpha is measured from the backward axis (heading + pi)
    and the curvature per signed travel is -2 sin(alpha) / l.
    """
    dx, dy = float(target[0] - pose[0]), float(target[1] - pose[1])
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        return 0.0
    axis = pose[2] if gear > 0 else pose[2] + math.pi
    return gear * 2.0 * math.sin(math.atan2(dy, dx) - axis) / dist


def pursuit_steering(pose: FloatArray, target: FloatArray, gear: int, wheelbase: float) -> float:
    """The steering that puts the rear axle on the circle through `target` (x, y):
    delta = atan(L kappa) of `pursuit_curvature` (so -atan(2 L sin(alpha) / l) in reverse,
    because backing up with steering delta turns the backward axis by -tan(delta) / L per
    metre)."""
    return math.atan(wheelbase * pursuit_curvature(pose, target, gear))


class PurePursuitTracker(RunTracker):
    """One run of `PurePursuit` (see the module doc)."""

    def __init__(
        self,
        trajectory: TimedTrajectory,
        limits: CarLimits,
        *,
        lookahead_min: float,
        lookahead_gain: float,
        feed_forward: bool = False,
        align_steering: float = 0.0,
        **kw,
    ):
        super().__init__(trajectory, limits, **kw)
        self.lookahead_min = lookahead_min
        self.lookahead_gain = lookahead_gain
        self.feed_forward = feed_forward
        self.align_steering = align_steering
        self._wanted: float | None = None  # the steering steer() last wanted, before the limits
        self._held = 0.0  # seconds the car has been held at rest to turn its wheels

    def steer(self, state: CarState, pose: FloatArray, speed: float) -> float:
        prog, wheelbase = self.progress, self.limits.wheelbase
        lookahead = max(self.lookahead_min, self.lookahead_gain * abs(speed))
        target = prog.pose_at(np.array(prog.s + lookahead))
        kappa = pursuit_curvature(pose, target, prog.gear)
        if self.feed_forward:
            ref = prog.pose_at(np.array(prog.s))
            correction = kappa - pursuit_curvature(ref, target, prog.gear)
            kappa = math.tan(self._feed_forward_steering(state, speed)) / wheelbase + correction
        self._wanted = math.atan(wheelbase * kappa)
        return self._wanted

    def _feed_forward_steering(self, state: CarState, speed: float) -> float:
        """The reference's steering for the coming period, started early where a step in it
        is near: a step of size D at t seconds ahead is taken once D / (2 rate) >= t."""
        prog, lim = self.progress, self.limits
        v = 0.5 * (abs(state.speed) + abs(speed))
        s_mid = prog.s + 0.5 * v * self._period
        now = float(prog.steering_at(np.array(s_mid)))
        if v < 1e-6:
            return now
        horizon = v * lim.max_steering / lim.max_steering_rate  # the longest ramp's half
        traj = prog.traj
        lo = int(np.searchsorted(traj.s, s_mid, side="right"))
        # the run's last row carries the steering of the motion after the stop: left out
        hi = min(int(np.searchsorted(traj.s, s_mid + horizon, side="right")), prog.last)
        if hi <= lo:
            return now
        # nor across the start of another action: the car must meet an object's face on the
        # planned pose, not turned by a ramp begun early (that puts the block off the bumper)
        # (a row's steering is that of the motion leaving it: row j belongs with row j + 1)
        other = np.flatnonzero(traj.action[lo + 1 : hi + 1] != traj.action[lo])
        if len(other):
            hi = lo + int(other[0])
            if hi <= lo:
                return now
        ahead = traj.steering[lo:hi]
        t_ahead = (traj.s[lo:hi] - s_mid) / v
        # the step's size in the reference, not from the servo's angle: a test against the
        # servo flips as the servo moves, and at rest it held the car turning to and fro
        due = np.abs(ahead - now) >= 2.0 * lim.max_steering_rate * t_ahead
        due &= np.abs(ahead - now) > 1e-9
        return float(ahead[int(np.argmax(due))]) if due.any() else now

    def command(self, t: float, state: CarState) -> DriveCommand:
        resting = self._last.speed == 0.0 and abs(state.speed) <= self.stop_speed
        self._wanted = None
        cmd = super().command(t, state)
        if not resting:
            self._held = 0.0
        elif cmd.speed != 0.0 and self._wanted is not None and self.align_steering > 0:
            want = float(np.clip(self._wanted, -self.limits.max_steering, self.limits.max_steering))
            # turn the wheels first, for at most the servo's lock-to-lock time (never a stall)
            lock_to_lock = 2.0 * self.limits.max_steering / self.limits.max_steering_rate
            if abs(want - cmd.steering) > self.align_steering and self._held < lock_to_lock:
                self._held += self._period
                self._last = DriveCommand(0.0, cmd.steering)
        return self._last


class PurePursuit(Controller):
    """Pure pursuit with a speed-scaled look-ahead `max(lookahead_min, lookahead_gain * |v|)`
    (m, s) on the current motion run; past a run's end it pursues the end heading's line.

    `feed_forward`: steer with the reference's curvature and use pure pursuit only as the
    correction (module doc); False is plain pure pursuit.  `align_steering` (rad): at rest
    before a run, turn the wheels to within this of the wanted steering before driving
    (0: drive at once).  `end_tolerance` (m): how close to a run's end the car stops;
    `stop_speed` (m/s): the measured speed below which the car counts as at rest there
    (see `RunTracker`)."""

    def __init__(
        self,
        lookahead_min: float = 0.15,
        lookahead_gain: float = 0.5,
        feed_forward: bool = True,
        align_steering: float = 0.02,
        end_tolerance: float = 0.005,
        stop_speed: float = 0.01,
    ):
        for name, value in (
            ("lookahead_min", lookahead_min),
            ("lookahead_gain", lookahead_gain),
            ("align_steering", align_steering),
        ):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite non-negative number, got {value}")
        if not lookahead_min > 0:
            raise ValueError(f"lookahead_min must be positive, got {lookahead_min}")
        self.lookahead_min = float(lookahead_min)
        self.lookahead_gain = float(lookahead_gain)
        self.feed_forward = bool(feed_forward)
        self.align_steering = float(align_steering)
        self.run_options = run_options(end_tolerance, stop_speed)

    def start(self, trajectory: TimedTrajectory, limits: CarLimits) -> Tracker:
        return PurePursuitTracker(
            trajectory,
            limits,
            lookahead_min=self.lookahead_min,
            lookahead_gain=self.lookahead_gain,
            feed_forward=self.feed_forward,
            align_steering=self.align_steering,
            **self.run_options,
        )
