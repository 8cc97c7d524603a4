"""Executor interface: running a plan on a real robot (e.g. MuSHR through rosbridge)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


class Executor(ABC):
    """Streams a plan's trajectory to a robot.

    Contract: refuses (raises `RelotampError`) to run a plan the verifier rejects; streams
    commands at the rate the robot needs (MuSHR: >= 20 Hz); stops the robot on any error or
    interruption before returning; returns True when the whole trajectory was sent.
    """

    @abstractmethod
    def execute(self, task: Task, plan: Plan) -> bool:
        """Execute the plan; True when completed."""
