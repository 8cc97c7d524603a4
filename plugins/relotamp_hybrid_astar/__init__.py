"""Built-in transit planner: Hybrid A* with Reeds-Shepp shots (forward and reverse).

`HybridAStar` implements `relotamp.interfaces.transit_planner.TransitPlanner`; the
`reeds_shepp` module has the batched numpy Reeds-Shepp lengths and paths it uses.  The
plugin registers itself as transit planner "hybrid-astar" through `hooks`.
"""

from relotamp_hybrid_astar.hybrid_astar import HybridAStar, merge_pieces
from relotamp_hybrid_astar.reeds_shepp import (
    ReedsSheppPath,
    reeds_shepp_length,
    reeds_shepp_path,
    reeds_shepp_words,
)

__all__ = [
    "HybridAStar",
    "ReedsSheppPath",
    "merge_pieces",
    "reeds_shepp_length",
    "reeds_shepp_path",
    "reeds_shepp_words",
]
