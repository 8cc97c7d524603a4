"""The plan file model, schema version 1.

A plan is an ordered list of actions; each holds its robot path as segments of
constant-curvature pieces (see `relotamp.geometry.segments`), plus the parameters of the
primitive that produced them (Dubins word and lengths, transit planner pieces), so that
the verifier and executors can re-create the exact path without the planner.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from relotamp.task.model import Pose2

PLAN_SCHEMA_VERSION = 1

ActionKind = Literal["transit", "push", "prerelocation", "obstacle_relocation"]
PUSH_KINDS = ("push", "prerelocation", "obstacle_relocation")


class _Model(BaseModel):
    model_config = ConfigDict(strict=True, frozen=True, extra="forbid")


class Piece(_Model):
    """Constant curvature (1/m, left positive) driven for `length` m in `gear` (+1/-1)."""

    curvature: float
    gear: Literal[1, -1]
    length: float = Field(ge=0)


class PathSegment(_Model):
    """A path produced by one primitive call, starting at robot pose `start`."""

    primitive: str = Field(description="component that produced it, e.g. 'dubins', 'hybrid-astar', 'straight'")
    word: str | None = Field(None, description="e.g. 'LSR' for Dubins; None for search-based transits")
    radius: float | None = Field(None, gt=0, description="turning radius used (m)")
    segment_lengths: list[float] | None = Field(None, description="Dubins segment lengths (m)")
    start: Pose2
    pieces: list[Piece]

    @property
    def length(self) -> float:
        return sum(p.length for p in self.pieces)


class Action(_Model):
    """One step: a transit (no contact) or a push of `object` on its face `face`."""

    kind: ActionKind
    object: str | None = None
    face: int | None = Field(None, ge=0, description="index of the object's face at the bumper")
    segments: list[PathSegment]
    object_before: Pose2 | None = None
    object_after: Pose2 | None = None
    note: str = ""

    @property
    def length(self) -> float:
        return sum(s.length for s in self.segments)


class PhaseTime(_Model):
    """Time spent in one phase of planning (`SearchStats.phases`), in seconds.

    `cpu_time` / `wall_time` are *exclusive*: a phase that runs inside another (a PT-graph
    build inside the forward check, an optimiser call inside a candidate queue's iteration)
    is charged to the innermost phase only, so the exclusive times of all phases never add
    up to more than the time they were measured in.  `*_inclusive` counts everything that
    ran inside the phase (the outermost entry only, when a phase is re-entered within
    itself).  CPU is `time.process_time()` of the planning process."""

    calls: int = 0
    cpu_time: float = 0.0
    wall_time: float = 0.0
    cpu_time_inclusive: float = 0.0
    wall_time_inclusive: float = 0.0


class OptimizerStats(_Model):
    """The calls of one prerelocation optimiser (`SearchStats.optimizers`, keyed by the
    name the optimiser reports, e.g. `drake-boss`, `sampled-best`).

    `memoised`: calls it answered entirely from its memo (every optimisation run of the
    call marked `memoised`, or the call itself); `statuses`: the number of calls per
    status (the record's `status`, or `success` for a success without one).  Times are of
    the whole call as the planner sees it (inclusive)."""

    calls: int = 0
    successes: int = 0
    failures: int = 0
    memoised: int = 0
    cpu_time: float = 0.0
    wall_time: float = 0.0
    statuses: dict[str, int] = Field(default_factory=dict)


#: the phases `SearchStats.phases` may hold, in the order the plan summary shows them
PHASES = (
    "graph",
    "candidates",
    "forward_check",
    "screens",
    "optimizer",
    "realize",
    "transit",
    "transit_refinement",
    "clearing",
    "verification",
)


class SearchStats(_Model):
    """Search effort: counts, and seconds spent in graph builds, transits and optimisers.

    `graph_time`, `transit_time` and `optimizer_time` are the wall time of those calls
    (kept for older readers); `phases` and `optimizers` (added later, absent from older
    plans) break the time down by phase, in CPU and wall time."""

    graph_builds: int = 0
    edges_evaluated: int = 0
    edges_reused: int = 0
    dfs_nodes: int = 0
    backtracks: int = 0
    backjumps: int = 0  # DFS jumps back past several levels to a culprit (dfs.backjump)
    transit_queries: int = 0
    transit_failures: int = 0
    transits_refined: int = 0  # transits of the found plan replaced by `TransitPlanner.refine`
    optimizer_calls: int = 0
    prerelocations_screened: int = 0  # problems skipped: goal pushing pose blocked (dfs.prerelocation_screens)
    prerelocation_memo_hits: int = 0  # problems answered by a remembered failure (dfs.prerelocation_screens)
    graph_time: float = 0.0
    transit_time: float = 0.0
    optimizer_time: float = 0.0
    phases: dict[str, PhaseTime] = Field(default_factory=dict)
    optimizers: dict[str, OptimizerStats] = Field(default_factory=dict)


class Metrics(_Model):
    pushing_length: float = Field(description="every push segment, relocations included (m)")
    path_length: float = Field(description="push + transit (m)")
    transit_length: float
    n_actions: int
    n_prerelocations: int
    n_obstacle_relocations: int
    search: SearchStats = Field(default_factory=SearchStats)


class ComponentInfo(_Model):
    name: str
    version: str


class PlanMeta(_Model):
    task_hash: str = Field(description="sha256 of the canonical task JSON")
    task_name: str = ""
    method: str
    components: dict[str, ComponentInfo] = Field(default_factory=dict)
    parameters: dict[str, Any] = Field(default_factory=dict)
    seed: int
    wall_time: float = Field(description="planning wall time (s)")
    cpu_time: float = Field(description="planning CPU time of the process (s)")
    relotamp_version: str
    optimizer_records: list[dict[str, Any]] = Field(
        default_factory=list,
        description="optimiser call records: those of the prerelocations the plan uses "
        "(optimizer_records_kept 'used'), or every call ('all', and in plans of older versions)",
    )
    optimizer_records_kept: Literal["all", "used", "none"] = Field(
        "all", description="which optimiser records the plan holds; 'all' in plans of older versions"
    )


class Plan(_Model):
    version: Literal[1] = PLAN_SCHEMA_VERSION
    robot_start: Pose2
    actions: list[Action]
    metrics: Metrics
    meta: PlanMeta


def compute_metrics(actions: list[Action], search: SearchStats | None = None) -> Metrics:
    """Lengths and counts of a list of actions (the one place they are summed)."""
    push = sum(a.length for a in actions if a.kind in PUSH_KINDS)
    transit = sum(a.length for a in actions if a.kind == "transit")
    return Metrics(
        pushing_length=push,
        path_length=push + transit,
        transit_length=transit,
        n_actions=len(actions),
        n_prerelocations=sum(a.kind == "prerelocation" for a in actions),
        n_obstacle_relocations=sum(a.kind == "obstacle_relocation" for a in actions),
        search=search or SearchStats(),
    )


def task_hash(task) -> str:
    """Stable hash of the problem a task poses (room, robot, objects, goals, assignment).

    The name and the planner settings are left out, so a plan stays valid for the same
    problem planned with another budget or seed; so are the robot's driving limits
    (`Robot.DRIVING_FIELDS`: speeds, acceleration, steering limit and rate), which time and
    track a plan but do not change it, so plans made before those fields existed still
    match their task.  The room's newer fields (boundary, map, obstacles) count only when
    given."""
    from relotamp.task.model import Robot

    exclude = {"name": True, "planner": True, "robot": set(Robot.DRIVING_FIELDS)}
    data = task.model_dump(mode="json", exclude=exclude)
    data["assignment"] = task.resolved_assignment()
    # fields newer than the hash: left out at their defaults, so that older tasks keep
    # their hash; a map stands for its content (image and settings), not its file name
    ws = data["workspace"]
    for key in ("boundary", "map"):
        if ws.get(key) is None:
            ws.pop(key, None)
    if task.workspace.occupancy is not None:
        ws["map"] = task.workspace.occupancy.digest
    if not data.get("obstacles"):
        data.pop("obstacles", None)
    return canonical_digest(data)


def plan_hash(plan: Plan) -> str:
    """Stable hash of what the car is asked to drive (robot start and actions), so that a
    run's record can name its plan without the plan's meta (timings, search figures)."""
    return canonical_digest(plan.model_dump(mode="json", include={"robot_start", "actions"}))


def canonical_digest(data) -> str:
    """sha256 of JSON data with sorted keys and no spaces: the same data, the same digest."""
    import hashlib
    import json

    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode("utf-8")).hexdigest()


def second_push(plan: Plan, index: int) -> int | None:
    """The action that finishes the prerelocation at action `index` (its P2): the first
    later push-kind action of the same object; None when there is none."""
    obj = plan.actions[index].object
    for j in range(index + 1, len(plan.actions)):
        later = plan.actions[j]
        if later.kind in PUSH_KINDS and later.object == obj:
            return j
    return None
