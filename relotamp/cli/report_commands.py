"""`relotamp report DIR`: tables, CSV, plots and OMPL logs from a benchmark ledger."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import check_output_path, err, out, reports_errors
from relotamp.cli.conventions import renamed


@reports_errors
def report(
    directory: Path = typer.Argument(..., metavar="DIR", help="benchmark directory holding ledger.jsonl"),
    out_dir: Path | None = typer.Option(None, "--out-dir", help="write the report here instead of DIR"),
    legacy_out_dir: Path | None = typer.Option(None, "--out", hidden=True),
    no_plots: bool = typer.Option(False, "--no-plots", help="skip the PNG figures (no matplotlib needed)"),
) -> None:
    """Summarise a benchmark: report.md, summary.csv, comparison plots and OMPL logs for Planner Arena."""
    from relotamp.bench.report import OVERALL_HEADER, overall_rows, partial_note, write_report

    out_dir = renamed(out_dir, legacy_out_dir, "--out-dir", "--out")
    check_output_path(out_dir or directory, True, "--out-dir", directory=True)  # before reading the ledger
    result = write_report(directory, out_dir, plots=not no_plots)
    n = len(result.ledger.records)
    title = f"{escape(str(result.ledger.path))} · {n} run{'s' if n != 1 else ''}"
    if result.partial:
        title += f" (partial: {result.partial[0]} of {result.partial[1]})"
    table = Table(title=title)
    for col in OVERALL_HEADER:
        table.add_column(col, justify="left" if col in ("scenario", "method") else "right")
    for row in overall_rows(result.scenarios):
        table.add_row(*(escape(str(cell)) for cell in row))
    out.print(table)
    for path in result.written:
        out.print(f"wrote {path}", markup=False, highlight=False, soft_wrap=True)
    if result.partial:
        err.print(f"[yellow]warning:[/] {escape(partial_note(result.partial))}", highlight=False, soft_wrap=True)
