"""`relotamp report DIR`: tables, CSV, plots and OMPL logs from a benchmark ledger."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import check_output_path, out, reports_errors


@reports_errors
def report(
    directory: Path = typer.Argument(..., metavar="DIR", help="benchmark directory holding ledger.jsonl"),
    out_dir: Path | None = typer.Option(None, "--out", help="write the report here instead of DIR"),
    no_plots: bool = typer.Option(False, "--no-plots", help="skip the PNG figures (no matplotlib needed)"),
) -> None:
    """Summarise a benchmark: report.md, summary.csv, comparison plots and OMPL logs for Planner Arena."""
    from relotamp.bench.report import OVERALL_HEADER, overall_rows, write_report

    check_output_path(out_dir or directory, True, "--out", directory=True)  # before reading the ledger
    result = write_report(directory, out_dir, plots=not no_plots)
    n = len(result.ledger.records)
    table = Table(title=f"{escape(str(result.ledger.path))} · {n} run{'s' if n != 1 else ''}")
    for col in OVERALL_HEADER:
        table.add_column(col, justify="left" if col in ("scenario", "method") else "right")
    for row in overall_rows(result.scenarios):
        table.add_row(*(escape(str(cell)) for cell in row))
    out.print(table)
    for path in result.written:
        out.print(f"wrote {path}", markup=False, highlight=False, soft_wrap=True)
