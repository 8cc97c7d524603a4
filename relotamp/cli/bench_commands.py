"""`bench-plan` and `bench-primitives`: measured speed and quality."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from relotamp.cli.common import err, out, reports_errors
from relotamp.errors import InputError


@reports_errors
def bench_plan(
    sets: list[str] = typer.Argument(..., help="ReloPush-format files, task folders or task files"),
    methods: str = typer.Option("relopush-b", "--methods", help="comma-separated method presets"),
    instances: str = typer.Option("0:100", "--instances", help="START:STOP entries of each set"),
    budget: float = typer.Option(60.0, "--budget", help="seconds per run"),
    seed: int = typer.Option(0, "--seed"),
    output: Path | None = typer.Option(None, "--out", help="append one JSON record per run to this JSONL file"),
    jobs: int = typer.Option(1, "--jobs", "-j", help="worker processes"),
) -> None:
    """Plan every instance with every method; print success rate, times and lengths."""
    from relotamp.bench.planning import append_jsonl, parse_range, run_benchmark, sources_for, summarise

    method_list = [m.strip() for m in methods.split(",") if m.strip()]
    rng = parse_range(instances)
    total = sum(len(sources_for(s, rng)) for s in sets) * len(method_list)
    if total == 0:
        raise InputError("no instances selected")
    records = []
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=err) as progress:
        bar = progress.add_task("planning", total=total)
        for record in run_benchmark(sets, method_list, rng, budget, seed, jobs=jobs):
            records.append(record)
            if output is not None:
                append_jsonl(output, record)
            ok = sum(r["status"] == "success" for r in records)
            progress.update(bar, advance=1, description=f"planning ({ok}/{len(records)} verified)")
    table = Table(title=f"planning benchmark · budget {budget:g} s · seed {seed}")
    for col in ("set", "method", "success", "median time (s)", "IQR time (s)", "mean push (m)", "mean path (m)"):
        table.add_column(col)
    for s in summarise(records):
        table.add_row(s.set_name, s.method, f"{s.successes}/{s.runs} ({100 * s.successes / s.runs:.0f} %)", f"{s.median_time:.2f}",
                      f"{s.iqr_time[0]:.2f}–{s.iqr_time[1]:.2f}", f"{s.mean_push:.2f}", f"{s.mean_path:.2f}")
    out.print(table)
    crashes = [r for r in records if r["status"] in ("crash", "rejected")]
    for r in crashes:
        err.print(f"[red]{r['status']}[/] {r['source']} {r['method']}: {r.get('message', '')}", highlight=False)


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
