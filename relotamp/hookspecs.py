"""Every hook a relotamp plugin can implement (the one place they are documented).

A plugin module marks functions with `@hookimpl` and is registered through the
`relotamp` entry-point group.  Each hook receives a `KindRegistry` for one component kind
and calls `registry.add(name, factory, description=...)` for each component it provides.
`factory(**options)` must return an instance of the kind's interface.
"""

from __future__ import annotations

import pluggy

PROJECT_NAME = "relotamp"

hookspec = pluggy.HookspecMarker(PROJECT_NAME)
hookimpl = pluggy.HookimplMarker(PROJECT_NAME)


@hookspec
def relotamp_register_motion_primitives(registry):
    """Register `MotionPrimitive` implementations (push paths, e.g. Dubins)."""


@hookspec
def relotamp_register_transit_planners(registry):
    """Register `TransitPlanner` implementations (robot motion without an object)."""


@hookspec
def relotamp_register_optimizers(registry):
    """Register `PrerelocationOptimizer` implementations."""


@hookspec
def relotamp_register_clearing_strategies(registry):
    """Register `ObstacleClearing` implementations (moving blocking objects)."""


@hookspec
def relotamp_register_sequencers(registry):
    """Register `Sequencer` implementations (greedy, DFS, plRS...)."""


@hookspec
def relotamp_register_simulators(registry):
    """Register `Simulator` implementations (physics validation of a plan)."""


@hookspec
def relotamp_register_executors(registry):
    """Register `Executor` implementations (running a plan on a robot)."""


@hookspec
def relotamp_register_controllers(registry):
    """Register `Controller` implementations (path trackers for the simulator and the car)."""


@hookspec
def relotamp_register_viewers(registry):
    """Register `Viewer` implementations (showing tasks and plans)."""


@hookspec
def relotamp_register_task_loaders(registry):
    """Register `TaskLoader` implementations (foreign task formats)."""


@hookspec
def relotamp_register_bench_runners(registry):
    """Register `BenchRunner` implementations (where benchmark runs execute)."""


@hookspec
def relotamp_register_methods(registry):
    """Register method presets (named combinations of components and parameters)."""


#: kind name -> hook name; the registry and `relotamp plugins` iterate over this.
KIND_HOOKS: dict[str, str] = {
    "motion_primitive": "relotamp_register_motion_primitives",
    "transit_planner": "relotamp_register_transit_planners",
    "optimizer": "relotamp_register_optimizers",
    "clearing": "relotamp_register_clearing_strategies",
    "sequencer": "relotamp_register_sequencers",
    "simulator": "relotamp_register_simulators",
    "executor": "relotamp_register_executors",
    "controller": "relotamp_register_controllers",
    "viewer": "relotamp_register_viewers",
    "task_loader": "relotamp_register_task_loaders",
    "bench_runner": "relotamp_register_bench_runners",
    "method": "relotamp_register_methods",
}
