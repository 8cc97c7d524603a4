"""`relotamp bench`: scenarios x methods x instances x seeds, one hard-killed process per
run, every record appended to a resumable ledger (`DIR/ledger.jsonl`)."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import check_budget, check_output_path, err, out, progress_bar, reports_errors
from relotamp.cli.conventions import parse_seeds, renamed, split_list
from relotamp.errors import InputError, UnknownComponentError

#: the paper's comparison, the default `--methods`
PAPER_METHODS = ("plrs-push", "relopush", "relopush-b", "relopush-bo", "relopush-boss")
FULL = {"instances": "0:100", "budget": 1200.0}
QUICK = {"instances": "0:3", "budget": 60.0}
DEFAULT_OUT = "bench-out"
DEFAULT_GRACE = 15.0


def _check_methods(methods: list[str]) -> None:
    from relotamp.plugin_manager import default_registry

    known = default_registry().names("method")
    unknown = [m for m in methods if m not in known]
    if unknown:
        raise InputError(
            f"unknown method(s) {', '.join(unknown)}; the installed presets are {', '.join(known) or 'none'} "
            "(`relotamp methods` describes them)"
        )


def _preset_ids(methods: list[str]) -> dict[str, str]:
    """Method name -> its versioned id; a ledger never mixes two versions of one method."""
    from relotamp.plugin_manager import default_registry

    registry = default_registry()
    return {m: registry.create("method", m).id for m in methods}


def _scenarios(spec: str | None) -> list[Any]:
    from relotamp.bench.scenarios import list_scenarios, resolve_scenario

    if spec is None:
        found = [s for s in list_scenarios() if s.name.startswith("boss-")]
        if not found:
            raise InputError("no boss-* scenarios are registered; give --scenarios")
        return found
    names = split_list(spec, "--scenarios")
    if not names:
        raise InputError("--scenarios: no scenario given")
    return [resolve_scenario(n) for n in names]


def _make_runner(name: str, jobs: int, grace: float, ray_address: str | None):
    from relotamp.plugin_manager import default_registry

    if ray_address and name != "ray":
        raise InputError("--ray-address needs --runner ray")
    try:
        entry = default_registry().get("bench_runner", name)
    except UnknownComponentError as exc:
        raise InputError(str(exc)) from None
    options: dict[str, Any] = {"jobs": jobs, "grace": grace}
    if ray_address:
        options["address"] = ray_address
    try:
        return entry.create(**options)
    except ValueError as exc:
        raise InputError(f"runner '{name}': {exc}") from None


def _plan_runs(
    scenarios: list[Any],
    methods: list[str],
    instances: range,
    seeds: list[int],
    budget: float,
    budget_clock: str = "wall",
):
    """Instance-major order, so an interrupted benchmark covers every scenario and method."""
    from relotamp.interfaces.bench_runner import RunSpec

    specs = []
    for i in instances:
        for sc in scenarios:
            if i >= sc.n_instances:
                continue
            for method in methods:
                for seed in seeds:
                    specs.append(
                        RunSpec(sc.name, i, method, seed, budget, task_source=sc.source(i), budget_clock=budget_clock)
                    )
    return specs


class _Terminated(Exception):
    """SIGTERM, handled like Ctrl-C."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _Terminated()


def _summary_table(records: list[dict[str, Any]], budget: float) -> Table:
    """Success and median time per scenario x method, from the shared `bench.summary`."""
    from relotamp.bench.summary import summarise

    table = Table(title=f"relotamp bench · budget {budget:g} s")
    for col in ("scenario", "method", "success", "median time (s)", "no plan", "timeout", "crash", "rejected"):
        table.add_column(col, justify="left" if col in ("scenario", "method") else "right")
    for scenario in summarise(records):
        for ms in scenario.methods:
            median = ms.quality.planning_time.median
            table.add_row(
                escape(scenario.name),
                escape(ms.method),
                f"{ms.successes}/{ms.runs}",
                f"{median:.2f}" if ms.quality.n else "–",
                *(str(ms.statuses[s]) for s in ("no_plan", "timeout", "crash", "rejected")),
            )
    return table


