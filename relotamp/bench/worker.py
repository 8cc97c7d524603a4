"""The one benchmark worker: a `RunSpec` in, one ledger record out.

`run_spec` is the whole run (resolve the scenario, load the task, plan, verify, fill the
record); it never raises.  `python -m relotamp.bench.worker RESULT.json` is how every
runner executes it in a fresh process: the spec comes as JSON on stdin, the record goes
to RESULT.json (written atomically; stdout is left to native libraries that print).
Before planning starts the worker also writes RESULT.json.started with the number of
objects and the clocks, so a runner that kills it at budget + grace can still say how
long it planned.  The record format is in docs/benchmarks.md (`relotamp-bench-record/1`).
"""

from __future__ import annotations

import json
import os
import platform
import signal
import sys
import time
import traceback
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any

from relotamp import __version__
from relotamp.errors import ComponentError
from relotamp.interfaces.bench_runner import RunSpec

RECORD_FORMAT = "relotamp-bench-record/1"
#: the backstop after budget + grace at which a worker ends itself if no runner killed it
SELF_KILL_MARGIN = 30.0
STARTED_SUFFIX = ".started"


def now_iso() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@cache
def machine() -> dict[str, Any]:
    """The machine a run ran on (the node, for Ray)."""
    return {
        "node": platform.node(),
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
    }


def versions() -> dict[str, Any]:
    """relotamp, Python and every distribution that provided a loaded plugin."""
    from relotamp.plugin_manager import default_plugins

    dists = {dist: version for dist, version in default_plugins().plugins.values()}
    return {"relotamp": __version__, "python": platform.python_version(), "plugins": dict(sorted(dists.items()))}


def base_record(spec: RunSpec, runner: str) -> dict[str, Any]:
    """Every field of a record, as for a run that has not produced anything yet."""
    return {
        "format": RECORD_FORMAT,
        "key": spec.key,
        "scenario": spec.scenario,
        "n_objects": None,
        "instance": spec.instance,
        "method": spec.method,
        "seed": spec.seed,
        "budget": float(spec.budget),
        "budget_clock": spec.budget_clock,
        "status": "crash",
        "message": None,
        "planning_time": None,
        "cpu_time": None,
        "wall_time": None,
        "pushing_length": None,
        "path_length": None,
        "n_actions": None,
        "n_prerelocations": None,
        "n_obstacle_relocations": None,
        "search": None,
        "versions": {"relotamp": __version__, "python": platform.python_version(), "plugins": {}},
        "machine": machine(),
        "runner": runner,
        "started": None,
        "finished": None,
        "source": spec.task_source or None,
    }


def n_objects_of(scenario: str) -> int | None:
    """m of a scenario, for the record of a run that never loaded its task."""
    try:
        from relotamp.bench.scenarios import resolve_scenario

        return resolve_scenario(scenario).n_objects
    except Exception:  # noqa: BLE001 - the record is still written without it
        return None


def optimizer_call_times(records: list[dict[str, Any]]) -> dict[str, Any] | None:
    """Median time of the prerelocation optimiser's calls (ms), from the per-call records
    the planner keeps.  `fresh` calls are what "one solve" costs: they exclude those an
    optimiser served entirely from its memo (runs all marked `memoised`) and those in which
    it had nothing to optimise (an empty `runs` list, e.g. no BOSS seed on any face);
    calls of an optimiser that keeps no per-run records count."""
    import numpy as np

    if not records:
        return None

    def medians(rs: list[dict[str, Any]], key: str) -> float | None:
        values = [r[key] for r in rs if isinstance(r.get(key), int | float)]
        return round(1e3 * float(np.median(values)), 3) if values else None

    fresh = [r for r in records if "runs" not in r or (r["runs"] and not all(run.get("memoised") for run in r["runs"]))]
    return {
        "calls": len(records),
        "median_wall_ms": medians(records, "wall_time"),
        "fresh_calls": len(fresh),
        "fresh_median_wall_ms": medians(fresh, "wall_time"),
        "fresh_median_cpu_ms": medians(fresh, "cpu_time"),
    }


