"""Skipping prerelocation problems whose answer is already known to be "none".

Most optimiser calls of a dense room fail, and most of those fail again and again: the
forward check and the candidate queue ask the same (object, start face, goal face) at every
depth, while the objects that decide the answer have not moved.  Two screens, both exact in
the safe direction (they skip only problems that the optimiser's own answer would reject):

* **Goal pose blocked** (`goal_pose_blocked`): every prerelocation ends with P2 arriving at
  the goal pushing pose, robot and object at rest there.  When that pose collides with the
  room's walls or another object for every departure face that could finish the push, the
  exact check rejects every P2, whatever o_pre the optimiser finds.
* **Failure memo** (`FailureMemo`): an optimiser may report with a failure what other
  objects could have decided it (`PrerelocationResult.reach`, a `FailureReach`): discs
  outside which no object influenced the answer, and for each candidate its exact check
  rejected, the objects that blocked it.  The failure is remembered with the object poses
  it saw and stays valid while every object that moved since stays outside the discs at its
  old and its new pose (as the PT-graph's push cache re-checks only pushes whose bounding
  box a moved object comes near) and every rejected candidate keeps a blocker in place.
  The optimiser would repeat the same computation to the same end, so the memo changes no
  plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from relotamp.interfaces import FailureReach, KnownFailure, PrerelocationProblem, PrerelocationResult
from relotamp.interfaces.state import WorldState
from relotamp.planner.context import PlanningContext

#: failures remembered per problem (the states a problem fails in differ by far moves)
FAILURES_PER_PROBLEM = 4


def goal_pose_blocked(ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem) -> bool:
    """True when no P2 can end at the problem's goal pushing pose: the robot there, carrying
    the object on any departure face b != start face that leaves it at its goal, leaves the
    room or touches another object of `state` (the exact check's rule, at rest)."""
    j, k, g = problem.obj, problem.start_face, problem.goal_face
    faces = ctx.departure_faces(j, k, g)
    if not faces:
        return True
    end = np.asarray(problem.goal_pose, dtype=float)[None, None, :]
    for b in faces:
        inside, blocked = ctx.sweep(end, state, j, b)
        if inside[0] and not blocked[0].any():
            return False
    return True


def discs_touch_reach(centres: np.ndarray, radii: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """(n,) does each disc (centres (n, 2), radii (n,)) overlap any reach disc (rows x, y, r)?"""
    if len(reach) == 0 or len(centres) == 0:
        return np.zeros(len(centres), dtype=bool)
    d = np.hypot(centres[:, None, 0] - reach[None, :, 0], centres[:, None, 1] - reach[None, :, 1])
    return (d <= reach[None, :, 2] + radii[:, None] + 1e-9).any(axis=1)


@dataclass
class _Failure:
    poses: np.ndarray  # (m, 3) the object poses the failed solve saw
    reach: FailureReach
    reason: str
    cap: float = float("inf")  # finite: it found nothing within this cost (`solve_below`)


@dataclass
class FailureMemo:
    """Failed prerelocation problems of one planning run, keyed on their geometry (object,
    faces, start and goal pushing poses, the object's pose), each valid while nothing moves
    within its reach (see the module docstring)."""

    _entries: dict[bytes, list[_Failure]] = field(default_factory=dict)

    @staticmethod
    def key(state: WorldState, problem: PrerelocationProblem) -> bytes:
        parts = [
            np.array([problem.obj, problem.start_face, problem.goal_face], dtype=float),
            np.asarray(problem.start_pose, dtype=float),
            np.asarray(problem.goal_pose, dtype=float),
            state.poses[problem.obj],
        ]
        return np.concatenate(parts).round(9).tobytes()

    def lookup(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, cap: float = float("inf")
    ) -> _Failure | None:
        """A remembered failure that still holds in `state`, else None.  With a finite
        `cap`, a remembered "nothing within a cap" at least as high counts too (the faces a
        lower cap leaves to optimise are among those it optimised)."""
        for failure in self._entries.get(self.key(state, problem), ()):
            if failure.cap < cap:
                continue
            moved = ctx.moved_objects(failure.poses, state.poses)
            if moved.size == 0:
                return failure
            discs = failure.reach.discs
            if discs_touch_reach(*ctx.bounding_discs(failure.poses, moved), discs).any():
                continue
            if discs_touch_reach(*ctx.bounding_discs(state.poses, moved), discs).any():
                continue
            gone = set(moved.tolist())
            if all(set(blockers) - gone for blockers in failure.reach.blocker_sets):
                return failure
        return None

    def store(
        self,
        state: WorldState,
        problem: PrerelocationProblem,
        reach: FailureReach,
        reason: str,
        cap: float = float("inf"),
    ) -> None:
        entries = self._entries.setdefault(self.key(state, problem), [])
        if len(entries) >= FAILURES_PER_PROBLEM:
            entries.pop(0)
        entries.append(_Failure(state.poses, reach, reason, cap))


@dataclass
class PrerelocationScreens:
    """The screens of one planning run (per-run state: a sequencer creates it in `run`)."""

    memo: FailureMemo = field(default_factory=FailureMemo)

    def known_failure(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, cap: float = float("inf")
    ) -> KnownFailure | None:
        """What a screen knows without solving: that `problem` has no prerelocation in
        `state`, or none within a cost of at least `cap`; None when none knows."""
        if goal_pose_blocked(ctx, state, problem):
            ctx.stats.prerelocations_screened += 1
            return KnownFailure("the goal pushing pose is blocked for every departure face", float("inf"))
        failure = self.memo.lookup(ctx, state, problem, cap)
        if failure is None:
            return None
        ctx.stats.prerelocation_memo_hits += 1
        return KnownFailure(failure.reason, failure.cap)

    def remember(
        self, state: WorldState, problem: PrerelocationProblem, result: PrerelocationResult, cap: float
    ) -> None:
        """Remember a failed solve that reported its reach (capped answers under `cap`)."""
        if not result.success and result.reach is not None:
            self.memo.store(state, problem, result.reach, result.reason, cap if result.capped else float("inf"))