def _ledger_lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except OSError:
        return 0


@reports_errors
def bench(
    scenarios: str | None = typer.Option(
        None, "--scenarios", help="comma-separated scenario names or paths (default: every boss-* scenario)"
    ),
    method: list[str] = typer.Option(
        [], "--method", "-m", help=f"method preset, repeatable or a comma list (default: {','.join(PAPER_METHODS)})"
    ),
    legacy_methods: str | None = typer.Option(None, "--methods", hidden=True),
    instances: str | None = typer.Option(
        None, "--instances", help="START:STOP of each scenario (default 0:100; --quick 0:3)"
    ),
    budget: float | None = typer.Option(None, "--budget", help="seconds per run (default 1200; --quick 60)"),
    budget_clock: str = typer.Option(
        "wall", "--budget-clock", help="what --budget measures: 'wall' or 'cpu' time of each run (see `plan`)"
    ),
    seed: list[str] = typer.Option(
        [], "--seed", help="planner seed, repeatable, a comma list or START:STOP (default 0)"
    ),
    legacy_seeds: str | None = typer.Option(None, "--seeds", hidden=True),
    runner: str = typer.Option("local", "--runner", help="local (a pool of processes) or ray"),
    ray_address: str | None = typer.Option(None, "--ray-address", help="HEAD:6379 of a Ray cluster (--runner ray)"),
    jobs: int | None = typer.Option(
        None,
        "--jobs",
        "-j",
        help="concurrent runs (default: the number of CPUs; ray with an address: the cluster's CPUs)",
    ),
    grace: float = typer.Option(DEFAULT_GRACE, "--grace", help="seconds past the budget before a hard kill"),
    out_dir: Path | None = typer.Option(
        None, "--out-dir", help=f"benchmark directory (default {DEFAULT_OUT}; --quick {DEFAULT_OUT}-quick)"
    ),
    legacy_out_dir: Path | None = typer.Option(None, "--out", hidden=True),
    quick: bool = typer.Option(False, "--quick", help="a small slice: instances 0:3, budget 60 s (unless given)"),
) -> None:
    """Run the benchmark suite; records go to DIR/ledger.jsonl, and a rerun resumes."""
    from relotamp.bench.ledger import Ledger
    from relotamp.bench.planning import parse_range

    methods = renamed(method, legacy_methods, "--method", "--methods") or list(PAPER_METHODS)
    seeds = renamed(seed, legacy_seeds, "--seed", "--seeds") or ["0"]
    out_dir = renamed(out_dir, legacy_out_dir, "--out-dir", "--out")
    defaults = QUICK if quick else FULL
    budget = defaults["budget"] if budget is None else budget
    check_budget(budget, budget_clock)
    if grace < 0:
        raise InputError(f"--grace must be non-negative, got {grace:g}")
    if jobs is None and runner == "local":
        jobs = os.cpu_count() or 1
    if jobs is not None and jobs < 1:
        raise InputError(f"--jobs must be at least 1, got {jobs}")
    rng = parse_range(instances or defaults["instances"])
    method_list = split_list(methods, "--method")
    _check_methods(method_list)
    scenario_list = _scenarios(scenarios)
    seed_list = parse_seeds(seeds)
    for sc in scenario_list:
        if sc.n_instances < rng.stop:
            err.print(f"note: {escape(sc.name)} has {sc.n_instances} instances; running {rng.start}:{sc.n_instances}")
    specs = _plan_runs(scenario_list, method_list, rng, seed_list, budget, budget_clock)
    if not specs:
        raise InputError(f"no runs selected: the scenarios have no instances in {rng.start}:{rng.stop}")
    directory = out_dir or Path(f"{DEFAULT_OUT}-quick" if quick else DEFAULT_OUT)
    check_output_path(directory, True, "--out-dir", directory=True)  # before any run
    bench_runner = _make_runner(runner, jobs, grace, ray_address)

    with Ledger(directory) as ledger:
        done = ledger.state.budgets
        other = [s for s in specs if s.key in done and done[s.key] != budget]
        if other:
            raise InputError(
                f"{ledger.path} already holds {len(other)} of these runs with another budget "
                f"({done[other[0].key]:g} s, not {budget:g} s); give the same --budget to resume, or another --out-dir"
            )
        ids = _preset_ids(method_list)
        stale = [s for s in specs if ledger.state.method_ids.get(s.key, ids[s.method]) != ids[s.method]]
        if stale:
            raise InputError(
                f"{ledger.path} already holds {len(stale)} of these runs planned with "
                f"{ledger.state.method_ids[stale[0].key]}, but the installed preset is {ids[stale[0].method]}; "
                "give another --out-dir to measure this version"
            )
        todo = [s for s in specs if s.key not in done]
        if len(todo) < len(specs):
            err.print(f"resumed: {len(specs) - len(todo)} of {len(specs)} runs already in the ledger")
        ledger.add_invocation(
            {
                "argv": sys.argv[1:],
                "scenarios": [s.name for s in scenario_list],
                "methods": method_list,
                "instances": f"{rng.start}:{rng.stop}",
                "seeds": seed_list,
                "budget": budget,
                "budget_clock": budget_clock,
                "grace": grace,
                "runner": runner,
                "ray_address": ray_address,
                "jobs": jobs,
                "quick": quick,
                "runs": len(specs),
                "to_run": len(todo),
            }
        )
        _run(bench_runner, todo, ledger, len(specs) - len(todo))
        selected = {s.key for s in specs}
        records = [r for r in ledger.state.records if r.get("key") in selected]
    out.print(_summary_table(records, budget))
    out.print(f"ledger: {escape(str(ledger.path))} · next: relotamp report {escape(str(directory))}", highlight=False)


