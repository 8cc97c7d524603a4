"""How far a search has come, for a progress display: the objects placed at the node being
searched (its depth), the most ever placed, the steps realised.  Every sequencer realises
its steps through `relotamp.sequencing.realize`, which records them here, so the display
works for any sequencer without its help."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


@dataclass
class SearchProgress:
    """The progress of one planning run (kept in the context's run state)."""

    n_objects: int
    placed: int = 0  # objects at their goal in the state being searched (the search depth)
    best: int = 0  # the most objects ever at their goal at once in this run
    steps: int = 0  # candidates realised (successfully or not)
    stats: Any = None  # the context's SearchStats (DFS nodes, backtracks, graph builds)
    listeners: list[Callable[[SearchProgress], None]] = field(default_factory=list)

    def note(self, state: Any, step: Any) -> None:
        """A candidate was realised from `state`; `step` is None when it failed."""
        self.steps += 1
        after = step.state if step is not None else state
        self.placed = sum(after.arranged)
        self.best = max(self.best, self.placed)
        for listener in self.listeners:
            listener(self)


def progress_of(ctx: Any) -> SearchProgress:
    """The progress record of the planning run of `ctx` (made on first use)."""

    def fresh() -> SearchProgress:
        start = sum(ctx.start_state.arranged)
        return SearchProgress(len(ctx.names), start, start, stats=ctx.stats)

    return ctx.run_state(SearchProgress, fresh)
