"""Registers the built-in method presets."""

from relotamp.hookspecs import hookimpl
from relotamp_methods.presets import PRESETS


@hookimpl
def relotamp_register_methods(registry):
    for preset in PRESETS:
        registry.add(preset.name, preset.as_factory(), description=preset.description)