def _run(bench_runner: Any, todo: list[Any], ledger: Any, resumed: int) -> None:
    """Run `todo`, appending each record as it arrives; Ctrl-C kills the runs and exits 130."""
    if not todo:
        return
    counts = {"verified": 0, "done": 0}
    handlers = _install(signal.SIGTERM, _on_sigterm), signal.getsignal(signal.SIGINT)
    records = bench_runner.run(todo)
    try:
        with progress_bar() as progress:
            bar = progress.add_task("0 verified / 0 done", total=len(todo))
            for record in records:
                ledger.append(record)
                counts["done"] += 1
                counts["verified"] += record.get("status") == "success"
                progress.update(bar, advance=1, description=f"{counts['verified']} verified / {counts['done']} done")
                if record.get("status") in ("crash", "rejected"):
                    progress.console.print(
                        f"[red]{record['status']}[/] {escape(record['key'])}: {escape(str(record.get('message'))[:300])}",
                        highlight=False,
                    )
    except (KeyboardInterrupt, _Terminated) as exc:
        _install(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut the clean-up short
        records.close()  # kills every worker still running
        n = _ledger_lines(ledger.path)
        err.print(
            f"interrupted: the running workers were killed; {n} records in {escape(str(ledger.path))} "
            f"({counts['done']} new this time); rerun the same command to resume",
            highlight=False,
        )
        raise typer.Exit(143 if isinstance(exc, _Terminated) else 130) from None
    finally:
        records.close()
        _install(signal.SIGTERM, handlers[0])
        _install(signal.SIGINT, handlers[1])


def _install(signum: int, handler: Any) -> Any:
    """`signal.signal`, a no-op outside the main thread (the handler in place is returned)."""
    try:
        return signal.signal(signum, handler)
    except ValueError:
        return signal.getsignal(signum)
