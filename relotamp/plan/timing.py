"""A plan in time: the sampled rear-axle path (`sample_plan`) with a speed profile, the
steering angle of every sample and the clock, for trackers, the simulator and the CSV.

Speed profile (`time_plan`)
* Each sample's cruise limit is the robot's `push_speed` on push-kind actions and its
  `transit_speed` otherwise.  Where a transit meets a push without stopping (the same pose
  twice, no gear change), the row takes the lower of the two limits: the robot reaches the
  object's face at pushing speed instead of stopping in front of it.
* The car stops (v = 0) at the plan's start and end, at every gear change (both rows of a
  cusp) and at the end of every push-kind action (where the object is released).
* |dv/dt| <= `max_acceleration`: a backward then a forward pass over arc length, each a
  closed-form `minimum.accumulate` of v_i^2 <= v_j^2 + 2 a |s_i - s_j|, give the largest
  such profile (trapezoidal, or triangular on short runs).
* Time integrates ds / v on each interval at constant acceleration:
  dt = 2 ds / (|v_i| + |v_i+1|); between two stops one interval apart, dt = 2 sqrt(ds / a).
  Duplicated rows (cusps, push/transit joins) share their time.

Steering: the pieces turn by `curvature` rad per metre of *signed* travel, and the kinematic
bicycle turns by v tan(delta) / L per second with v signed, so delta = atan(L kappa) in both
gears (no sign flip in reverse).  A row's curvature and steering are those of the motion
that leaves it (the last row keeps the last motion's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from relotamp.geometry.se2 import FloatArray, wrap_angle
from relotamp.plan.model import PUSH_KINDS, Plan
from relotamp.plan.trajectory import CSV_HEADER, PlanSamples, csv_text, sample_plan, scalar_rows

TIMED_CSV_HEADER = (*CSV_HEADER, "t", "v", "steering")
"""The timed CSV columns: the six of `CSV_HEADER` first, so old readers keep working."""

_DS_TOL = 1e-12  # travel below this (m) between rows is a duplicated row (cusp, join)


@dataclass(frozen=True)
class TrajectoryPoint:
    """The reference at one instant: pose (3,), signed speed, steering, travel `s`, and
    `index`, the row nearest in travel (the earlier one at a tie)."""

    pose: FloatArray
    v: float
    steering: float
    s: float
    index: int


@dataclass(frozen=True, eq=False)
class TimedTrajectory:
    """N samples of a timed plan as parallel numpy arrays (see the module doc).

    `runs` (R, 2) holds the first and last row of each motion run: the car is at rest at
    both ends of a run (cusps, push ends, plan start and end), so a tracker finishes one
    run before it starts the next.  Runs of zero length are left out.
    """

    t: FloatArray  # (N,) time since the start (s), non-decreasing
    s: FloatArray  # (N,) cumulative travel (m)
    pose: FloatArray  # (N, 3) rear-axle x, y (m), theta (rad, wrapped)
    gear: np.ndarray  # (N,) int8 +1 / -1
    v: FloatArray  # (N,) signed speed (m/s), negative in reverse
    steering: FloatArray  # (N,) steering angle (rad, left positive) of the motion leaving the row
    curvature: FloatArray  # (N,) 1/m per metre of signed travel, of the motion leaving the row
    action: np.ndarray  # (N,) intp, plan action index (-1 for a plan without actions)
    pushing: np.ndarray  # (N,) object dtype: pushed object's name or ''
    runs: np.ndarray  # (R, 2) intp, first and last row of each motion run
    wheelbase: float

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time from the first to the last row (s)."""
        return float(self.t[-1] - self.t[0])

    @property
    def length(self) -> float:
        """Total travel (m)."""
        return float(self.s[-1])

    def run_of(self, index: int) -> int:
        """The run that contains row `index` (the later one at a shared row); -1 if none."""
        if len(self.runs) == 0:
            return -1
        r = int(np.searchsorted(self.runs[:, 0], index, side="right")) - 1
        return r if r >= 0 and index <= self.runs[r, 1] else -1

    def index_at_s(self, s: float) -> int:
        """The row nearest in travel to `s` (clamped to the path)."""
        i = int(np.clip(np.searchsorted(self.s, s, side="left"), 0, len(self) - 1))
        if i > 0 and abs(self.s[i - 1] - s) <= abs(self.s[i] - s):
            i -= 1
        return i

    def point_at_index(self, index: int) -> TrajectoryPoint:
        """The reference at row `index`."""
        i = int(np.clip(index, 0, len(self) - 1))
        return TrajectoryPoint(self.pose[i].copy(), float(self.v[i]), float(self.steering[i]), float(self.s[i]), i)

    def sample_at(self, t: float) -> TrajectoryPoint:
        """The reference at time `t` (s since the start; clamped to [0, duration]).

        Inside an interval the car accelerates uniformly, so travel is quadratic in time;
        the pose is interpolated linearly in travel (heading along the shorter arc) and the
        steering is the interval's (that of its first row).
        """
        n = len(self)
        t = float(np.clip(t, self.t[0], self.t[-1]))
        if n == 1:
            return self.point_at_index(0)
        i = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, n - 2))
        # step over zero-duration rows (cusp duplicates) to the interval that holds t
        while i < n - 2 and self.t[i + 1] <= t and self.s[i + 1] - self.s[i] <= _DS_TOL:
            i += 1
        dt = float(self.t[i + 1] - self.t[i])
        ds = float(self.s[i + 1] - self.s[i])
        if dt <= 0 or ds <= _DS_TOL:
            frac = 1.0 if t >= self.t[i + 1] else 0.0
            v = float(self.v[i + 1] if frac else self.v[i])
        else:
            tau = t - float(self.t[i])
            v0, v1 = abs(float(self.v[i])), abs(float(self.v[i + 1]))
            acc = (v1 - v0) / dt
            travel = min(ds, max(0.0, v0 * tau + 0.5 * acc * tau * tau))
            frac = travel / ds
            speed = v0 + acc * tau
            if v0 == 0.0 and v1 == 0.0:  # one interval between two stops: accelerate, brake
                half = 0.5 * dt
                a = ds / (half * half)
                speed = a * tau if tau <= half else a * (dt - tau)
                travel = 0.5 * a * tau * tau if tau <= half else ds - 0.5 * a * (dt - tau) ** 2
                frac = travel / ds
            v = float(self.gear[i + 1]) * speed
        p0, p1 = self.pose[i], self.pose[i + 1]
        pose = p0 + frac * np.array([p1[0] - p0[0], p1[1] - p0[1], float(wrap_angle(p1[2] - p0[2]))])
        pose[2] = float(wrap_angle(pose[2]))
        s = float(self.s[i] + frac * ds)
        index = i + 1 if frac > 0.5 else i
        return TrajectoryPoint(pose, v, float(self.steering[i]), s, index)

    def rows(self):
        """(s, x, y, theta, gear, pushing, t, v, steering) tuples of Python scalars."""
        P = self.pose
        return scalar_rows(self.s, P[:, 0], P[:, 1], P[:, 2], self.gear, self.pushing, self.t, self.v, self.steering)

    def to_csv(self) -> str:
        """CSV text with header `TIMED_CSV_HEADER` (m, rad, s, m/s; 1e-9 resolution)."""
        return csv_text(TIMED_CSV_HEADER, self.rows())


