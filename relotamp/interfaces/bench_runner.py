"""Benchmark runner interface: where benchmark runs execute (local pool, Ray)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class RunSpec:
    """One benchmark run: plain data (JSON and pickle), so any worker can rebuild everything
    from it — the task from (scenario, instance), the planner from (method, seed, budget)."""

    scenario: str
    instance: int
    method: str
    seed: int
    budget: float
    #: a source `relotamp plan` accepts for the instance (recorded, for reproducing a run)
    task_source: str = ""
    #: what `budget` measures: "wall" or "cpu" time of the worker (`relotamp.clock`); the
    #: runner's hard kill at budget + grace stays on wall time
    budget_clock: str = "wall"

    @property
    def key(self) -> str:
        """The ledger key: unique per run, what resume skips."""
        return f"{self.scenario}|{self.instance}|{self.method}|{self.seed}"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        return cls(
            scenario=str(data["scenario"]),
            instance=int(data["instance"]),
            method=str(data["method"]),
            seed=int(data["seed"]),
            budget=float(data["budget"]),
            task_source=str(data.get("task_source", "")),
            budget_clock=str(data.get("budget_clock", "wall")),
        )


class BenchRunner(ABC):
    """Executes run specs in isolation and yields one record (dict) per spec.

    Contract: every run goes through the one worker entry point (`relotamp.bench.worker`,
    in a fresh process); each run is killed hard at its budget plus the runner's grace
    period (status 'timeout'); a crash in one run becomes a record with status 'crash' and
    its message and never stops the others; records may arrive in any order.  Closing the
    iterator early (Ctrl-C, `close()`) kills every run still going and yields nothing
    partial.
    """

    #: the `runner` field of the records
    name: str = "?"

    @abstractmethod
    def run(self, specs: Iterable[RunSpec]) -> Iterator[dict[str, Any]]:
        """Run every spec; yield records as they finish."""
