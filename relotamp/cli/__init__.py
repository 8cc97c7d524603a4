"""The `relotamp` command line (typer).  Commands import heavy modules only when they run."""
