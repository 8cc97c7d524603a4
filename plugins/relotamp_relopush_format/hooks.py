"""Registers the ReloPush text-format task loader."""

from relotamp.hookspecs import hookimpl
from relotamp_relopush_format.parser import ReloPushTextLoader


@hookimpl
def relotamp_register_task_loaders(registry):
    registry.add(
        "relopush-text", ReloPushTextLoader, description="ReloPush benchmark text format (*.txt, one task per line)"
    )
