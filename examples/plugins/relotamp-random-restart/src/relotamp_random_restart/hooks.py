"""The plugin module named by the entry point: registers the optimiser with relotamp."""

from relotamp.hookspecs import hookimpl
from relotamp_random_restart.optimizer import RandomRestartPrerelocation


@hookimpl
def relotamp_register_optimizers(registry):
    # the class is the factory: relotamp calls RandomRestartPrerelocation(**options)
    registry.add(
        "random-restart",
        RandomRestartPrerelocation,
        description="seeded random restarts (discs, start and goal arcs) + coordinate descent on L(P1)+L(P2)",
    )
