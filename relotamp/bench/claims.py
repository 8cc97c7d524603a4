"""The paper's prerelocation claims, measured on the edges a real plan meets.

Each instance is planned with `relopush-boss`; the planner decides which pushes are
infeasible and asks its optimiser for a prerelocation.  Here that optimiser is a
`RecordingOptimizer`: it answers with drake-boss (so the plan is the plain relopush-boss
plan) and, for every distinct problem it is asked, also solves the same (ctx, state,
problem) with `sampled-best` (B, ReloPush-B's rule) and `drake-bo` (BO, the uninformed
start), each with the same time share BOSS had.  The time they take is added back to the
planner's deadline, so the search sees the budget it would have without them.

Per edge it records the three costs (or why each failed), (BOSS − B)/B, every BOSS seed's
excess over its optimum against the theorem's bound L(S1) + L(S2), and whether BO ended in
a worse minimum than BOSS (`summarise` aggregates them).
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from relotamp.errors import InputError
from relotamp.interfaces import PrerelocationOptimizer, PrerelocationProblem, PrerelocationResult
from relotamp.interfaces.state import WorldState
from relotamp.planner.context import PlanningContext

METHOD = "relopush-boss"
BOSS, B, BO = "drake-boss", "sampled-best", "drake-bo"
#: the seed-kind suffix of drake-boss's virtual seeds (no construction, no theorem bound)
VIRTUAL = "-virtual"
#: two costs closer than this (m) are equal: BOSS "≤ B" means not worse by more than this
TOL = 1e-3
QUANTILES = (0.0, 0.1, 0.5, 0.9, 1.0)


def _num(x: Any) -> float | None:
    """A JSON-safe float, None for missing, inf or NaN."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if np.isfinite(x) else None


def _pose(x: Any) -> list[float] | None:
    return None if x is None else [float(v) for v in np.asarray(x, dtype=float).ravel()]


def _answer(result: PrerelocationResult, wall: float, cpu: float) -> dict[str, Any]:
    """One optimiser's answer to one problem (cost or reason, pose, times)."""
    return {
        "success": bool(result.success),
        "cost": _num(result.cost) if result.success else None,
        "reason": "" if result.success else result.reason,
        "o_pre": _pose(result.o_pre) if result.success else None,
        "departure_face": int(result.departure_face) if result.success else None,
        "wall_time": wall,
        "cpu_time": cpu,
    }


def seed_rows(runs: Any) -> list[dict[str, Any]]:
    """The BOSS seeds of one problem: seed cost, optimum, excess and the theorem's bound.
    Read defensively: fields an optimiser version does not record are None."""
    rows = []
    for run in runs if isinstance(runs, list) else []:
        if not isinstance(run, dict):
            continue
        seed_cost, optimum = _num(run.get("seed_cost")), _num(run.get("optimum_cost"))
        excess = _num(run.get("seed_excess"))
        if excess is None and seed_cost is not None and optimum is not None:
            excess = seed_cost - optimum
        bound = _num(run.get("theorem_bound"))
        arc, rotation = _num(run.get("seed_arc")), _num(run.get("rotation_lower_bound"))
        # a virtual seed (a construction with a negative straight) has no theorem bound
        virtual = str(run.get("seed") or "").endswith(VIRTUAL)
        rows.append(
            {
                "seed": run.get("seed"),
                "virtual": virtual,
                "departure_face": run.get("departure_face"),
                "status": run.get("status"),
                "verified": run.get("verified"),
                "verified_cost": _num(run.get("verified_cost")),
                "seed_cost": seed_cost,
                "optimum_cost": optimum,
                "excess": excess,
                "theorem_bound": bound,
                "within_bound": None if excess is None or bound is None else bool(excess <= bound + 1e-9),
                "seed_arc": arc,
                "rotation_lower_bound": rotation,
                # the bound holds when the seed's arc turns the short way (its arc is ρΔ)
                "theorem_applies": None if virtual or arc is None or rotation is None else bool(arc <= rotation + 1e-6),
                "seed_pose": run.get("seed_pose"),
                "optimum_pose": run.get("optimum_pose"),
                "wall_time": _num(run.get("wall_time")),
            }
        )
    return rows


