"""Registers the Drake prerelocation optimisers (no pydrake import here)."""

from functools import partial

from relotamp.hookspecs import hookimpl
from relotamp_drake_prerelocation.optimizer import DrakePrerelocation


@hookimpl
def relotamp_register_optimizers(registry):
    registry.add(
        "drake-bo",
        partial(DrakePrerelocation, seeding="start"),
        description="ReloPush-BO: o_pre optimised with Drake (SNOPT) from the object's start pose",
    )
    registry.add(
        "drake-boss",
        partial(DrakePrerelocation, seeding="boss"),
        description="ReloPush-BOSS: o_pre optimised with Drake (SNOPT) from the paper's two seeds, the better kept",
    )
