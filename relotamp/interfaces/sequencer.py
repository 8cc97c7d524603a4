"""Sequencer interface: the order in which objects are rearranged (greedy, DFS, plRS)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from relotamp.planner.context import PlanningContext
    from relotamp.planner.search import SearchOutcome


class Sequencer(ABC):
    """Finds a sequence of rearrangements that brings every object to its goal.

    Contract: uses `ctx` for every geometric and planning question (PT-graph, transit,
    clearing, prerelocation); stops by `ctx.deadline`; deterministic for the same context
    seed; returns a `SearchOutcome` — success with the actions, or failure with a reason
    that names the objects left unarranged or the exhausted budget.  Never raises for a
    task that merely has no solution.
    """

    @abstractmethod
    def run(self, ctx: PlanningContext) -> SearchOutcome:
        """Search for a plan."""
