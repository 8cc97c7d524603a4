"""The public sequencing toolkit: what every sequencer needs, built-in or not.

A sequencer (`relotamp.interfaces.Sequencer`) decides the order of rearrangements; the
steps it shares with every other sequencer live here, documented and stable, so that an
outside sequencer is written on this module and `relotamp.interfaces` alone:

* **Candidates** — `candidates(ctx, state, graph)` lists every (object, start face, goal
  face) rearrangement of a world state, cheapest first, as a `CandidateQueue`: PT-graph
  routes at once, prerelocations solved lazily by the context's optimiser in cost order
  (`CandidateQueue.objects_with_candidates` gives a witness per object, for a forward
  check).  `Candidate` is one of them.
* **The PT-graph** — `PTGraph(ctx, state)` (incremental: it reuses the context's push
  cache); `GraphPath` is a push route through it.
* **Realisation** — `realize(ctx, state, candidate)` plans the transits, clears blockers
  and checks every push exactly: a `Step` (actions and the next `WorldState`) or the
  reason it cannot be done.
* **Conflict analysis** — `sealing_placement(ctx, state, stranded, placed)` names the
  placement that took a stranded object's last way to its goal (for backjumping).
* **Prerelocation screens** — `PrerelocationScreens()`: set `ctx.prerelocation_screens`
  to it at the start of a run to skip prerelocation problems known to fail.

Re-exported from `relotamp.interfaces` for convenience: `PlanningContext`, `WorldState`,
`SearchOutcome`.

An outside sequencer written on this module alone: `examples/toolkit_sequencer.py`
(docs/plugins.md, "Writing a sequencer").
"""

from relotamp.interfaces.context import PlanningContext
from relotamp.interfaces.sequencer import SearchOutcome
from relotamp.interfaces.state import WorldState
from relotamp.planner.candidates import Candidate, CandidateQueue, candidates
from relotamp.planner.conflicts import sealing_placement
from relotamp.planner.prerelocation_screens import PrerelocationScreens
from relotamp.planner.progress import progress_of
from relotamp.planner.ptgraph import GraphPath, PTGraph
from relotamp.planner.realisation import Step
from relotamp.planner.realisation import realize as _realize

__all__ = [
    "Candidate",
    "CandidateQueue",
    "GraphPath",
    "PTGraph",
    "PlanningContext",
    "PrerelocationScreens",
    "SearchOutcome",
    "Step",
    "WorldState",
    "candidates",
    "realize",
    "sealing_placement",
]


def realize(ctx: PlanningContext, state: WorldState, cand: Candidate) -> tuple[Step | None, str]:
    """Plan every action of a candidate, or say why it cannot be done (and count the step
    in the run's progress, which `relotamp plan` shows while it searches)."""
    step, why = _realize(ctx, state, cand)
    progress_of(ctx).note(state, step)
    return step, why
