"""Progress of long commands in a log (stderr not a terminal): plain periodic lines."""

from __future__ import annotations

import io

from rich.console import Console

from relotamp.cli.common import LineProgress


def _console() -> tuple[Console, io.StringIO]:
    buffer = io.StringIO()
    return Console(file=buffer, width=160, force_terminal=False), buffer


def test_prints_the_first_update_the_last_and_none_in_between_within_the_period():
    console, buffer = _console()
    with LineProgress(console, every=3600) as progress:
        bar = progress.add_task("0 verified / 0 done", total=5)
        for i in range(1, 6):
            progress.update(bar, advance=1, description=f"{i} verified / {i} done")
    lines = buffer.getvalue().splitlines()
    assert [line.split(" after ")[0] for line in lines] == ["1 verified / 1 done: 1/5", "5 verified / 5 done: 5/5"]


def test_prints_every_update_when_the_period_has_passed_and_the_state_at_an_early_exit():
    console, buffer = _console()
    with LineProgress(console, every=0.0) as progress:
        bar = progress.add_task("planning", total=10)
        progress.update(bar, advance=1)
        progress.update(bar, advance=1)
    assert [line.split(" after ")[0] for line in buffer.getvalue().splitlines()] == ["planning: 1/10", "planning: 2/10"]
    console, buffer = _console()
    with LineProgress(console, every=3600) as progress:  # interrupted after 3 of 10
        bar = progress.add_task("planning", total=10)
        for _ in range(3):
            progress.update(bar, advance=1)
    assert [line.split(" after ")[0] for line in buffer.getvalue().splitlines()] == ["planning: 1/10", "planning: 3/10"]
