"""Registers the built-in sequencers."""

from relotamp.hookspecs import hookimpl
from relotamp_sequencers.dfs import DepthFirstSequencer
from relotamp_sequencers.greedy import GreedySequencer
from relotamp_sequencers.plrs import PlrsSequencer


@hookimpl
def relotamp_register_sequencers(registry):
    registry.add("greedy", GreedySequencer, description="ReloPush: cheapest candidate, no backtracking")
    registry.add(
        "dfs", DepthFirstSequencer, description="cost-ordered depth-first search with backtracking (paper §IV-A)"
    )
    registry.add("plrs", PlrsSequencer, description="plRS-Push: random object orders, blockers to buffer poses")
