"""Benchmark runner interface: where benchmark runs execute (local pool, Ray)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RunSpec:
    """One benchmark run: picklable, so any worker can rebuild everything from it."""

    scenario: str
    instance: int
    method: str
    seed: int
    budget: float
    task_source: str


class BenchRunner(ABC):
    """Executes run specs in isolation and yields one record (dict) per spec.

    Contract: each run is killed hard at its budget (plus a grace period), a crash in one
    run becomes a record with status 'crash' and its message, never stops the others;
    records may arrive in any order.
    """

    @abstractmethod
    def run(self, specs: Iterable[RunSpec], work: Callable[[RunSpec], dict[str, Any]]) -> Iterator[dict[str, Any]]:
        """Run every spec; yield records as they finish."""
