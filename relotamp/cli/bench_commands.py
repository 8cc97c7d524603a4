"""`bench-plan` and `bench-primitives`: measured speed and quality."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import check_budget, check_output_path, err, out, progress_bar, reports_errors
from relotamp.cli.conventions import check_seed, renamed, split_list
from relotamp.errors import InputError


@reports_errors
def bench_plan(
    sets: list[str] = typer.Argument(..., help="ReloPush-format files, task folders or task files"),
    method: list[str] = typer.Option(
        [], "--method", "-m", help="method preset, repeatable or a comma list (default relopush-b)"
    ),
    legacy_methods: str | None = typer.Option(None, "--methods", hidden=True),
    instances: str = typer.Option("0:100", "--instances", help="START:STOP entries of each set"),
    budget: float = typer.Option(60.0, "--budget", help="seconds per run"),
    budget_clock: str = typer.Option(
        "wall", "--budget-clock", help="what --budget measures: 'wall' or 'cpu' time of each run (see `plan`)"
    ),
    seed: int = typer.Option(0, "--seed", help="planner seed"),
    output: Path | None = typer.Option(
        None, "-o", "--output", help="append one JSON record per run to this JSONL file"
    ),
    legacy_output: Path | None = typer.Option(None, "--out", hidden=True),
    jobs: int = typer.Option(1, "--jobs", "-j", help="worker processes"),
) -> None:
    """Plan every instance with every method; print success rate, times and lengths."""
    from relotamp.bench.planning import append_jsonl, parse_range, run_benchmark, sources_for, summarise

    check_budget(budget, budget_clock)
    check_seed(seed)
    method_list = split_list(renamed(method, legacy_methods, "--method", "--methods") or ["relopush-b"], "--method")
    output = renamed(output, legacy_output, "-o/--output", "--out")
    if output is not None:
        check_output_path(output, False, "-o", append=True)  # before any run
    rng = parse_range(instances)
    total = sum(len(sources_for(s, rng)) for s in sets) * len(method_list)
    if total == 0:
        raise InputError("no instances selected")
    records = []
    with progress_bar() as progress:
        bar = progress.add_task("planning", total=total)
        for record in run_benchmark(sets, method_list, rng, budget, seed, jobs=jobs, budget_clock=budget_clock):
            records.append(record)
            if output is not None:
                append_jsonl(output, record)
            ok = sum(r["status"] == "success" for r in records)
            progress.update(bar, advance=1, description=f"planning ({ok}/{len(records)} verified)")
    table = Table(title=f"planning benchmark · budget {budget:g} s · seed {seed}")
    for col in ("set", "method", "success", "median time (s)", "IQR time (s)", "mean push (m)", "mean path (m)"):
        table.add_column(col)
    for s in summarise(records):
        table.add_row(
            escape(str(s.set_name)),
            escape(str(s.method)),
            f"{s.successes}/{s.runs} ({100 * s.successes / s.runs:.0f} %)",
            f"{s.median_time:.2f}",
            f"{s.iqr_time[0]:.2f}–{s.iqr_time[1]:.2f}",
            f"{s.mean_push:.2f}",
            f"{s.mean_path:.2f}",
        )
    out.print(table)
    crashes = [r for r in records if r["status"] in ("crash", "rejected")]
    for r in crashes:
        err.print(
            f"[red]{r['status']}[/] {escape(str(r['source']))} {escape(str(r['method']))}: {escape(str(r.get('message', '')))}",
            highlight=False,
        )


@reports_errors
def bench_primitives(
    sizes: str = typer.Option("1000,10000,100000", "--sizes", help="comma-separated batch sizes"),
    primitive: str = typer.Option("dubins", "--primitive", help="motion primitive to measure"),
) -> None:
    """µs per pose pair of the motion primitive, and OMPL's per-call binding for comparison."""
    from relotamp.bench_primitives import benchmark_primitive, format_rows
    from relotamp.plugin_manager import default_registry

    try:
        size_list = tuple(int(s) for s in sizes.split(","))
    except ValueError:
        raise InputError(f"--sizes {sizes!r}: expected comma-separated integers") from None
    prim = default_registry().create("motion_primitive", primitive)
    out.print(format_rows(benchmark_primitive(prim, sizes=size_list)), highlight=False)


@reports_errors
def bench_graph(
    task_file: str = typer.Argument(..., metavar="TASK", help="task file, or FILE.txt#N"),
    repeats: int = typer.Option(5, "--repeats", help="best of this many builds"),
) -> None:
    """Time one batched PT-graph build, and the incremental rebuild after one object moves."""
    import time

    import numpy as np

    from relotamp.planner.planner import build_context
    from relotamp.planner.ptgraph import PTGraph
    from relotamp.planner.push_paths import PushCache
    from relotamp.task.loader import load_task

    task = load_task(task_file)
    ctx = build_context(task)
    state = ctx.start_state
    full, incremental = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        graph = PTGraph(ctx, state, PushCache())
        full.append(time.perf_counter() - t0)
        cache = graph.cache
        j = state.unarranged[0]
        moved = state.with_object(j, state.poses[j] + np.array([0.2, 0.0, 0.0]), arranged=False)
        t0 = time.perf_counter()
        inc = PTGraph(ctx, moved, cache)
        incremental.append(time.perf_counter() - t0)
    table = Table(title=f"PT-graph of {escape(task_file)}")
    for col in ("build", "best (ms)", "median (ms)", "edges evaluated", "re-checked", "reused", "feasible edges"):
        table.add_column(col)
    table.add_row(
        "full",
        f"{1e3 * min(full):.1f}",
        f"{1e3 * float(np.median(full)):.1f}",
        str(graph.n_evaluated),
        "0",
        "0",
        str(graph.n_edges()),
    )
    table.add_row(
        f"after moving {ctx.names[j]} 0.2 m",
        f"{1e3 * min(incremental):.1f}",
        f"{1e3 * float(np.median(incremental)):.1f}",
        str(inc.n_evaluated),
        str(inc.n_rechecked),
        str(inc.n_reused),
        str(inc.n_edges()),
    )
    out.print(table)
