"""Per scenario × method statistics of benchmark records: the one place they are computed.

Used by `relotamp report` (tables, CSV, plots) and by the `bench-plan` table, so every
output agrees.  Success means the verifier accepted the plan; times and lengths are over
successes only; "common" restricts them to the instances (instance, seed) that every
method of the scenario solved, which is the fair way to compare plan quality.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from relotamp.bench.ledger_read import STATUSES
from relotamp.bench.stats import MeanSd, Quartiles, mean_sd, quartiles, wilson_interval

PAPER_METHODS = ("plrs-push", "relopush", "relopush-b", "relopush-bo", "relopush-boss")
"""The paper's methods, in the order of its comparison figure; other methods follow by name."""


def method_order(methods: Iterable[str]) -> list[str]:
    """The paper's methods first (in its order), then the others alphabetically."""
    names = set(methods)
    known = [m for m in PAPER_METHODS if m in names]
    return known + sorted(names - set(known))


def instance_id(record: dict[str, Any]) -> tuple[Any, Any]:
    """What makes two methods' runs comparable within a scenario: same instance, same seed."""
    return record["instance"], record["seed"]


def sort_key(values: tuple[Any, ...]) -> tuple[tuple[int, Any], ...]:
    """Numbers in numeric order, anything else after them by its text."""
    return tuple((0, v) if isinstance(v, int | float) else (1, str(v)) for v in values)


@dataclass(frozen=True)
class Quality:
    """Times and lengths over a set of successful runs."""

    n: int
    planning_time: Quartiles
    cpu_time: Quartiles
    pushing_length: MeanSd
    path_length: MeanSd
    prerelocations: MeanSd

    @classmethod
    def of(cls, successes: list[dict[str, Any]]) -> Quality:
        def col(name: str) -> list[Any]:
            return [r.get(name) for r in successes]

        return cls(
            len(successes),
            quartiles(col("planning_time")),
            quartiles(col("cpu_time")),
            mean_sd(col("pushing_length")),
            mean_sd(col("path_length")),
            mean_sd(col("n_prerelocations")),
        )


@dataclass(frozen=True)
class PhaseCpu:
    """Where the CPU time of successful runs went: the mean over `n` runs of each phase's
    exclusive CPU time (s; `search.phases` of the record, verification left out as it is
    not part of `cpu_time`), of the rest (`other` = `cpu_time` less the phases) and of
    `cpu_time` itself (`total`); the mean optimiser calls and failed calls per run."""

    n: int
    seconds: dict[str, float] = field(default_factory=dict)
    optimizer_calls: float = 0.0
    optimizer_failures: float = 0.0

    @classmethod
    def of(cls, successes: list[dict[str, Any]]) -> PhaseCpu | None:
        def number(x: Any) -> bool:
            return isinstance(x, int | float) and not isinstance(x, bool)

        rows = [
            r
            for r in successes
            if isinstance(r.get("search"), dict)
            and isinstance(r["search"].get("phases"), dict)
            and number(r.get("cpu_time"))
        ]
        if not rows:
            return None
        sums: dict[str, float] = {}
        calls = failures = 0.0
        for r in rows:
            inside = 0.0
            for name, ph in r["search"]["phases"].items():
                if name == "verification" or not isinstance(ph, dict) or not number(ph.get("cpu_time")):
                    continue
                sums[name] = sums.get(name, 0.0) + ph["cpu_time"]
                inside += ph["cpu_time"]
            sums["other"] = sums.get("other", 0.0) + r["cpu_time"] - inside
            sums["total"] = sums.get("total", 0.0) + r["cpu_time"]
            for o in (r["search"].get("optimizers") or {}).values():
                if isinstance(o, dict):
                    calls += o.get("calls", 0) if number(o.get("calls")) else 0
                    failures += o.get("failures", 0) if number(o.get("failures")) else 0
        n = len(rows)
        return cls(n, {k: v / n for k, v in sums.items()}, calls / n, failures / n)


@dataclass(frozen=True)
class MethodSummary:
    """One method on one scenario."""

    scenario: str
    method: str
    n_objects: int | None
    runs: int
    statuses: dict[str, int]
    success_ci: tuple[float, float]
    quality: Quality
    common: Quality
    #: mean exclusive CPU time (s) per phase over the successes that record it (`phase_cpu`)
    phase_cpu: PhaseCpu | None = None

    @property
    def successes(self) -> int:
        return self.statuses["success"]

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else float("nan")


@dataclass(frozen=True)
class ScenarioSummary:
    """All methods on one scenario, and the instances every one of them solved."""

    name: str
    n_objects: int | None
    n_objects_seen: tuple[int, ...]
    methods: tuple[MethodSummary, ...]
    common_instances: tuple[tuple[Any, Any], ...]


def _n_objects(records: list[dict[str, Any]]) -> tuple[int | None, tuple[int, ...]]:
    counts = Counter(r["n_objects"] for r in records if isinstance(r.get("n_objects"), int))
    if not counts:
        return None, ()
    return counts.most_common(1)[0][0], tuple(sorted(counts))


def summarise_scenario(name: str, records: list[dict[str, Any]]) -> ScenarioSummary:
    """Statistics of one scenario's records (any methods, any instances)."""
    by_method: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_method.setdefault(r["method"], []).append(r)
    solved = {m: {instance_id(r) for r in rs if r["status"] == "success"} for m, rs in by_method.items()}
    common = set.intersection(*solved.values()) if solved else set()
    m, seen = _n_objects(records)
    methods = []
    for method in method_order(by_method):
        rs = by_method[method]
        counts = Counter(r["status"] for r in rs)
        statuses = {s: counts.get(s, 0) for s in STATUSES}
        ok = [r for r in rs if r["status"] == "success"]
        methods.append(
            MethodSummary(
                scenario=name,
                method=method,
                n_objects=m,
                runs=len(rs),
                statuses=statuses,
                success_ci=wilson_interval(statuses["success"], len(rs)),
                quality=Quality.of(ok),
                common=Quality.of([r for r in ok if instance_id(r) in common]),
                phase_cpu=PhaseCpu.of(ok),
            )
        )
    return ScenarioSummary(name, m, seen, tuple(methods), tuple(sorted(common, key=sort_key)))


def summarise(records: Iterable[dict[str, Any]]) -> list[ScenarioSummary]:
    """One summary per scenario, ordered by number of objects and then name.

    Records need `scenario`, `instance`, `method`, `seed` and `status`; the rest of the
    record format (times, lengths, `n_objects`) is used when present.
    """
    by_scenario: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_scenario.setdefault(str(r["scenario"]), []).append(r)
    out = [summarise_scenario(name, rs) for name, rs in by_scenario.items()]
    big = 1 << 62
    return sorted(out, key=lambda s: (s.n_objects if s.n_objects is not None else big, s.name))
