"""`plugins`: what is installed and who provides it."""

from __future__ import annotations

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import err, out, reports_errors


@reports_errors
def plugins(kind: str | None = typer.Option(None, "--kind", help="only this kind")) -> None:
    """List every registered component: kind, name, providing distribution and version."""
    from relotamp.plugin_manager import default_plugins

    loaded = default_plugins()
    table = Table(title="relotamp components")
    for col in ("kind", "name", "plugin", "distribution", "version"):
        table.add_column(col, no_wrap=True)
    table.add_column("description", overflow="fold")
    for entry in loaded.registry:
        if kind and entry.kind != kind:
            continue
        cells = (entry.kind, entry.name, entry.plugin, entry.distribution, entry.version, entry.description)
        table.add_row(*(escape(str(x)) for x in cells))
    out.print(table)
    if loaded.failures:
        err.print(f"{len(loaded.failures)} plugin(s) failed to load (see the warnings above)")
