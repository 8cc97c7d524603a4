"""Registers the `scenario:` task loader."""

from relotamp.hookspecs import hookimpl
from relotamp_scenarios.loader import ScenarioLoader


@hookimpl
def relotamp_register_task_loaders(registry):
    registry.add("scenario", ScenarioLoader, description="benchmark scenario instances (scenario:NAME#N)")
