"""Registers the Drake MultibodyPlant simulator."""

from relotamp.hookspecs import hookimpl


def _create(**options):
    from relotamp_drake_sim.simulator import DrakeSimulator  # imports no pydrake until a run

    return DrakeSimulator(**options)


@hookimpl
def relotamp_register_simulators(registry):
    registry.add(
        "drake-sim",
        _create,
        description="Drake MultibodyPlant: blocks on the floor, the car driven by a controller along the timed plan",
    )
