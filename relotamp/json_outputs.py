"""The documents that `--json` prints, as pydantic models: one place builds each document
(the CLI and the Python API both use it) and the committed JSON Schemas under `schemas/`
are generated from the same models, so a script can rely on their shape."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

#: the version of every `--json` document; bumped when a field changes meaning or goes away
JSON_OUTPUT_VERSION = 1


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ViolationDoc(_Doc):
    """One broken rule of a plan (see docs/plan-files.md for the rule codes)."""

    rule: str
    message: str
    place: str = Field(description="'plan' or 'action N, segment K, s=… m, at (x, y)'")
    action: int | None = None
    segment: int | None = None
    s: float | None = None
    x: float | None = None
    y: float | None = None
    count: int = 1
    unit: str = "samples"
    objects: list[str] = Field(default_factory=list)


class VerifyDoc(_Doc):
    """The verifier's verdict on a plan (`relotamp verify --json`, and inside the plan summary)."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    ok: bool
    summary: str
    task: str | None = Field(None, description="the task source as given")
    plan: str | None = Field(None, description="the plan file as given")
    n_actions: int
    n_objects: int
    n_samples: int
    path_length: float = Field(description="m")
    pushing_length: float = Field(description="m")
    spacing: float = Field(description="largest travel between checked samples (m)")
    elapsed: float = Field(description="verification time (s)")
    violations: list[ViolationDoc]


class PlanMetricsDoc(_Doc):
    pushing_length: float = Field(description="m")
    path_length: float = Field(description="m")
    transit_length: float = Field(description="m")
    n_actions: int
    n_prerelocations: int
    n_obstacle_relocations: int
    wall_time: float = Field(description="planning wall time (s)")
    cpu_time: float = Field(description="planning CPU time (s)")


class PlanSummaryDoc(_Doc):
    """What `relotamp plan --json` prints: the outcome, the plan's figures, the files written."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    status: Literal["verified", "no_plan", "rejected"] = Field(
        description="verified: a plan the verifier accepts; no_plan: the search found none; "
        "rejected: the planner returned a plan the verifier rejects (a bug)"
    )
    message: str
    task: str | None = Field(None, description="the task source as given")
    task_name: str
    method: str = Field(description="the preset's versioned id, e.g. relopush-b-v1")
    seed: int
    budget: float | None = Field(None, description="s; None: the task file's")
    metrics: PlanMetricsDoc | None = None
    search: dict[str, Any] = Field(default_factory=dict, description="search statistics (plan-files.md)")
    verification: VerifyDoc | None = None
    outputs: dict[str, str] = Field(default_factory=dict, description="what was written: plan, trajectory, html, …")


class TaskSummaryDoc(_Doc):
    source: str
    valid: bool
    error: str | None = Field(None, description="why the task is invalid (file, line, field)")
    name: str | None = None
    n_objects: int | None = None
    workspace: list[float] | None = Field(None, description="[width, height] (m)")
    method: str | None = None
    budget: float | None = None
    seed: int | None = None
    warnings: list[str] = Field(default_factory=list)


class ValidateDoc(_Doc):
    """`relotamp validate --json`: one entry per task source, in the order given."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    valid: int
    invalid: int
    tasks: list[TaskSummaryDoc]


class MethodDoc(_Doc):
    name: str
    id: str
    latest: bool = Field(description="false for an older version kept to re-plan a recorded id")
    sequencer: str
    optimizer: str | None
    transit_planner: str
    clearing: str | None
    primitive: str
    description: str
    options: dict[str, dict[str, Any]]


class MethodsDoc(_Doc):
    """`relotamp methods --json`."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    methods: list[MethodDoc]


class ComponentDoc(_Doc):
    kind: str
    name: str
    plugin: str
    distribution: str
    plugin_version: str
    description: str


class PluginsDoc(_Doc):
    """`relotamp plugins --json`."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    components: list[ComponentDoc]
    failures: list[str] = Field(default_factory=list, description="plugins that failed to load, and why")


class ScenarioDoc(_Doc):
    name: str
    n_objects: int
    n_instances: int
    description: str


