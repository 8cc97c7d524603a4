"""`plugins`: what is installed and who provides it."""

from __future__ import annotations

import typer
from rich.markup import escape
from rich.table import Table

from relotamp.cli.common import err, out, reports_errors
from relotamp.cli.conventions import emit_json
from relotamp.errors import InputError


@reports_errors
def plugins(
    kind: str | None = typer.Option(None, "--kind", help="only this kind (an unknown kind is an input error)"),
    as_json: bool = typer.Option(False, "--json", help="print the components as one JSON document"),
) -> None:
    """List every registered component: kind, name, providing distribution and version."""
    from relotamp.hookspecs import KIND_HOOKS
    from relotamp.json_outputs import plugins_doc
    from relotamp.plugin_manager import default_plugins

    if kind is not None and kind not in KIND_HOOKS:
        raise InputError(f"--kind {kind!r}: unknown kind; the kinds are {', '.join(sorted(KIND_HOOKS))}")
    loaded = default_plugins()
    doc = plugins_doc(loaded, kind)
    if as_json:
        emit_json(doc)
    else:
        table = Table(title="relotamp components")
        for col in ("kind", "name", "plugin", "distribution", "version"):
            table.add_column(col, no_wrap=True)
        table.add_column("description", overflow="fold")
        for c in doc.components:
            cells = (c.kind, c.name, c.plugin, c.distribution, c.plugin_version, c.description)
            table.add_row(*(escape(str(x)) for x in cells))
        out.print(table)
    if loaded.failures:
        err.print(f"{len(loaded.failures)} plugin(s) failed to load (see the warnings above)")