def compare(b: dict[str, Any], boss: dict[str, Any], bo: dict[str, Any]) -> dict[str, Any]:
    """The edge's verdicts: (BOSS − B)/B, and whether BO is trapped in a worse minimum
    (costlier by more than TOL, or failed where BOSS succeeded)."""
    gap = None
    if b["success"] and boss["success"] and b["cost"] and b["cost"] > 0:
        gap = (boss["cost"] - b["cost"]) / b["cost"]
    trapped = None
    if boss["success"]:
        trapped = (not bo["success"]) or bo["cost"] > boss["cost"] + TOL
    return {"rel_gap": gap, "bo_trapped": trapped}


#: why BOSS did worse than B (or failed where B succeeded), judged on B's departure face
CAUSES = {
    "no-seed": "no BOSS construction on B's departure face (a straight would be negative; its virtual seeds fell short)",
    "not-optimised": "BOSS's seeds on B's face too far from feasible, not optimised",
    "rejected": "BOSS's optima on B's face rejected by the exact check",
    "iteration-limit": "BOSS's best verified point on B's face costlier than B, its descent cut by the iteration cap",
    "other-minimum": "BOSS's verified optimum on B's face costlier than B (another local minimum)",
    "other": "other (e.g. the time share ran out)",
}


def diagnose(edge: dict[str, Any]) -> str | None:
    """A key of CAUSES when B succeeded and BOSS failed or is costlier by more than TOL,
    else None.  Read from the seed records of B's departure face alone."""
    b, boss = edge["b"], edge["boss"]
    if not b["success"] or (boss["success"] and boss["cost"] <= b["cost"] + TOL):
        return None
    runs = [s for s in edge.get("seeds", []) if s.get("departure_face") == b["departure_face"]]
    if not any(not s.get("virtual") for s in runs):
        return "no-seed"
    ran = [s for s in runs if not str(s.get("status") or "").startswith("not run")]
    if not ran:
        return "not-optimised"
    verified = [s for s in ran if s.get("verified")]
    if not verified:
        return "rejected"
    best = min(verified, key=lambda s: s.get("verified_cost") or s.get("optimum_cost") or np.inf)
    if (best.get("verified_cost") or best.get("optimum_cost") or np.inf) <= b["cost"] + TOL:
        return "other"
    return "iteration-limit" if best.get("status") == "kIterationLimit" else "other-minimum"


class RecordingOptimizer(PrerelocationOptimizer):
    """drake-boss for the planner; B and BO solve the same problems on the side.

    Every distinct (state, object, faces) problem gives one edge record in `edges`; a
    problem asked again (the search revisits a state) is answered by BOSS alone and
    counted in `repeats`.  `overhead` is the wall time spent on B and BO, which is also
    added to the planner's deadline."""

    def __init__(self, boss: PrerelocationOptimizer, sampled: PrerelocationOptimizer, bo: PrerelocationOptimizer):
        self.boss, self.sampled, self.bo = boss, sampled, bo
        self.edges: list[dict[str, Any]] = []
        self.repeats = 0
        self.overhead = 0.0
        self._seen: set[bytes] = set()

    @staticmethod
    def _timed(opt: PrerelocationOptimizer, ctx, state, problem, deadline):
        w, c = time.monotonic(), time.process_time()
        result = opt.solve(ctx, state, problem, deadline)
        return result, time.monotonic() - w, time.process_time() - c

    def solve(
        self, ctx: PlanningContext, state: WorldState, problem: PrerelocationProblem, deadline: float
    ) -> PrerelocationResult:
        t0 = time.monotonic()
        share = deadline - t0  # what BOSS was given; B and BO get the same
        boss, w_boss, c_boss = self._timed(self.boss, ctx, state, problem, deadline)
        key = state.key() + bytes(str((problem.obj, problem.start_face, problem.goal_face)), "ascii")
        if key in self._seen:
            self.repeats += 1
            return boss
        self._seen.add(key)
        t1 = time.monotonic()
        b, w_b, c_b = self._timed(self.sampled, ctx, state, problem, time.monotonic() + share)
        bo, w_bo, c_bo = self._timed(self.bo, ctx, state, problem, time.monotonic() + share)
        extra = time.monotonic() - t1
        self.overhead += extra
        ctx.deadline += extra  # the search keeps the budget it would have had without B and BO
        answers = {
            "b": _answer(b, w_b, c_b),
            "boss": _answer(boss, w_boss, c_boss),
            "bo": _answer(bo, w_bo, c_bo),
        }
        self.edges.append(
            {
                "record": "edge",
                "object": ctx.names[problem.obj],
                "start_face": int(problem.start_face),
                "goal_face": int(problem.goal_face),
                "state": hashlib.sha1(state.key()).hexdigest()[:12],
                "n_arranged": int(sum(state.arranged)),
                **answers,
                **compare(answers["b"], answers["boss"], answers["bo"]),
                "seeds": seed_rows(boss.stats.get("runs")),
                "faces_without_seed": list(boss.stats.get("faces_without_seed") or []),
                "bo_runs": seed_rows(bo.stats.get("runs")),
            }
        )
        return boss


