"""Sampling a plan into the robot's rear-axle trajectory, shared by verifier, viewer,
simulator and the CSV export.

`sample_plan` re-integrates every segment from its own parameters (start pose and
constant-curvature pieces, `relotamp.geometry.segments`), so it never trusts a planner's
cached poses.  Samples lie at most `spacing` metres of travel apart, and every piece's first
and last pose is a sample, so joins, cusps and the final pose are never skipped.

Row conventions
* `s` is the cumulative travelled length from the plan's start (a jump between segments,
  which the verifier reports, adds nothing to it).
* `gear` of a sample is the gear of the motion that reaches it; a segment's first sample
  takes the gear of its first moving piece.  At a cusp (gear change) the pose appears twice,
  once per gear, with the same `s`.
* `pushing` is the pushed object's name on samples of push-kind actions, '' otherwise.
* `theta` is wrapped to (-pi, pi].

With `merge_joins=True` (the default, for export and display) a segment's first sample is
dropped when it repeats the previous row exactly (same pose, gear and `pushing`), so a
continuous join appears once.  The verifier uses `merge_joins=False` so that every action
and segment keeps both of its end samples.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

import numpy as np

from relotamp import limits
from relotamp.geometry.se2 import FloatArray, wrap_angle
from relotamp.geometry.segments import integrate_pieces
from relotamp.plan.model import PUSH_KINDS, Plan

CSV_HEADER = ("s", "x", "y", "theta", "gear", "pushing")

MAX_SAMPLES = 20_000_000
"""Refuse to sample more rows than this (a corrupt plan with a huge length)."""

_JOIN_TOL = 1e-9  # poses closer than this (m, rad) at a join count as the same row


@dataclass(frozen=True, eq=False)
class PlanSamples:
    """The sampled trajectory: N rows, as parallel numpy arrays.

    `action`, `segment` and `piece` index the plan (`piece` is -1 on a segment's start
    sample and on the duplicate row of a cusp it is the piece after the cusp).  Rows are
    ordered by action, so `action_slice(i)` is a contiguous slice.
    """

    s: FloatArray  # (N,) cumulative travel from the plan start (m)
    pose: FloatArray  # (N, 3) rear-axle x, y (m), theta (rad, wrapped)
    gear: np.ndarray  # (N,) int8, +1 / -1
    action: np.ndarray  # (N,) intp
    segment: np.ndarray  # (N,) intp, index within the action
    piece: np.ndarray  # (N,) intp, index within the segment (-1: segment start)
    s_action: FloatArray  # (N,) travel since the start of the action (m)
    pushing: np.ndarray  # (N,) str (object dtype): pushed object's name or ''
    spacing: float
    n_actions: int

    def __len__(self) -> int:
        return int(self.s.shape[0])

    @property
    def x(self) -> FloatArray:
        return self.pose[:, 0]

    @property
    def y(self) -> FloatArray:
        return self.pose[:, 1]

    @property
    def theta(self) -> FloatArray:
        return self.pose[:, 2]

    @property
    def length(self) -> float:
        """Total travelled length (m)."""
        return float(self.s[-1]) if len(self) else 0.0

    def action_slice(self, index: int) -> slice:
        """The rows of action `index` (empty for an action without segments)."""
        lo, hi = np.searchsorted(self.action, [index, index + 1], side="left")
        return slice(int(lo), int(hi))

    def rows(self):
        """(s, x, y, theta, gear, pushing) tuples of Python scalars."""
        return scalar_rows(self.s, self.pose[:, 0], self.pose[:, 1], self.pose[:, 2], self.gear, self.pushing)

    def to_csv(self) -> str:
        """CSV text with header `s,x,y,theta,gear,pushing` (m, rad; 1e-9 resolution)."""
        return csv_text(CSV_HEADER, self.rows())


def scalar_rows(*columns: np.ndarray):
    """Row tuples of Python scalars (float, int, str) from parallel columns."""
    return zip(*(np.asarray(c).tolist() for c in columns), strict=True)


def csv_text(header: tuple[str, ...], rows) -> str:
    """The trajectory CSV format: `header`, then each row with floats at 1e-9 (m, rad, s,
    m/s) and other values (gear, the pushed object's name) as they are."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([f"{v:.9f}" if isinstance(v, float) else v for v in row])
    return buf.getvalue()


class PlanTooLarge(ValueError):
    """A plan that would need more samples than `max_plan_samples` (an input limit)."""


def _check_spacing(spacing: float) -> float:
    spacing = float(spacing)
    if not (spacing > 0 and math.isfinite(spacing)):
        raise ValueError(f"spacing must be a positive number of metres, got {spacing}")
    return spacing


def check_plan_numbers(plan: Plan) -> list[tuple[int, int, int, str]]:
    """(action, segment, piece, what) for every non-finite curvature or length.

    Pose fields are finite by the model; piece numbers are not range-checked there, and a
    plan built in memory may hold inf/NaN that no path can be sampled from.
    """
    bad = []
    for ai, action in enumerate(plan.actions):
        for si, seg in enumerate(action.segments):
            for pi, piece in enumerate(seg.pieces):
                if not math.isfinite(piece.curvature):
                    bad.append((ai, si, pi, f"curvature {piece.curvature}"))
                if not (math.isfinite(piece.length) and piece.length >= 0):
                    bad.append((ai, si, pi, f"length {piece.length}"))
    return bad


def sample_plan(plan: Plan, spacing: float = 0.01, *, merge_joins: bool = True) -> PlanSamples:
    """Sample every segment of `plan` at most `spacing` m of travel apart (see module doc).

    Raises ValueError for a non-positive spacing, non-finite piece numbers, or a plan that
    would need more than `MAX_SAMPLES` rows.
    """
    spacing = _check_spacing(spacing)
    bad = check_plan_numbers(plan)
    if bad:
        a, s, p, what = bad[0]
        raise ValueError(f"action {a}, segment {s}, piece {p}: {what} is not a finite number")
    max_samples = min(MAX_SAMPLES, limits.current().max_plan_samples)
    # in floats first: a finite length such as 1e308 m over 0.01 m is inf steps (no int)
    ratios = [pc.length / spacing for act in plan.actions for seg in act.segments for pc in seg.pieces]
    needed_f = sum(ratios) + 3 * len(ratios)
    if not needed_f <= max_samples:
        needed = f"{needed_f:.3g}" if math.isfinite(needed_f) else "more than 1e308"
        raise PlanTooLarge(
            f"the plan would need {needed} samples at {spacing:g} m spacing; the limit is {max_samples} "
            f"(max_plan_samples; raise it with {limits.ENV_LIMITS}=max_plan_samples=N); is a piece length corrupt?"
        )
    steps = [math.ceil(r - 1e-12) if r > 0 else 0 for r in ratios]
    needed = sum(steps) + 2 * len(steps)
    if needed > max_samples:
        raise PlanTooLarge(
            f"the plan would need {needed} samples at {spacing:g} m spacing; the limit is {max_samples} "
            f"(max_plan_samples; raise it with {limits.ENV_LIMITS}=max_plan_samples=N); is a piece length corrupt?"
        )

    poses: list[np.ndarray] = []
    s_list: list[np.ndarray] = []
    sa_list: list[np.ndarray] = []
    gear_list: list[np.ndarray] = []
    piece_list: list[np.ndarray] = []
    meta: list[tuple[int, int, int, str]] = []  # (action, segment, n_rows, pushing) per block

    s_total = 0.0
    for ai, action in enumerate(plan.actions):
        name = (action.object or "") if action.kind in PUSH_KINDS else ""
        s_act = 0.0
        for si, seg in enumerate(action.segments):
            seg_poses, seg_s, seg_gear, seg_piece, s_seg = _sample_segment(seg, spacing)
            poses.append(seg_poses)
            s_list.append(s_total + seg_s)
            sa_list.append(s_act + seg_s)
            gear_list.append(seg_gear)
            piece_list.append(seg_piece)
            meta.append((ai, si, int(seg_s.shape[0]), name))
            s_total += s_seg
            s_act += s_seg

    if poses:
        pose_arr = np.concatenate(poses)
        pose_arr[:, 2] = wrap_angle(pose_arr[:, 2])
        s_arr = np.concatenate(s_list)
        sa_arr = np.concatenate(sa_list)
        gear_arr = np.concatenate(gear_list)
        piece_arr = np.concatenate(piece_list)
        action_arr = np.concatenate([np.full(n, a, dtype=np.intp) for a, _, n, _ in meta])
        segment_arr = np.concatenate([np.full(n, s, dtype=np.intp) for _, s, n, _ in meta])
        pushing_arr = np.concatenate([np.full(n, p, dtype=object) for _, _, n, p in meta])
    else:  # no segments: the robot stays at its start (one row, action -1)
        pose_arr = np.array([plan.robot_start.as_tuple()], dtype=float)
        pose_arr[:, 2] = wrap_angle(pose_arr[:, 2])
        s_arr, sa_arr = np.zeros(1), np.zeros(1)
        gear_arr = np.ones(1, dtype=np.int8)
        piece_arr = action_arr = segment_arr = np.full(1, -1, dtype=np.intp)
        pushing_arr = np.array([""], dtype=object)

    samples = PlanSamples(
        s=s_arr,
        pose=pose_arr,
        gear=gear_arr,
        action=action_arr,
        segment=segment_arr,
        piece=piece_arr,
        s_action=sa_arr,
        pushing=pushing_arr,
        spacing=spacing,
        n_actions=len(plan.actions),
    )
    if merge_joins and len(samples) > 1:
        samples = _merge_joins(samples)
    return samples


def _sample_segment(seg, spacing: float):
    """(poses (n, 3), s (n,), gear (n,), piece (n,), length) of one segment: its start, then
    every piece at most `spacing` apart (a cusp repeats the pose in the new gear)."""
    moving = [pc for pc in seg.pieces if pc.length > 0]
    gear = moving[0].gear if moving else 1
    pose = np.array(seg.start.as_tuple(), dtype=float)
    blocks_p = [pose[None, :]]
    blocks_s = [np.array([0.0])]
    blocks_g = [np.array([gear], dtype=np.int8)]
    blocks_i = [np.array([-1], dtype=np.intp)]
    s_seg = 0.0
    for pi, pc in enumerate(seg.pieces):
        if pc.length <= 0:
            continue
        if pc.gear != gear:  # cusp: the same pose once more, in the new gear
            gear = pc.gear
            blocks_p.append(pose[None, :])
            blocks_s.append(np.array([s_seg]))
            blocks_g.append(np.array([gear], dtype=np.int8))
            blocks_i.append(np.array([pi], dtype=np.intp))
        n = max(1, math.ceil(pc.length / spacing - 1e-12))
        t = np.linspace(0.0, pc.length, n + 1)[1:]
        pts = integrate_pieces(pose[None, :], np.full(n, pc.curvature), pc.gear * t)
        pose = pts[-1]
        blocks_p.append(pts)
        blocks_s.append(s_seg + t)
        blocks_g.append(np.full(n, gear, dtype=np.int8))
        blocks_i.append(np.full(n, pi, dtype=np.intp))
        s_seg += pc.length
    return (
        np.concatenate(blocks_p),
        np.concatenate(blocks_s),
        np.concatenate(blocks_g),
        np.concatenate(blocks_i),
        s_seg,
    )


def _merge_joins(samples: PlanSamples) -> PlanSamples:
    """Drop segment-start rows that repeat the previous row (pose, gear and pushing)."""
    P = samples.pose
    d_xy = np.abs(np.diff(P[:, :2], axis=0)).max(axis=1)
    d_th = np.abs(wrap_angle(np.diff(P[:, 2])))
    same = (d_xy <= _JOIN_TOL) & (d_th <= _JOIN_TOL)
    same &= samples.gear[1:] == samples.gear[:-1]
    same &= samples.pushing[1:] == samples.pushing[:-1]
    same &= samples.piece[1:] == -1  # only at segment starts
    keep = np.concatenate([[True], ~same])
    if keep.all():
        return samples
    return PlanSamples(
        s=samples.s[keep],
        pose=P[keep],
        gear=samples.gear[keep],
        action=samples.action[keep],
        segment=samples.segment[keep],
        piece=samples.piece[keep],
        s_action=samples.s_action[keep],
        pushing=samples.pushing[keep],
        spacing=samples.spacing,
        n_actions=samples.n_actions,
    )


def trajectory_csv(plan: Plan, spacing: float = 0.01, robot=None) -> str:
    """The CSV export of `relotamp plan/export --trajectory FILE`: the six `CSV_HEADER`
    columns, then t, v, steering of the timed trajectory (`relotamp.plan.timing`) for
    `robot` (a task's `Robot`; None: the default robot's limits)."""
    from relotamp.plan.timing import time_plan
    from relotamp.task.model import Robot

    return time_plan(plan, robot if robot is not None else Robot(), spacing).to_csv()
