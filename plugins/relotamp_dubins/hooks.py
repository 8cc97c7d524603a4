"""Plugin hooks of relotamp_dubins (entry point `relotamp: dubins`)."""

from __future__ import annotations

from relotamp.hookspecs import hookimpl
from relotamp_dubins.primitive import DubinsPrimitive


@hookimpl
def relotamp_register_motion_primitives(registry):
    registry.add("dubins", DubinsPrimitive, description="Shortest forward Dubins paths (batched numpy)")