class ScenariosDoc(_Doc):
    """`relotamp scenarios --json`."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    scenarios: list[ScenarioDoc]


class ExecutedRunDoc(_Doc):
    """An executed run (`simulate --run RUN.jsonl`) beside the simulation: how it ended and,
    for the objects the record observed (an `--object-feedback` run), where they ended and
    their errors to their goals, measured as the simulation's (same tolerances)."""

    record: str
    outcome: str
    reason: str
    message: str
    cross_track_max: float | None
    cross_track_median: float | None
    replans: int
    duration: float = Field(description="seconds from the motion's start to the last car pose")
    car_final_pose: tuple[float, float, float]
    final_poses: dict[str, tuple[float, float, float]] = Field(description="observed objects only")
    position_errors: dict[str, float]
    heading_errors: dict[str, float]
    within_tolerance: dict[str, bool]


class SimulateDoc(_Doc):
    """`relotamp simulate --json`: a `SimulationReport` (docs/simulation.md says what each
    figure means) with the inputs it came from.  NaN figures (not measured) are null."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    task: str
    plan: str
    simulator: str
    options: dict[str, Any]
    success: bool
    final_poses: dict[str, tuple[float, float, float]]
    position_errors: dict[str, float | None]
    heading_errors: dict[str, float | None]
    message: str
    extra: dict[str, Any]
    within_tolerance: dict[str, bool]
    position_tol: float | None
    heading_tol: float | None
    max_slip: dict[str, tuple[float | None, float | None]]
    slips: list[dict[str, Any]] = Field(description="each: object, action, time, distance, angle")
    contacts: list[dict[str, Any]] = Field(description="each: a, b, start, end, action, peak force, planned clearance")
    tipped: list[str]
    max_cross_track_error: float | None
    tracking_finished: bool
    sim_time: float | None
    plan_duration: float | None
    wall_time: float | None
    cpu_time: float | None
    real_time_factor: float | None
    cpu_real_time_factor: float | None
    failure_causes: list[str]
    executed: ExecutedRunDoc | None = Field(None, description="the executed run of --run, when given")


class ExecuteDoc(_Doc):
    """`relotamp execute --json`: how the run ended (`ExecutionReport`, docs/execution.md)."""

    version: Literal[1] = JSON_OUTPUT_VERSION
    task: str
    plan: str
    outcome: Literal["completed", "stopped", "refused", "dry-run"]
    reason: str
    message: str
    time: float
    action: int | None
    plan_index: int
    pose: tuple[float, float, float] | None
    commands_sent: int
    cross_track_median: float
    cross_track_max: float
    command_interval_p99: float
    replans: int
    object_poses: dict[str, tuple[float, float, float]]
    record: str | None = Field(None, description="the --record file, when one was written")


#: schema name -> model; `relotamp schema NAME` prints one, `--write` writes schemas/NAME.schema.json
OUTPUT_MODELS: dict[str, type[BaseModel]] = {
    "plan-summary": PlanSummaryDoc,
    "verify-result": VerifyDoc,
    "validate-result": ValidateDoc,
    "methods": MethodsDoc,
    "plugins": PluginsDoc,
    "scenarios": ScenariosDoc,
    "simulate-result": SimulateDoc,
    "execute-result": ExecuteDoc,
}


def _fields(model: type[BaseModel], source: Any, **given: Any) -> BaseModel:
    """`model` filled from the attributes of `source` with the same names (and `given`)."""
    data = {name: getattr(source, name) for name in model.model_fields if name not in given and hasattr(source, name)}
    return model(**data, **given)


def verify_doc(report: Any, task: str | None = None, plan: str | None = None) -> VerifyDoc:
    """A `VerificationReport` as a document."""
    violations = [_fields(ViolationDoc, v, place=v.place(), objects=list(v.objects)) for v in report.violations]
    return _fields(VerifyDoc, report, summary=report.summary(), task=task, plan=plan, violations=violations)


def plan_summary_doc(
    result: Any,
    task: Any,
    source: str | None = None,
    budget: float | None = None,
    outputs: dict[str, str] | None = None,
) -> PlanSummaryDoc:
    """A `PlanResult` (planner.plan_task's) as a document."""
    plan = result.plan
    if result.success:
        status = "verified"
    elif plan is not None and result.verification is not None:
        status = "rejected"
    else:
        status = "no_plan"
    metrics = None
    search: dict[str, Any] = {}
    if plan is not None:
        m = plan.metrics
        metrics = _fields(PlanMetricsDoc, m, wall_time=plan.meta.wall_time, cpu_time=plan.meta.cpu_time)
        search = m.search.model_dump(mode="json")
    else:
        from relotamp.planner.planner import search_stats

        search = search_stats(result.context).model_dump(mode="json")
    return PlanSummaryDoc(
        status=status,
        message=result.message,
        task=source,
        task_name=task.name or "",
        method=result.preset.id,
        seed=result.context.seed,
        budget=budget,
        metrics=metrics,
        search=search,
        verification=verify_doc(result.verification, source) if result.verification is not None else None,
        outputs=dict(outputs or {}),
    )


def task_summary_doc(source: str, task: Any | None, error: str | None, notes: list[str]) -> TaskSummaryDoc:
    """One task of `validate --json`: its summary, or why it is invalid."""
    if task is None:
        return TaskSummaryDoc(source=source, valid=False, error=error, warnings=notes)
    return TaskSummaryDoc(
        source=source,
        valid=True,
        name=task.name or None,
        n_objects=len(task.objects),
        workspace=[task.workspace.width, task.workspace.height],
        method=task.planner.method,
        budget=task.planner.budget,
        seed=task.planner.seed,
        warnings=notes,
    )


def methods_doc(registry: Any) -> MethodsDoc:
    """Every method preset of `registry`, the latest versions first (as `relotamp methods` lists them)."""
    latest, older = [], []
    names = registry.names("method")
    for name in names:
        p = registry.create("method", name)
        if name == p.id and p.name in names:  # a version id: the latest's alias, or an older one
            if registry.create("method", p.name).id != p.id:
                older.append(p)
            continue
        latest.append((name, p))
    docs = [_method(name, p, True) for name, p in latest] + [_method(p.id, p, False) for p in older]
    return MethodsDoc(methods=docs)


def _method(name: str, p: Any, is_latest: bool) -> MethodDoc:
    options = {k: dict(v) for k, v in p.options.items()}
    return _fields(MethodDoc, p, name=name, id=p.id, latest=is_latest, options=options)


def plugins_doc(loaded: Any, kind: str | None = None) -> PluginsDoc:
    """The components of a `LoadedPlugins` (only `kind`'s when given)."""
    components = [
        _fields(ComponentDoc, e, plugin_version=e.version) for e in loaded.registry if kind is None or e.kind == kind
    ]
    return PluginsDoc(components=components, failures=[str(f) for f in loaded.failures])


def scenarios_doc(scenarios: list[Any]) -> ScenariosDoc:
    return ScenariosDoc(scenarios=[_fields(ScenarioDoc, s) for s in scenarios])


def simulate_doc(
    report: Any, task: str, plan: str, simulator: str, options: dict[str, Any], executed: Any = None
) -> SimulateDoc:
    """A `SimulationReport` as a document; `executed` an `ExecutedRunDoc` (`executed_doc`)."""
    return SimulateDoc(
        task=task, plan=plan, simulator=simulator, options=options, executed=executed, **report.to_dict()
    )


def executed_doc(run: Any, errors: Any) -> ExecutedRunDoc:
    """An `ExecutedRun` and its `ObjectErrors` (`relotamp.run_record`) as a document."""
    import math

    def finite(v: float) -> float | None:
        return v if math.isfinite(v) else None

    return ExecutedRunDoc(
        record=str(run.path),
        outcome=run.outcome,
        reason=run.reason,
        message=run.message,
        cross_track_max=finite(run.cross_track_max),
        cross_track_median=finite(run.cross_track_median),
        replans=run.replans,
        duration=run.duration,
        car_final_pose=run.final_car,
        final_poses=errors.final_poses,
        position_errors=errors.position_errors,
        heading_errors=errors.heading_errors,
        within_tolerance=errors.within_tolerance,
    )


def execute_doc(report: Any, task: str, plan: str, record: str | None) -> ExecuteDoc:
    """An `ExecutionReport` as a document."""
    return _fields(ExecuteDoc, report, task=task, plan=plan, record=record)
