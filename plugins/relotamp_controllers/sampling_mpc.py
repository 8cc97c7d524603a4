"""A sampling model-predictive tracker in the MuSHR style.

Every command rolls out K steering sequences over H steps with the kinematic bicycle (the
same model as the simulator, `relotamp.geometry.bicycle.rollout`, batched over K) and keeps
the cheapest.  The candidates are a fixed lattice around the trajectory's feed-forward
steering: a constant offset over the whole horizon, or an offset held for the first half
and then released (a correction that ends back on the path).  The speed sequence is the
same for all rollouts: the profile's speed at the progress, ramped by the acceleration
limit.  Cost per rollout: squared distance to the reference point of each step (the path
at the progress plus the rollout's travel), squared heading error, and squared steering
change between steps and against the last command.
"""

from __future__ import annotations

import math

import numpy as np

from relotamp.geometry.bicycle import rollout
from relotamp.geometry.se2 import FloatArray, wrap_angle
from relotamp.interfaces.controller import CarLimits, CarState, Controller, Tracker
from relotamp.plan.timing import TimedTrajectory
from relotamp.plan.tracking import RunTracker, run_options


class SamplingMPCTracker(RunTracker):
    def __init__(self, trajectory, limits, *, mpc: SamplingMPC, **kw):
        super().__init__(trajectory, limits, **kw)
        self.mpc = mpc
        n = mpc.n_offsets
        offsets = np.linspace(-2.0 * limits.max_steering, 2.0 * limits.max_steering, n)
        h = mpc.horizon
        held = np.ones((n, h))
        released = np.zeros((n, h))
        released[:, : max(1, h // 2)] = 1.0
        self._offsets = np.concatenate([offsets[:, None] * held, offsets[:, None] * released])  # (K, H)

    def steer(self, state: CarState, pose: FloatArray, speed: float) -> float:
        mpc, lim, prog = self.mpc, self.limits, self.progress
        h, dt = mpc.horizon, mpc.step
        # one speed plan for every rollout: toward the profile at the predicted progress
        speeds = np.empty(h)
        s_ref = np.empty(h)
        v, s = self._last.speed, prog.s
        for j in range(h):
            want = prog.gear * max(self.creep_speed, float(prog.speed_at(s)))
            v_new = float(np.clip(want, v - lim.max_acceleration * dt, v + lim.max_acceleration * dt))
            s += abs(0.5 * (v + v_new)) * dt
            v = v_new
            speeds[j], s_ref[j] = v, s
        ref = prog.pose_at(s_ref)  # (H, 3)
        feed = prog.steering_at(s_ref)  # (H,)
        cmd = np.clip(feed[None, :] + self._offsets, -lim.max_steering, lim.max_steering)
        poses, _, steers = rollout(lim, pose, state.speed, state.steering, speeds[None, :], cmd, dt)
        pos_err = np.sum(np.square(poses[..., :2] - ref[None, :, :2]), axis=2)
        head_err = np.square(wrap_angle(poses[..., 2] - ref[None, :, 2]))
        change = np.square(np.diff(steers, axis=1)).sum(axis=1) + np.square(steers[:, 0] - self._last.steering)
        cost = mpc.w_position * pos_err.sum(axis=1) + mpc.w_heading * head_err.sum(axis=1) + mpc.w_steering * change
        return float(cmd[int(np.argmin(cost)), 0])


class SamplingMPC(Controller):
    """Sampling MPC: 2 x `n_offsets` steering rollouts of `horizon` steps of `step` s.

    Weights: `w_position` (1/m^2), `w_heading` (1/rad^2), `w_steering` (1/rad^2) on the
    sums over the horizon; `end_tolerance` and `stop_speed` as in `PurePursuit`."""

    def __init__(
        self,
        horizon: int = 12,
        step: float = 0.05,
        n_offsets: int = 21,
        w_position: float = 400.0,
        w_heading: float = 4.0,
        w_steering: float = 1.0,
        end_tolerance: float = 0.005,
        stop_speed: float = 0.01,
    ):
        if not (isinstance(horizon, int) and horizon >= 2):
            raise ValueError(f"horizon must be an integer >= 2, got {horizon!r}")
        if not (isinstance(n_offsets, int) and n_offsets >= 3):
            raise ValueError(f"n_offsets must be an integer >= 3, got {n_offsets!r}")
        for name, value in (("step", step), ("w_position", w_position), ("w_heading", w_heading)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value}")
        if not (math.isfinite(w_steering) and w_steering >= 0):
            raise ValueError(f"w_steering must be a finite non-negative number, got {w_steering}")
        self.horizon = horizon
        self.step = float(step)
        self.n_offsets = n_offsets | 1  # odd, so that the feed-forward itself is a candidate
        self.w_position = float(w_position)
        self.w_heading = float(w_heading)
        self.w_steering = float(w_steering)
        self.run_options = run_options(end_tolerance, stop_speed)

    def start(self, trajectory: TimedTrajectory, limits: CarLimits) -> Tracker:
        return SamplingMPCTracker(trajectory, limits, mpc=self, **self.run_options)
