"""Executor interface: running a plan on a real robot (e.g. MuSHR through rosbridge)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


@dataclass
class ExecutionReport:
    """How a run ended and what was measured.

    `outcome`: `completed`; `stopped` (the car moved and was stopped: `reason` says why,
    `time`/`action`/`pose` where); `refused` (nothing moved: no pose, far start, plan
    rejected, link refused); `dry-run` (checked, nothing sent).  `time` is seconds since
    the motion started (executor clock), `action` the index in the plan being executed
    (`plan_index` 0 is the given plan, k the k-th re-plan).  Cross-track figures are over
    every command; `command_interval_p99` is the 99th percentile of the intervals between
    commands (s), the stream's jitter measure.
    """

    outcome: str
    reason: str = ""
    message: str = ""
    time: float = 0.0
    action: int | None = None
    plan_index: int = 0
    pose: tuple[float, float, float] | None = None
    commands_sent: int = 0
    cross_track_median: float = 0.0
    cross_track_max: float = 0.0
    command_interval_p99: float = 0.0
    replans: int = 0
    object_poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        return self.outcome == "completed"


class Executor(ABC):
    """Streams a plan's trajectory to a robot.

    Contract: refuses (raises `RelotampError`) to run a plan the verifier rejects; streams
    commands at the rate the robot needs (MuSHR: >= 20 Hz); stops the robot on any error or
    interruption before returning; returns True when the whole trajectory was sent.
    `run` gives the same run's `ExecutionReport`; an executor that only implements
    `execute` gets a `run` that reports completed or stopped without detail.
    """

    @abstractmethod
    def execute(self, task: Task, plan: Plan) -> bool:
        """Execute the plan; True when completed."""

    def run(self, task: Task, plan: Plan) -> ExecutionReport:
        """Execute the plan and report how it ended."""
        done = self.execute(task, plan)
        return ExecutionReport("completed" if done else "stopped")