def _plan_into(record: dict[str, Any], task: Any, spec: RunSpec) -> None:
    from relotamp.planner.planner import plan_task, search_stats

    wall0, cpu0 = time.monotonic(), time.process_time()
    result = plan_task(task, method=spec.method, budget=spec.budget, seed=spec.seed, budget_clock=spec.budget_clock)
    wall, cpu = time.monotonic() - wall0, time.process_time() - cpu0
    # counts, times, and where the CPU went: search.phases / search.optimizers (docs/plan-files.md)
    record["search"] = search_stats(result.context).model_dump()
    record["optimizer"] = optimizer_call_times(result.context.optimizer_records)
    record["method_id"] = result.preset.id
    if result.success:
        m = result.plan.metrics
        record.update(
            status="success",
            planning_time=result.plan.meta.wall_time,
            cpu_time=result.plan.meta.cpu_time,
            pushing_length=m.pushing_length,
            path_length=m.path_length,
            n_actions=m.n_actions,
            n_prerelocations=m.n_prerelocations,
            n_obstacle_relocations=m.n_obstacle_relocations,
        )
        return
    record.update(
        status="rejected" if result.plan is not None else "no_plan",
        message=result.message,
        planning_time=wall,
        cpu_time=cpu,
    )


def run_spec(spec: RunSpec, runner: str = "inprocess", started_file: Path | None = None) -> dict[str, Any]:
    """Run one spec in this process and return its record; never raises.

    An exception anywhere (bad scenario, broken plugin, planner bug) becomes status
    'crash' with the exception and the end of its traceback.
    """
    from relotamp.bench.scenarios import resolve_scenario

    t0 = time.monotonic()
    record = base_record(spec, runner)
    record["started"] = now_iso()
    try:
        record["versions"] = versions()
        task = resolve_scenario(spec.scenario).task(spec.instance)
        record["n_objects"] = len(task.objects)
        if started_file is not None:
            _write_atomic(
                started_file,
                {"n_objects": record["n_objects"], "wall": time.time(), "cpu": time.process_time()},
            )
        _plan_into(record, task, spec)
    except Exception as exc:  # noqa: BLE001 - one bad run must not stop the benchmark
        record.update(
            status="crash",
            # a ComponentError already names the component and the exception it raised
            message=str(exc) if isinstance(exc, ComponentError) else f"{type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(limit=-8),
        )
        if record["n_objects"] is None:
            record["n_objects"] = n_objects_of(spec.scenario)
    record["wall_time"] = time.monotonic() - t0
    record["finished"] = now_iso()
    return record


def _write_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data), encoding="utf-8")
    os.replace(tmp, path)


def _guard_against_orphaning(budget: float, grace: float) -> None:
    """End this process if its runner cannot: SIGKILL when the parent dies (Linux), and a
    SIGALRM (default action: terminate, even inside native code holding the GIL) well after
    budget + grace."""
    if hasattr(signal, "alarm"):
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.alarm(max(1, int(budget + grace + SELF_KILL_MARGIN + 1)))
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            return
        if os.getppid() == 1:  # the parent died before prctl
            os._exit(70)


def main(argv: list[str] | None = None) -> int:
    """`python -m relotamp.bench.worker RESULT.json [--grace S]`, spec JSON on stdin."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:
        print("usage: python -m relotamp.bench.worker RESULT.json [--grace S] < spec.json", file=sys.stderr)
        return 2
    result = Path(args[0])
    grace = float(args[args.index("--grace") + 1]) if "--grace" in args else 15.0
    spec = RunSpec.from_dict(json.loads(sys.stdin.read()))
    _guard_against_orphaning(spec.budget, grace)
    record = run_spec(spec, runner="local", started_file=result.with_name(result.name + STARTED_SUFFIX))
    _write_atomic(result, record)
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # skip interpreter teardown: native libraries that crash in their destructors would
    # turn a finished run into a crash, and teardown only costs time
    os._exit(code)