def _check_limit(name: str, value: float) -> float:
    value = float(value)
    if not (value > 0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a positive finite number, got {value}")
    return value


def _row_curvature(plan: Plan, samples: PlanSamples) -> FloatArray:
    """Curvature of the motion leaving each row (the last row keeps the last motion's)."""
    n = len(samples)
    kappa_in = np.zeros(n)
    if samples.n_actions and n > 1:
        table = {
            (ai, si, pi): pc.curvature
            for ai, act in enumerate(plan.actions)
            for si, seg in enumerate(act.segments)
            for pi, pc in enumerate(seg.pieces)
        }
        keys = zip(samples.action.tolist(), samples.segment.tolist(), samples.piece.tolist(), strict=True)
        kappa_in = np.array([table.get(k, 0.0) for k in keys])
    moves = np.diff(samples.s) > _DS_TOL  # interval i -> i+1 moves: its curvature is row i+1's
    out = np.zeros(n)
    if not moves.any():
        return out
    idx = np.flatnonzero(moves)
    # each row takes the next moving interval at or after it; rows past the last take the last
    nxt = np.searchsorted(idx, np.arange(n), side="left")
    nxt = np.minimum(nxt, len(idx) - 1)
    out[:] = kappa_in[idx[nxt] + 1]
    return out


def _stop_rows(plan: Plan, samples: PlanSamples) -> np.ndarray:
    """Rows where the car must be at rest: start, end, both rows of every cusp, and the
    last row of every push-kind action."""
    n = len(samples)
    stop = np.zeros(n, dtype=bool)
    stop[0] = stop[-1] = True
    if n > 1:
        cusp = samples.gear[1:] != samples.gear[:-1]
        stop[:-1] |= cusp
        stop[1:] |= cusp
        for ai, action in enumerate(plan.actions):
            if action.kind in PUSH_KINDS:
                sl = samples.action_slice(ai)
                if sl.stop > sl.start:
                    stop[sl.stop - 1] = True
    return stop


def _runs(samples: PlanSamples, stop: np.ndarray) -> np.ndarray:
    """(first, last) rows of the motion runs between stops, zero-length ones left out."""
    stops = np.flatnonzero(stop)
    runs = []
    for a, b in zip(stops[:-1], stops[1:], strict=True):
        first = int(a)
        # a duplicated stop row (cusp, join) belongs to the run that starts after it
        while first < b and samples.s[first + 1] - samples.s[first] <= _DS_TOL and stop[first + 1]:
            first += 1
        if samples.s[b] - samples.s[first] > _DS_TOL:
            runs.append((first, int(b)))
    return np.array(runs, dtype=np.intp).reshape(-1, 2)


def speed_profile(s: FloatArray, cap: FloatArray, max_acceleration: float) -> FloatArray:
    """The largest speeds (>= 0) with v_i <= cap_i and |v_i^2 - v_j^2| <= 2 a |s_i - s_j|.

    Backward pass then forward pass, each exact in closed form:
    v_i^2 = min_j (cap_j^2 + 2 a |s_i - s_j|) over j on one side.
    """
    a2 = 2.0 * max_acceleration
    c = np.square(cap)
    back = -a2 * s + np.minimum.accumulate((c + a2 * s)[::-1])[::-1]
    fwd = a2 * s + np.minimum.accumulate(back - a2 * s)
    return np.sqrt(np.maximum(fwd, 0.0))


def time_plan(plan: Plan, robot, spacing: float = 0.01) -> TimedTrajectory:
    """The timed trajectory of `plan` for the task's `robot` (see the module doc).

    `robot` needs `wheelbase`, `push_speed`, `transit_speed` and `max_acceleration`
    (a `relotamp.task.model.Robot`).  A plan with no actions gives one sample at rest.
    """
    push_v = _check_limit("push_speed", robot.push_speed)
    transit_v = _check_limit("transit_speed", robot.transit_speed)
    acc = _check_limit("max_acceleration", robot.max_acceleration)
    wheelbase = _check_limit("wheelbase", robot.wheelbase)
    samples = sample_plan(plan, spacing)
    n = len(samples)
    s = samples.s.astype(float)

    is_push = np.array([a.kind in PUSH_KINDS for a in plan.actions] + [False], dtype=bool)
    row_cap = np.where(is_push[samples.action], push_v, transit_v)  # action -1 -> the False
    cap = row_cap.copy()
    if n > 1:  # a row takes the lower limit of the two intervals that meet at it
        cap[:-1] = np.minimum(cap[:-1], row_cap[1:])
    stop = _stop_rows(plan, samples)
    cap[stop] = 0.0
    speed = speed_profile(s, cap, acc)
    speed[stop] = 0.0  # exactly, not a rounding residue of the passes

    ds = np.diff(s)
    vsum = speed[:-1] + speed[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(vsum > 0, 2.0 * ds / np.where(vsum > 0, vsum, 1.0), 2.0 * np.sqrt(ds / acc))
    dt[ds <= _DS_TOL] = 0.0
    t = np.concatenate([[0.0], np.cumsum(dt)])

    curvature = _row_curvature(plan, samples)
    steering = np.arctan(wheelbase * curvature)
    gear = samples.gear.copy()
    v = gear.astype(float) * speed + 0.0  # the gear reaching a row; + 0.0: no -0.0 at stops
    return TimedTrajectory(
        t=t,
        s=s,
        pose=samples.pose.copy(),
        gear=gear,
        v=v,
        steering=steering,
        curvature=curvature,
        action=samples.action.copy(),
        pushing=samples.pushing.copy(),
        runs=_runs(samples, stop),
        wheelbase=wheelbase,
    )