def recording_registry(base, task):
    """A copy of `base` whose drake-boss builds a `RecordingOptimizer` (with the options the
    task and preset give drake-boss), and a list that receives the optimiser it builds.
    B gets sampled-best's options; BO gets drake-boss's options (same solver and limits)
    with drake-bo's on top."""
    from relotamp.planner.planner import resolve_preset
    from relotamp.registry import Registry

    preset = resolve_preset(base, task, METHOD, {"optimizer": BOSS})
    entry = base.get("optimizer", BOSS)

    def create(name: str, opts: dict[str, Any]):
        try:
            return base.create("optimizer", name, **opts)
        except (TypeError, ValueError) as exc:
            raise InputError(f"optimizer '{name}' rejected its options {opts}: {exc}") from None

    built: list[RecordingOptimizer] = []

    def factory(**opts: Any) -> RecordingOptimizer:
        bo_opts = {k: v for k, v in opts.items() if k != "seeding"} | preset.options.get(BO, {})
        rec = RecordingOptimizer(entry.create(**opts), create(B, preset.options.get(B, {})), create(BO, bo_opts))
        built.append(rec)
        return rec

    reg = Registry()
    for e in base:
        reg.add(dataclasses.replace(e, factory=factory) if (e.kind, e.name) == ("optimizer", BOSS) else e)
    return reg, built


def run_instance(source: str, budget: float, seed: int) -> dict[str, Any]:
    """Plan one instance with the recording optimiser; never raises.  Returns the
    instance record with its edge records under "edges"."""
    from relotamp.planner.planner import plan_task
    from relotamp.plugin_manager import default_registry
    from relotamp.task.loader import load_task

    record: dict[str, Any] = {"record": "instance", "instance": source, "budget": budget, "seed": seed}
    w0, c0 = time.monotonic(), time.process_time()
    try:
        task = load_task(source)
        reg, built = recording_registry(default_registry(), task)
        result = plan_task(task, registry=reg, method=METHOD, budget=budget, seed=seed, components={"optimizer": BOSS})
    except Exception as exc:  # noqa: BLE001 - one bad instance must not stop the benchmark
        record.update(
            status="crash",
            message=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(limit=5),
            wall_time=time.monotonic() - w0,
            edges=[],
        )
        return record
    rec = built[0] if built else None
    overhead = rec.overhead if rec else 0.0
    record.update(
        status="success" if result.success else ("rejected" if result.plan is not None else "no_plan"),
        message="" if result.success else result.message,
        pushing_length=result.plan.metrics.pushing_length if result.success else None,
        n_prerelocations=result.plan.metrics.n_prerelocations if result.success else None,
        optimizer_calls=result.context.stats.optimizer_calls,
        repeats=rec.repeats if rec else 0,
        overhead_time=overhead,
        planning_time=time.monotonic() - w0 - overhead,
        wall_time=time.monotonic() - w0,
        cpu_time=time.process_time() - c0,
    )
    edges = rec.edges if rec else []
    for e in edges:
        e["instance"] = source
    record["n_edges"] = len(edges)
    record["edges"] = edges
    record["plan"] = result.plan
    return record


def expand_sources(specs: list[str], instances: range) -> list[str]:
    """Task sources: `FILE.txt#N` as given, anything else (a multi-task file, a folder, a
    task file, a scenario name) through the benchmark's `sources_for`."""
    from relotamp.bench.planning import sources_for
    from relotamp.task.loader import source_scheme, split_source

    out = []
    for spec in specs:
        if "#" in spec:
            path, _ = split_source(spec)  # a clear error for a bad index
            if not path.exists() and source_scheme(str(path)) is None:
                raise InputError(f"{spec}: no such file (give FILE.txt#N or scenario:NAME#N)")
            out.append(spec)
        else:
            out += sources_for(spec, instances)
    return out


