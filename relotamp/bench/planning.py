"""Planning benchmark: methods x instances, one JSON record per run, and a summary.

Runs in-process and sequentially (the planner honours its own deadline); each record
says whether the plan was verified, the times, the lengths and the search counts.
"""

from __future__ import annotations

import json
import platform
import time
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from relotamp import __version__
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
    """Task sources for one set: a ReloPush-format file (entries), a folder, or a task file."""
    path = Path(spec)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix in (".yaml", ".yml", ".json"))
        return [str(files[i]) for i in instances if i < len(files)]
    if path.suffix == ".txt":
        from relotamp.task.loader import find_task_loader

        count = find_task_loader(path).count(path)
        return [f"{path}#{i}" for i in instances if i < count]
    if not path.exists():
        raise InputError(f"{spec}: no such file or folder")
    return [str(path)]


def run_one(source: str, method: str, budget: float, seed: int) -> dict[str, Any]:
    """Plan one instance with one method; never raises (crashes become records)."""
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    record: dict[str, Any] = {"source": source, "method": method, "seed": seed, "budget": budget}
    t0 = time.monotonic()
    try:
        task = load_task(source)
        result = plan_task(task, method=method, budget=budget, seed=seed)
    except Exception as exc:  # noqa: BLE001 - one bad run must not stop the benchmark
        record.update(
            status="crash",
            message=f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(limit=5),
            wall_time=time.monotonic() - t0,
        )
        return record
    record["wall_time"] = time.monotonic() - t0
    stats = result.context.stats
    record["search"] = stats.model_dump()
    if result.success:
        m = result.plan.metrics
        record.update(
            status="success",
            pushing_length=m.pushing_length,
            path_length=m.path_length,
            n_prerelocations=m.n_prerelocations,
            n_obstacle_relocations=m.n_obstacle_relocations,
            planning_time=result.plan.meta.wall_time,
            cpu_time=result.plan.meta.cpu_time,
        )
    elif result.plan is not None:
        record.update(status="rejected", message=result.message)
    else:
        timed_out = result.context.expired()
        record.update(status="timeout" if timed_out else "no_plan", message=result.message)
    return record


def machine() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "node": platform.node(),
        "relotamp": __version__,
    }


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
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r.get("set", r["source"].split("#")[0]), r["method"]), []).append(r)
    out = []
    for (set_name, method), rs in sorted(groups.items()):
        ok = [r for r in rs if r["status"] == "success"]
        times = np.array([r["planning_time"] for r in ok]) if ok else np.array([np.nan])
        out.append(
            Summary(
                method,
                set_name,
                len(rs),
                len(ok),
                float(np.median(times)),
                (float(np.percentile(times, 25)), float(np.percentile(times, 75))),
                float(np.mean([r["pushing_length"] for r in ok])) if ok else float("nan"),
                float(np.mean([r["path_length"] for r in ok])) if ok else float("nan"),
            )
        )
    return out


def _run_job(job: tuple[str, str, str, float, int]) -> dict[str, Any]:
    set_name, source, method, budget, seed = job
    record = run_one(source, method, budget, seed)
    record["set"] = set_name
    record["machine"] = machine()
    return record


def run_benchmark(
    sets: list[str], methods: list[str], instances: range, budget: float, seed: int, jobs: int = 1
) -> Iterator[dict[str, Any]]:
    """Yield one record per (instance, method); with `jobs` > 1 in worker processes (records
    then arrive in completion order)."""
    work = [
        (Path(spec).name, source, method, budget, seed)
        for spec in sets
        for source in sources_for(spec, instances)
        for method in methods
    ]
    if jobs <= 1:
        for job in work:
            yield _run_job(job)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(_run_job, job) for job in work]
        for future in as_completed(futures):
            yield future.result()


def append_jsonl(path: Path, record: dict[str, Any]) -> None:
    with path.open("a", encoding="utf-8") as fh:
        fh.write(json.dumps(record) + "\n")
