"""Prerelocation optimiser interface: an intermediate pose that makes a push feasible."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from relotamp.interfaces.context import PlanningContext
    from relotamp.interfaces.state import WorldState


@dataclass(frozen=True)
class PrerelocationProblem:
    """Object `obj` must go from its current pose, pushed on face `start_face`, to its goal,
    arriving with the robot at goal pushing pose `goal_pose` (3,).  The direct Dubins push is
    infeasible.  The optimiser proposes `o_pre`: push P1 from the start pushing pose to the
    arrival pose at `o_pre` (same face), leave contact, and push P2 from some departure face
    of `o_pre` to `goal_pose`."""

    obj: int
    start_face: int
    goal_face: int
    start_pose: np.ndarray  # robot pushing pose at the object's current pose
    goal_pose: np.ndarray  # robot pushing pose at the goal


@dataclass(frozen=True)
class FailureReach:
    """An optimiser's promise about one failed problem: it fails again, by the same
    computation, while every object that moves stays outside `discs` (n, 3) rows (x, y, r)
    at its old and its new pose, and each of `blocker_sets` keeps one object where it was
    (a candidate rejected because those objects blocked its pushes stays rejected while one
    of them stays).  Used to skip repeated failures (`relotamp.sequencing.PrerelocationScreens`)."""

    discs: np.ndarray
    blocker_sets: tuple[tuple[int, ...], ...] = ()


class PrerelocationStatus(StrEnum):
    """How a prerelocation solve ended; what the planner decides on (`reason` is for people)."""

    SUCCESS = "success"
    #: searched, and no prerelocation passes the exact check
    NO_PRERELOCATION = "no_prerelocation"
    #: `solve_below` found nothing within the cap; a full solve may find a costlier one
    CAPPED = "capped"
    #: the deadline cut the search short
    TIMED_OUT = "timed_out"
    #: any other failure (the default for an optimiser that says no more)
    FAILED = "failed"


class KnownFailure(NamedTuple):
    """A screen's answer (`PrerelocationScreening.known_failure`): `reason`, and `within` =
    inf when the problem has no prerelocation at all, else the cost within which it has none."""

    reason: str
    within: float


@dataclass(frozen=True)
class PrerelocationResult:
    """A verified prerelocation, or a failure with its reason.

    On success: `o_pre` (3,) object pose; `arrival_face` (= start face) and
    `departure_face`; the two push paths as (word, segments) of the motion primitive, whose
    lengths sum to `cost` (m).  Both pushes are already collision-checked exactly by the
    optimiser (robot with the object at the bumper, whole footprint inside the workspace).
    `stats` holds per-optimisation records (seed cost, optimum, solver status, time...).
    """

    success: bool
    o_pre: np.ndarray | None = None
    departure_face: int = -1
    p1: tuple[int, np.ndarray] | None = None
    p2: tuple[int, np.ndarray] | None = None
    cost: float = float("inf")
    reason: str = ""
    stats: dict[str, Any] = field(default_factory=dict)
    #: next-best prerelocations, tried in order when the robot cannot change faces at this one
    alternatives: tuple[PrerelocationResult, ...] = ()
    #: on a failure, optionally: what other objects could have decided it (`FailureReach`);
    #: None: no promise (never for an answer cut short by the deadline)
    reach: FailureReach | None = None
    #: a failure of `solve_below` that says only "nothing within the cap": a full `solve`
    #: may still find a costlier prerelocation
    capped: bool = False
    #: how the solve ended; defaults to SUCCESS, CAPPED or FAILED from the fields above
    status: PrerelocationStatus | None = None

    def __post_init__(self) -> None:
        if self.status is None:
            status = (
                PrerelocationStatus.SUCCESS
                if self.success
                else PrerelocationStatus.CAPPED
                if self.capped
                else PrerelocationStatus.FAILED
            )
            object.__setattr__(self, "status", status)
        elif not isinstance(self.status, PrerelocationStatus):
            object.__setattr__(self, "status", PrerelocationStatus(self.status))

    @classmethod
    def ranked(cls, results: list[PrerelocationResult], stats: dict[str, Any]) -> PrerelocationResult:
        """The first of `results` (best first, all successes), the others as alternatives."""
        first = results[0]
        return cls(
            True,
            first.o_pre,
            first.departure_face,
            first.p1,
            first.p2,
            first.cost,
            stats=stats,
            alternatives=tuple(results[1:]),
        )


class PrerelocationOptimizer(ABC):
    """Finds o_pre minimising L(P1) + L(P2) (paper eqs. 1-5), or reports why it cannot.

    The transit between the two contacts is planned by the caller, which falls back to
    `alternatives` when it fails.

    Contract: returns within `deadline` (a `time.monotonic()` value); deterministic given
    the context's seed; never returns an unchecked pose: every success has been accepted by
    the exact sweep check of `ctx`.  Raises nothing for geometric failure.
    """

    @abstractmethod
    def solve(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float
    ) -> PrerelocationResult:
        """Best prerelocation found, or a failure result."""

    def solve_below(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float, cap: float
    ) -> PrerelocationResult:
        """`solve`'s result when it holds a prerelocation that costs at most `cap` (m);
        otherwise either that same result or a failure with `capped=True` ("none within the
        cap"), so an optimiser may skip work that cannot beat the cap.  The candidate queue
        asks this when a cheaper candidate is already waiting; the default solves in full."""
        return self.solve(ctx, state, problem, deadline)
