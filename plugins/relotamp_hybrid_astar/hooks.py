"""pluggy hooks of the built-in Hybrid A* transit planner."""

from relotamp.hookspecs import hookimpl


@hookimpl
def relotamp_register_transit_planners(registry):
    """Register `HybridAStar` as transit planner "hybrid-astar"."""
    from relotamp_hybrid_astar.hybrid_astar import HybridAStar

    registry.add(
        "hybrid-astar",
        HybridAStar,
        description="Hybrid A* with Reeds-Shepp shots (forward and reverse)",
    )
