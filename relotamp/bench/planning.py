"""Planning benchmark: methods x instances, one JSON record per run, and a summary.

Runs in-process and sequentially (the planner honours its own deadline); each record
says whether the plan was verified, the times, the lengths and the search counts.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from relotamp.errors import InputError


def parse_range(text: str) -> range:
    """'0:100' -> range(0, 100); '5' -> range(5, 6)."""
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            return range(int(a or 0), int(b))
        return range(int(text), int(text) + 1)
    except ValueError:
        raise InputError(f"--instances {text!r}: expected START:STOP or N") from None


def sources_for(spec: str, instances: range) -> list[str]:
    """Task sources for one set: a scenario name, a ReloPush-format file, a folder, or a task file."""
    from relotamp.bench.scenarios import sources_for as scenario_sources

    return scenario_sources(spec, instances)


def run_one(source: str, method: str, budget: float, seed: int, budget_clock: str = "wall") -> dict[str, Any]:
    """Plan one instance in this process; never raises (crashes become records).

    The benchmark worker's `run_spec` (the one copy of a run) on `source` as a scenario:
    `FILE#i`, `scenario:NAME#i` or one task file.
    """
    from relotamp.bench.worker import run_spec
    from relotamp.interfaces.bench_runner import RunSpec
    from relotamp.task.loader import split_source

    path, index = split_source(source)
    spec = RunSpec(str(path), index or 0, method, seed, budget, task_source=source, budget_clock=budget_clock)
    return run_spec(spec)


def machine() -> dict[str, Any]:
    """The machine fields of a record (`node`, `platform`, `cpu`, `cores`)."""
    from relotamp.bench.worker import machine as worker_machine

    return worker_machine()


@dataclass
class Summary:
    method: str
    set_name: str
    runs: int
    successes: int
    median_time: float
    iqr_time: tuple[float, float]
    mean_push: float
    mean_path: float


def summarise(records: list[dict[str, Any]]) -> list[Summary]:
    """The `bench-plan` table rows, computed by `relotamp.bench.summary` like the reports."""
    from relotamp.bench.summary import summarise as summarise_scenarios

    rows = [
        dict(r, scenario=r.get("set", r["source"].split("#")[0]), instance=r["source"], seed=r.get("seed", 0))
        for r in records
    ]
    out = []
    for scenario in summarise_scenarios(rows):
        for g in scenario.methods:
            t = g.quality.planning_time
            out.append(
                Summary(
                    g.method,
                    scenario.name,
                    g.runs,
                    g.successes,
                    t.median,
                    (t.q1, t.q3),
                    g.quality.pushing_length.mean,
                    g.quality.path_length.mean,
                )
            )
    return out


def _run_job(job: tuple[str, str, str, float, int, str]) -> dict[str, Any]:
    set_name, source, method, budget, seed, budget_clock = job
    record = run_one(source, method, budget, seed, budget_clock)
    record["set"] = set_name
    return record


def run_benchmark(
    sets: list[str],
    methods: list[str],
    instances: range,
    budget: float,
    seed: int,
    jobs: int = 1,
    budget_clock: str = "wall",
) -> Iterator[dict[str, Any]]:
    """Yield one record per (instance, method); with `jobs` > 1 in worker processes (records
    then arrive in completion order).  `budget_clock` "cpu" measures each run's budget in
    CPU time of its process (results independent of the machine's load)."""
    work = [
        (Path(spec).name, source, method, budget, seed, budget_clock)
        for spec in sets
        for source in sources_for(spec, instances)
        for method in methods
    ]
    yield from run_pool(_run_job, work, jobs)


def run_pool(fn: Callable[[Any], dict[str, Any]], work: list, jobs: int = 1) -> Iterator[dict[str, Any]]:
    """`fn(job)` for every job: in this process when `jobs` <= 1, else in `jobs` spawned
    worker processes (results in completion order; `fn` must be a module-level function)."""
    if jobs <= 1:
        for job in work:
            yield fn(job)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(fn, job) for job in work]
        for future in as_completed(futures):
            yield future.result()


def append_jsonl(path: Path, record: dict[str, Any]) -> None:
    with path.open("a", encoding="utf-8") as fh:
        fh.write(json.dumps(record) + "\n")
