"""Registers the built-in path trackers."""

from relotamp.hookspecs import hookimpl
from relotamp_controllers.pure_pursuit import PurePursuit
from relotamp_controllers.sampling_mpc import SamplingMPC


@hookimpl
def relotamp_register_controllers(registry):
    registry.add(
        "pure-pursuit",
        PurePursuit,
        description="pure pursuit on the rear axle with a speed-scaled look-ahead, forward and reverse (default)",
    )
    registry.add(
        "sampling-mpc",
        SamplingMPC,
        description="MuSHR-style sampling MPC: a lattice of steering rollouts of the kinematic bicycle",
    )