def _job(job: tuple[str, float, int]) -> dict[str, Any]:
    record = run_instance(*job)
    record.pop("plan", None)  # plans stay in the worker (and out of the JSONL)
    return record


def run_claims(sources: list[str], budget: float, seed: int, jobs: int = 1) -> Iterator[dict[str, Any]]:
    """One instance record (with its edges) per source; with `jobs` > 1 in worker
    processes, in completion order."""
    from relotamp.bench.planning import run_pool

    yield from run_pool(_job, [(s, budget, seed) for s in sources], jobs)


# --- the summary ----------------------------------------------------------------------------


@dataclass
class ClaimsSummary:
    """What the table shows; every number is recomputable from the edge records."""

    instances: int
    planned: int
    edges: int
    verified: dict[str, int]  # edges each optimiser ("b", "boss", "bo") answered
    both: int  # edges where B and BOSS both found a verified answer
    boss_le_b: int  # BOSS ≤ B + TOL
    boss_lt_b: int  # BOSS < B − TOL
    gap_quantiles: tuple[float, ...]  # (BOSS − B)/B at QUANTILES, over `both`
    only_b: int
    only_boss: int
    neither: int
    seeds: int  # BOSS seeds (constructions, not virtual) whose optimum the exact check accepted
    above_rotation: int  # ... whose optimum costs at least the rotation's arc ρΔ (Theorem IV.1)
    long_way: int  # ... whose arc turns the long way round (the bound does not apply)
    seeds_short: int  # ... whose arc turns the short way (the theorem's case)
    seeds_within: int  # ... of these, excess ≤ the theorem's bound
    median_excess_ratio: float  # excess / bound over those with bound > 0
    boss_solved: int
    bo_trapped: int
    bo_better: int  # BO cheaper than BOSS by more than TOL, both verified
    bo_only: int  # BO verified, BOSS not
    worse_causes: dict[str, int]  # CAUSES of BOSS > B + TOL (both verified)
    only_b_causes: dict[str, int]  # CAUSES of B verified, BOSS not
    median_time: dict[str, float]  # wall s per optimiser
    median_cpu: dict[str, float]
    virtual_seeds: int = 0  # virtual BOSS seeds whose optimum the exact check accepted
    #: CPU s per edge, the total over the edges: B builds its tables once per object and
    #: state and answers that object's other problems from them, so its median is a lookup
    mean_cpu: dict[str, float] = dataclasses.field(default_factory=dict)


