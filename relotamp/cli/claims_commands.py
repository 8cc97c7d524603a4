"""`bench-claims`: the paper's prerelocation claims, measured on the edges real plans meet."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import check_output_path, err, out, progress_bar, reports_errors
from relotamp.cli.conventions import check_seed, renamed
from relotamp.errors import InputError


@reports_errors
def bench_claims(
    sources: list[str] = typer.Argument(
        None, help="ReloPush-format files, FILE.txt#N, task files, task folders or scenario names"
    ),
    instances: str = typer.Option("0:100", "--instances", help="START:STOP entries of each multi-instance source"),
    budget: float = typer.Option(60.0, "--budget", help="planning seconds per instance (B and BO come on top)"),
    seed: int = typer.Option(0, "--seed", help="planner seed"),
    output: Path | None = typer.Option(
        None,
        "-o",
        "--output",
        help="append one JSON record per infeasible edge (and one per instance) to this JSONL file",
    ),
    legacy_output: Path | None = typer.Option(None, "--out", hidden=True),
    jobs: int = typer.Option(1, "--jobs", "-j", help="worker processes"),
    previous: Path | None = typer.Option(
        None, "--from", help="summarise the records of an earlier -o file instead of planning"
    ),
) -> None:
    """Plan each instance with relopush-boss; on every infeasible edge compare BOSS with the
    sampled best (B) and with BO, and check the seeds against the theorem's bound."""
    output = renamed(output, legacy_output, "-o/--output", "--out")
    if previous is not None:
        if sources:
            raise InputError("give either SOURCES to plan or --from FILE to summarise, not both")
        edges, done = _read(previous)
        _print_summary(edges, done, f"prerelocation claims · {escape(str(previous))}")
        return
    from relotamp.bench.claims import expand_sources, run_claims
    from relotamp.bench.planning import parse_range

    if not sources:
        raise InputError("give at least one task source (or --from FILE)")
    check_seed(seed)
    if output is not None:
        check_output_path(output, False, "-o", append=True)  # before any run
    if budget <= 0:
        raise InputError(f"--budget must be positive, got {budget}")
    if jobs < 1:
        raise InputError(f"--jobs must be at least 1, got {jobs}")
    todo = expand_sources(sources, parse_range(instances))
    if not todo:
        raise InputError("no instances selected")
    edges, done = [], []
    with progress_bar() as progress:
        bar = progress.add_task("planning", total=len(todo))
        for record in run_claims(todo, budget, seed, jobs=jobs):
            these = record.pop("edges")
            done.append(record)
            edges += these
            if output is not None:
                with output.open("a", encoding="utf-8") as fh:
                    for r in (*these, record):
                        fh.write(json.dumps(r) + "\n")
            progress.update(bar, advance=1, description=f"planning ({len(edges)} infeasible edges)")
    _print_summary(edges, done, f"prerelocation claims · relopush-boss · budget {budget:g} s · seed {seed}")
    for r in done:
        if r["status"] in ("crash", "rejected"):
            err.print(f"[red]{r['status']}[/] {r['instance']}: {r.get('message', '')}", highlight=False)


def _read(path: Path) -> tuple[list[dict], list[dict]]:
    """Edge and instance records of a JSONL file (a truncated last line is skipped)."""
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    lines = path.read_text(encoding="utf-8").splitlines()
    edges, done = [], []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines):
                err.print(
                    f"[yellow]warning:[/] {escape(str(path))}:{n}: skipped a truncated last line", highlight=False
                )
                continue
            raise InputError(f"{path}:{n}: not a JSON record") from None
        kind = record.get("record") if isinstance(record, dict) else None
        if kind == "edge":
            edges.append(record)
        elif kind == "instance":
            done.append(record)
        else:
            raise InputError(f"{path}:{n}: not a bench-claims record (no 'record': 'edge' or 'instance')")
    return edges, done


def _print_summary(edges: list[dict], done: list[dict], title: str) -> None:
    from relotamp.bench.claims import summarise, summary_rows

    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value")
    for name, value in summary_rows(summarise(edges, done)):
        table.add_row(name, value)
    out.print(table)
