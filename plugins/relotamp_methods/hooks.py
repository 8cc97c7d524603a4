"""Registers the built-in method presets: each latest version under its name and its id
(`relopush-boss` and `relopush-boss-v9`), older versions under their ids."""

from relotamp.hookspecs import hookimpl
from relotamp_methods.presets import OLDER_PRESETS, PRESETS


@hookimpl
def relotamp_register_methods(registry):
    for preset in PRESETS:
        registry.add(preset.name, preset.as_factory(), description=preset.description)
        registry.add(preset.id, preset.as_factory(), description=f"{preset.description} (version {preset.version})")
    for preset in OLDER_PRESETS:
        registry.add(preset.id, preset.as_factory(), description=preset.description)
