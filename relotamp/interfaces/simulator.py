"""Simulator interface: validating a plan in physics (e.g. Drake MultibodyPlant)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


@dataclass(frozen=True)
class SimulationReport:
    """Final object poses (name -> (x, y, theta)), their errors to the goals (m, rad), and
    whether every object ended within tolerance."""

    success: bool
    final_poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    position_errors: dict[str, float] = field(default_factory=dict)
    heading_errors: dict[str, float] = field(default_factory=dict)
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


class Simulator(ABC):
    """Runs a verified plan open-loop or with a tracking controller in a physics engine.

    Contract: never modifies the plan; returns a report (not raises) when objects drift;
    raises `relotamp.errors.RelotampError` only when the simulation cannot be set up.
    """

    @abstractmethod
    def simulate(self, task: Task, plan: Plan) -> SimulationReport:
        """Simulate the plan and measure where the objects end."""
