"""Planning one task end to end: method resolution, components, search, plan, verification.

A plan is reported as a success only when the independent verifier accepts it.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from relotamp import __version__
from relotamp.clock import CLOCKS, clock
from relotamp.component_options import option_errors
from relotamp.errors import ComponentError, InputError, RelotampError, UnknownComponentError
from relotamp.interfaces.method import KINDS, SLOT_KIND, MethodPreset
from relotamp.interfaces.sequencer import SearchOutcome
from relotamp.plan.model import PHASES, ComponentInfo, Plan, PlanMeta, SearchStats, compute_metrics, task_hash
from relotamp.planner import guard
from relotamp.planner.actions import pose2
from relotamp.planner.context import PlanningContext
from relotamp.planner.progress import SearchProgress, progress_of
from relotamp.registry import Registry
from relotamp.task.model import Task

#: which optimiser records a plan holds (`PlanMeta.optimizer_records_kept`)
RecordsKept = Literal["used", "all", "none"]


@dataclass
class PlanResult:
    """The outcome of planning: a verified plan, or why there is none."""

    success: bool
    plan: Plan | None
    outcome: SearchOutcome
    verification: Any | None
    preset: MethodPreset
    context: PlanningContext

    @property
    def message(self) -> str:
        if self.success:
            return "verified plan found"
        if self.plan is not None and self.verification is not None and not self.verification.ok:
            return "the planner returned a plan that the verifier rejects (a planner bug; please report it)"
        return self.outcome.reason


def resolve_preset(
    registry: Registry,
    task: Task,
    method: str | None = None,
    components: dict[str, str | None] | None = None,
    options: dict[str, dict[str, Any]] | None = None,
) -> MethodPreset:
    """The method preset with the task file's and then the caller's overrides applied."""
    name = method or task.planner.method
    if name not in registry.names("method"):
        ids = [n for n in registry.names("method") if re.fullmatch(r".+-v\d+", n)]
        names = [n for n in registry.names("method") if n not in ids]
        raise InputError(
            f"no method named '{name}'; available: {', '.join(names) or 'none installed'} "
            f"(or a version id: {', '.join(ids)}; `relotamp methods` describes them)"
        )
    preset = registry.create("method", name)
    bad = [k for k in list(task.planner.components) + list(components or {}) if k not in KINDS]
    if bad:
        raise InputError(f"unknown component slot(s) {', '.join(bad)}; slots are {', '.join(KINDS)}")
    preset = preset.with_overrides(dict(task.planner.components), task.planner.options)
    return preset.with_overrides(components or {}, options or {})


def _instantiate(registry: Registry, slot: str, name: str | None, preset: MethodPreset):
    if name is None:
        return None, None
    kind = SLOT_KIND[slot]
    entry = registry.get(kind, name)
    opts = preset.options.get(name, {})
    errors = option_errors(entry.factory, opts)
    if errors:  # before anything is built: the method, the component and the option named
        raise InputError(f"method {preset.id}: {kind.replace('_', ' ')} '{name}': {'; '.join(errors)}")
    try:
        component = entry.create(**opts)
    except TypeError as exc:
        raise InputError(f"{kind.replace('_', ' ')} '{name}' rejected its options {opts}: {exc}") from None
    except ValueError as exc:
        raise InputError(f"{kind.replace('_', ' ')} '{name}': {exc}") from None
    except RelotampError:
        raise
    except Exception as exc:  # noqa: BLE001 - a plugin's constructor may raise anything
        raise ComponentError(
            f"{guard.describe(entry, kind)} failed when created: {type(exc).__name__}: {exc}",
            component=guard.describe(entry, kind),
        ) from exc
    return component, entry


def build_context(task: Task, registry: Registry | None = None, **overrides: Any) -> PlanningContext:
    """The planning context of a task, with the same overrides as `plan_task` (for tools
    that ask the planner's questions without running a search, e.g. `bench-graph`)."""
    return _context(task, registry, **overrides)[0]


def _context(
    task, registry=None, method=None, budget=None, seed=None, components=None, options=None, budget_clock="wall"
):
    if registry is None:
        from relotamp.plugin_manager import default_registry

        registry = default_registry()
    try:
        preset = resolve_preset(registry, task, method, components, options)
        built = {slot: _instantiate(registry, slot, getattr(preset, slot), preset) for slot in KINDS}
    except UnknownComponentError as exc:
        raise InputError(str(exc)) from None
    budget = task.planner.budget if budget is None else budget
    if not (math.isfinite(budget) and budget > 0):
        raise InputError(f"the budget must be positive and finite (seconds), got {budget}")
    if budget_clock not in CLOCKS:
        raise InputError(f"the budget clock must be one of {', '.join(CLOCKS)}, got {budget_clock!r}")
    run_clock = clock(budget_clock)
    seed = task.planner.seed if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"the seed must be a non-negative integer (the task schema's rule), got {seed!r}")
    ctx = PlanningContext(
        task=task,
        primitive=built["primitive"][0],
        transit_planner=built["transit_planner"][0],
        clearing=built["clearing"][0],
        prerelocation=built["optimizer"][0],
        deadline=run_clock.deadline(budget),
        clock=run_clock,
        component_entries={slot: entry for slot, (_, entry) in built.items() if entry is not None},
        seed=seed,
        params={
            "primitive_name": preset.primitive,
            "transit_planner_name": preset.transit_planner,
            "optimizer_name": preset.optimizer,
        },
    )
    return ctx, preset, built


