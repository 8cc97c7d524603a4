"""Registers the sampling prerelocation rules."""

from functools import partial

from relotamp.hookspecs import hookimpl
from relotamp_sampled_prerelocation.sampler import AxisSampledPrerelocation


@hookimpl
def relotamp_register_optimizers(registry):
    registry.add(
        "sampled-nearest",
        partial(AxisSampledPrerelocation, rule="nearest"),
        description="ReloPush: nearest feasible pose along the push axes",
    )
    registry.add(
        "sampled-best",
        partial(AxisSampledPrerelocation, rule="best"),
        description="ReloPush-B: lowest total push length along the push axes",
    )
