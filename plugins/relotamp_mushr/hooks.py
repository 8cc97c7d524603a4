"""Registers the MuSHR executor."""

from relotamp.hookspecs import hookimpl
from relotamp_mushr.executor import MushrExecutor


@hookimpl
def relotamp_register_executors(registry):
    registry.add(
        "mushr",
        MushrExecutor,
        description="MuSHR car through rosbridge (ROS 1 or 2): closed-loop tracking on a pose topic, safe stops",
    )