def _check_records_kept(value: str) -> None:
    if value not in ("used", "all", "none"):
        raise InputError(f"optimizer_records must be 'used', 'all' or 'none', got {value!r}")


def search_stats(ctx: PlanningContext) -> SearchStats:
    """The context's statistics, frozen, phases in the order of `PHASES`."""
    data = ctx.stats.model_dump()
    order = {name: i for i, name in enumerate(PHASES)}
    data["phases"] = dict(sorted(data["phases"].items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0])))
    data["optimizers"] = dict(sorted(data["optimizers"].items()))
    return SearchStats(**data)


def assemble_plan(
    ctx: PlanningContext,
    actions: list,
    method: str,
    wall_time: float,
    cpu_time: float,
    components: dict[str, ComponentInfo] | None = None,
    parameters: dict[str, Any] | None = None,
    optimizer_records: RecordsKept = "used",
) -> Plan:
    """The plan file of a search's actions: metrics, search statistics and metadata.

    `optimizer_records`: which of the context's optimiser records the plan holds: those of
    the prerelocations its actions use (`used`, the default), every one (`all`) or none."""
    from relotamp.planner.records import used_records

    actions = list(actions)
    _check_records_kept(optimizer_records)
    if optimizer_records == "used":
        records = used_records(actions, ctx.optimizer_records)
    else:
        records = list(ctx.optimizer_records) if optimizer_records == "all" else []
    meta = PlanMeta(
        task_hash=task_hash(ctx.task),
        task_name=ctx.task.name,
        method=method,
        components=components or {},
        parameters=parameters or {},
        seed=ctx.seed,
        wall_time=wall_time,
        cpu_time=cpu_time,
        relotamp_version=__version__,
        optimizer_records=records,
        optimizer_records_kept=optimizer_records,
    )
    search = search_stats(ctx)
    return Plan(
        robot_start=pose2(ctx.start_state.robot), actions=actions, metrics=compute_metrics(actions, search), meta=meta
    )


def plan_task(
    task: Task,
    registry: Registry | None = None,
    method: str | None = None,
    budget: float | None = None,
    seed: int | None = None,
    components: dict[str, str | None] | None = None,
    options: dict[str, dict[str, Any]] | None = None,
    verify: bool = True,
    optimizer_records: RecordsKept = "used",
    budget_clock: str = "wall",
    progress: Callable[[SearchProgress], None] | None = None,
) -> PlanResult:
    """Plan `task`; raises `InputError` for bad method/component names or options.

    The plan holds the optimiser records of the prerelocations it uses; pass
    `optimizer_records="all"` for every call's record in the plan (large: thousands of
    records on 12 objects), or read them all in `result.context.optimizer_records`.  The
    verifier's time is the plan's `metrics.search.phases["verification"]`.  `progress` is
    called after every realised step with the run's `SearchProgress` (objects placed, the
    most placed, the search statistics)."""
    _check_records_kept(optimizer_records)
    wall0, cpu0 = time.monotonic(), time.process_time()
    ctx, preset, built = _context(task, registry, method, budget, seed, components, options, budget_clock)
    if progress is not None:
        progress_of(ctx).listeners.append(progress)
    others = ctx.component_entries.values()  # what the sequencer calls may be what failed
    with guard.component_call(built["sequencer"][1], "sequencer", "run()", others=others):
        outcome = built["sequencer"][0].run(ctx)
    actions = outcome.actions
    if outcome.success:  # within the budget: part of the planning time
        from relotamp.planner.refinement import refine_transits

        actions = refine_transits(ctx, actions)
    wall, cpu = time.monotonic() - wall0, time.process_time() - cpu0
    if not outcome.success:
        return PlanResult(False, None, outcome, None, preset, ctx)
    components = {
        slot: ComponentInfo(name=entry.name, version=entry.version) for slot, (_, entry) in built.items() if entry
    }
    plan = assemble_plan(ctx, actions, preset.id, wall, cpu, components, dict(preset.options), optimizer_records)
    report = None
    if verify:
        from relotamp.plan.verifier import verify_plan

        with ctx.stats.phase("verification"):
            report = verify_plan(task, plan)
        search = search_stats(ctx)
        plan = plan.model_copy(update={"metrics": plan.metrics.model_copy(update={"search": search})})
    ok = report is None or report.ok
    return PlanResult(ok, plan, outcome, report, preset, ctx)
