"""Registers the straight-line obstacle clearing strategy."""

from relotamp.hookspecs import hookimpl
from relotamp_clearing.straight import StraightLineClearing


@hookimpl
def relotamp_register_clearing_strategies(registry):
    registry.add(
        "straight-line",
        StraightLineClearing,
        description="push the blocker straight along a contact normal to the nearest clear pose",
    )
