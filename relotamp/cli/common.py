"""Shared CLI plumbing: error reporting with exit codes, consoles, safe file writing."""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from relotamp.errors import InputError, RelotampError

out = Console(emoji=False, width=None if sys.stdout.isatty() else 160)
err = Console(stderr=True, emoji=False, width=None if sys.stderr.isatty() else 160)

F = TypeVar("F", bound=Callable[..., Any])


class LineProgress:
    """`rich.progress.Progress`'s calls used here, for a stderr that is not a terminal (a CI
    log, `nohup`): rich redraws its bar in place and so prints nothing until the end there;
    this prints one plain line per `every` seconds, and the last one."""

    def __init__(self, console: Console, every: float = 30.0):
        self.console, self.every = console, every
        self._tasks: dict[int, dict[str, Any]] = {}

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        for task in self._tasks.values():
            if task["printed"] != task["done"]:
                self._print(task)

    def add_task(self, description: str, total: int) -> int:
        self._tasks[len(self._tasks)] = {
            "description": description,
            "total": total,
            "done": 0,
            "printed": -1,
            "start": time.monotonic(),
            "last": float("-inf"),
        }
        return len(self._tasks) - 1

    def update(self, task_id: int, advance: int = 0, description: str | None = None) -> None:
        task = self._tasks[task_id]
        task["done"] += advance
        if description is not None:
            task["description"] = description
        now = time.monotonic()
        if now - task["last"] >= self.every or task["done"] >= task["total"]:
            task["last"] = now
            self._print(task)

    def _print(self, task: dict[str, Any]) -> None:
        task["printed"] = task["done"]
        elapsed = time.monotonic() - task["start"]
        self.console.print(
            f"{task['description']}: {task['done']}/{task['total']} after {elapsed:.0f} s", highlight=False
        )


def progress_bar() -> Any:
    """The progress bar of every long command, on stderr: description, bar, N/M, elapsed, ETA
    (plain periodic lines when stderr is not a terminal)."""
    if not err.is_terminal:
        return LineProgress(err)
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=err,
    )


def reports_errors(func: F) -> F:
    """Turn relotamp errors into a message on stderr and the error's exit code."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except RelotampError as exc:
            err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            err.print("interrupted")
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]


def write_new_file(path: Path, text: str, force: bool) -> None:
    """Write `text`, refusing to replace an existing file unless `force`."""
    if path.exists() and not force:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def is_tty() -> bool:
    return sys.stderr.isatty()