def _count(causes) -> dict[str, int]:
    counts: dict[str, int] = {}
    for c in causes:
        if c is not None:
            counts[c] = counts.get(c, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else float("nan")


def summarise(edges: list[dict[str, Any]], instances: list[dict[str, Any]] | None = None) -> ClaimsSummary:
    """Aggregate edge records (and, for the instance counts, instance records)."""
    instances = instances or []
    both = [e for e in edges if e["b"]["success"] and e["boss"]["success"]]
    gaps = np.array([e["rel_gap"] for e in both if e["rel_gap"] is not None], dtype=float)
    verified_seeds = [s for e in edges for s in e["seeds"] if s.get("verified") and s.get("excess") is not None]
    seeds = [s for s in verified_seeds if not s.get("virtual")]
    short = [s for s in seeds if s.get("theorem_applies")]
    ratios = [s["excess"] / s["theorem_bound"] for s in short if (s.get("theorem_bound") or 0) > 0]
    boss_ok = [e for e in edges if e["boss"]["success"]]
    bo_better = [e for e in boss_ok if e["bo"]["success"] and e["bo"]["cost"] < e["boss"]["cost"] - TOL]
    return ClaimsSummary(
        instances=len(instances),
        planned=sum(r.get("status") == "success" for r in instances),
        edges=len(edges),
        verified={k: sum(e[k]["success"] for e in edges) for k in ("b", "boss", "bo")},
        both=len(both),
        boss_le_b=sum(e["boss"]["cost"] <= e["b"]["cost"] + TOL for e in both),
        boss_lt_b=sum(e["boss"]["cost"] < e["b"]["cost"] - TOL for e in both),
        gap_quantiles=tuple(float(np.quantile(gaps, q)) for q in QUANTILES) if len(gaps) else (),
        only_b=sum(e["b"]["success"] and not e["boss"]["success"] for e in edges),
        only_boss=sum(e["boss"]["success"] and not e["b"]["success"] for e in edges),
        neither=sum(not e["b"]["success"] and not e["boss"]["success"] for e in edges),
        seeds=len(seeds),
        long_way=sum(s.get("theorem_applies") is False for s in seeds),
        seeds_short=len(short),
        seeds_within=sum(bool(s["within_bound"]) for s in short),
        median_excess_ratio=_median(ratios),
        above_rotation=sum(
            (s.get("verified_cost") or s["optimum_cost"]) >= s["rotation_lower_bound"] - 1e-9
            for s in seeds
            if s.get("rotation_lower_bound") is not None and s.get("optimum_cost") is not None
        ),
        boss_solved=len(boss_ok),
        bo_trapped=sum(bool(e["bo_trapped"]) for e in boss_ok),
        bo_better=len(bo_better),
        bo_only=sum(e["bo"]["success"] and not e["boss"]["success"] for e in edges),
        worse_causes=_count(diagnose(e) for e in both),
        only_b_causes=_count(diagnose(e) for e in edges if e["b"]["success"] and not e["boss"]["success"]),
        median_time={k: _median([e[k]["wall_time"] for e in edges]) for k in ("b", "boss", "bo")},
        median_cpu={k: _median([e[k]["cpu_time"] for e in edges]) for k in ("b", "boss", "bo")},
        virtual_seeds=sum(bool(s.get("virtual")) for s in verified_seeds),
        mean_cpu={
            k: float(np.mean([e[k]["cpu_time"] for e in edges])) if edges else float("nan") for k in ("b", "boss", "bo")
        },
    )


def _pct(n: int, d: int) -> str:
    return f"{n}/{d} ({100 * n / d:.1f} %)" if d else f"{n}/0"


def summary_rows(s: ClaimsSummary) -> list[tuple[str, str]]:
    """(quantity, value) rows of the summary table."""
    q = ", ".join(f"{100 * v:+.1f} %" for v in s.gap_quantiles) if s.gap_quantiles else "-"
    times = " · ".join(
        f"{k.upper()} {1e3 * s.median_time[k]:.1f} ms ({1e3 * s.median_cpu[k]:.1f} CPU)" for k in ("b", "boss", "bo")
    )
    return (
        [
            ("instances planned (verified)", _pct(s.planned, s.instances)),
            ("infeasible edges (distinct problems)", str(s.edges)),
            ("verified answers  B · BOSS · BO", " · ".join(str(s.verified[k]) for k in ("b", "boss", "bo"))),
            ("B and BOSS both verified", str(s.both)),
            (f"BOSS ≤ B (within {TOL * 1e3:g} mm)", _pct(s.boss_le_b, s.both)),
            (f"BOSS < B (by more than {TOL * 1e3:g} mm)", _pct(s.boss_lt_b, s.both)),
            ("(BOSS − B)/B  min · 10 % · median · 90 % · max", q),
            ("only B verified", str(s.only_b)),
            ("only BOSS verified", str(s.only_boss)),
            ("neither verified", str(s.neither)),
            ("BOSS seeds with a verified optimum", str(s.seeds)),
            ("virtual seeds with a verified optimum (no bound)", str(s.virtual_seeds)),
            ("  optimum ≥ rotation arc ρΔ (Thm IV.1)", _pct(s.above_rotation, s.seeds)),
            ("  arc the long way round (bound n/a)", str(s.long_way)),
            ("  short way: excess ≤ L(S1)+L(S2)", _pct(s.seeds_within, s.seeds_short)),
            ("  short way: median excess / bound", f"{s.median_excess_ratio:.3f}"),
            ("BO trapped (worse than BOSS, or failed)", _pct(s.bo_trapped, s.boss_solved)),
            (f"BO < BOSS (by more than {TOL * 1e3:g} mm)", _pct(s.bo_better, s.boss_solved)),
            ("only BO verified (not BOSS)", str(s.bo_only)),
            ("median solve time per edge", times),
            (
                "mean CPU per edge (amortised)",
                " · ".join(f"{k.upper()} {1e3 * s.mean_cpu[k]:.1f} ms" for k in ("b", "boss", "bo")),
            ),
        ]
        + [(f"BOSS > B because: {k}", str(n)) for k, n in s.worse_causes.items()]
        + [(f"only B verified because: {k}", str(n)) for k, n in s.only_b_causes.items()]
    )
