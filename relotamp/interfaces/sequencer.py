"""Sequencer interface: the order in which objects are rearranged (greedy, DFS, plRS)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from relotamp.interfaces.context import PlanningContext
    from relotamp.plan.model import Action


@dataclass
class SearchOutcome:
    """What a sequencer returns: the actions on success, otherwise the reason."""

    success: bool
    actions: list[Action] = field(default_factory=list)
    reason: str = ""
    unarranged: list[str] = field(default_factory=list)
    #: sequencer-specific counters of the run, for diagnostics (e.g. the DFS's deferred
    #: candidates and learned orders)
    trace: dict[str, Any] = field(default_factory=dict)


class Sequencer(ABC):
    """Finds a sequence of rearrangements that brings every object to its goal.

    Contract: uses `ctx` for every geometric and planning question (PT-graph, transit,
    clearing, prerelocation); stops by `ctx.deadline`; deterministic for the same context
    seed; returns a `SearchOutcome` — success with the actions, or failure with a reason
    that names the objects left unarranged or the exhausted budget.  Never raises for a
    task that merely has no solution.  Keeps no state of a run on the instance (one
    instance may plan many tasks, one after another): what a run needs lives in objects
    created in `run`.
    """

    @abstractmethod
    def run(self, ctx: PlanningContext) -> SearchOutcome:
        """Search for a plan."""
