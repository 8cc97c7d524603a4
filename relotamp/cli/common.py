"""Shared CLI plumbing: error reporting with exit codes, consoles, safe file writing."""

from __future__ import annotations

import contextlib
import errno
import functools
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from relotamp.errors import InputError, RelotampError
from relotamp.files import give_ordinary_permissions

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


#: `--debug` (or RELOTAMP_DEBUG=1): print the traceback of an error after its message
ENV_DEBUG = "RELOTAMP_DEBUG"
_debug = False


def set_debug(on: bool) -> None:
    global _debug
    _debug = on


def debugging() -> bool:
    return _debug or os.environ.get(ENV_DEBUG, "").strip().lower() in {"1", "true", "yes", "on"}


def _traceback(exc: BaseException) -> None:
    import traceback

    err.print("".join(traceback.format_exception(exc)).rstrip(), markup=False, highlight=False, soft_wrap=True)


def reports_errors(func: F) -> F:
    """Turn relotamp errors into a message on stderr and the error's exit code; anything
    else into an "internal error" message (exit 1), the traceback only with `--debug`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except RelotampError as exc:
            if debugging():
                _traceback(exc)
            err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            err.print("interrupted")
            raise typer.Exit(130) from None
        except Exception as exc:  # noqa: BLE001 - a user never sees a bare traceback
            if type(exc).__module__.split(".")[0] in ("typer", "click"):  # Exit, Abort, usage errors
                raise
            if debugging():
                _traceback(exc)
            hint = "" if debugging() else "; run with --debug for the traceback"
            err.print(
                f"[bold red]internal error:[/] {escape(type(exc).__name__)}: {escape(str(exc))}{hint} "
                "(a relotamp bug: please report it)",
                highlight=False,
                soft_wrap=True,
            )
            raise typer.Exit(1) from None

    return wrapper  # type: ignore[return-value]


def _os_reason(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "file name too long"
    return exc.strerror or str(exc)


def check_output_path(path: Path, force: bool, option: str = "", directory: bool = False, append: bool = False) -> None:
    """Refuse, before any work, an output the command could not write: an existing file
    without `force`, a directory where a file is wanted (or the reverse), a name too long,
    a folder that cannot be created or written to.  `option` names the flag in the message;
    `append`: an existing file is appended to (a JSONL log), so it needs no `force`."""
    label = f"{option} {path}" if option else str(path)
    try:
        exists = path.exists() or path.is_symlink()
    except OSError as exc:
        raise InputError(f"{label}: cannot write: {_os_reason(exc)}") from None
    if any(len(part.encode("utf-8", "surrogateescape")) > 255 for part in path.parts):
        raise InputError(f"{label}: cannot write: file name too long (more than 255 bytes)")
    if exists:
        if directory and not path.is_dir():
            raise InputError(f"{label}: exists and is not a directory")
        if not directory and path.is_dir():
            raise InputError(f"{label}: is a directory; give a file name")
        if not directory and not force and not append:
            raise InputError(f"{label}: exists; pass --force to overwrite it")
    folder = path if directory and exists else path.parent
    ancestor = folder
    while not ancestor.exists():
        if ancestor.parent == ancestor:
            break
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"{label}: cannot write: {ancestor} is not a directory")
    try:  # a real probe: os.access says yes to root on a read-only file system
        with tempfile.TemporaryFile(dir=ancestor, prefix=".relotamp-probe-"):
            pass
    except OSError as exc:
        raise InputError(f"{label}: cannot write in {ancestor}: {_os_reason(exc)}") from None
    if append and exists and not os.access(path, os.W_OK):
        raise InputError(f"{label}: cannot append to it: permission denied")


class Outputs:
    """The output files of one command: each checked by `add` before any work starts,
    written to a temporary name in its own folder, and renamed into place by `commit`
    only when every one was written, so a failed command leaves the old files or nothing.

        outputs = Outputs(force)
        outputs.add(output, "-o")              # before the work
        ...
        outputs.write_text(output, text)        # or: with outputs.writing(path) as tmp: lib.save(tmp)
        outputs.commit()                        # all or none
    """

    def __init__(self, force: bool = False):
        self.force = force
        self._wanted: dict[Path, str] = {}
        self._staged: dict[Path, Path] = {}

    def add(self, path: Path | None, option: str = "") -> Path | None:
        """Check `path` (None: the option was not given) and remember it; returns it."""
        if path is None:
            return None
        path = Path(path)
        if path in self._wanted:
            raise InputError(f"{option} {path}: the same file is given for {self._wanted[path]} too")
        check_output_path(path, self.force, option)
        self._wanted[path] = option
        return path

    def temp_path(self, path: Path) -> Path:
        """A fresh temporary file next to `path` (the folder is created) to write into."""
        path = Path(path)
        option = self._wanted.get(path, "")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            # the final suffix stays last: writers that pick the format by it (figures) still can
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem[:100]}.tmp-", suffix=path.suffix[:20], dir=path.parent)
        except OSError as exc:
            self.discard()
            raise InputError(f"{option} {path}: cannot write: {_os_reason(exc)}".strip()) from None
        os.close(fd)
        give_ordinary_permissions(tmp)
        self._staged[path] = Path(tmp)
        return Path(tmp)

    @contextlib.contextmanager
    def writing(self, path: Path) -> Iterator[Path]:
        """`with outputs.writing(path) as tmp:` write `tmp`; discarded with the rest on error."""
        tmp = self.temp_path(path)
        try:
            yield tmp
        except InputError as exc:  # a writer's message names the file the user gave
            self.discard()
            if type(exc) is InputError and str(tmp) in str(exc):
                raise InputError(str(exc).replace(str(tmp), str(path))) from None
            raise
        except BaseException:
            self.discard()
            raise

    def write_text(self, path: Path, text: str) -> None:
        with self.writing(path) as tmp:
            try:
                tmp.write_text(text, encoding="utf-8")
            except OSError as exc:
                raise InputError(f"{path}: cannot write: {_os_reason(exc)}") from None

    def commit(self) -> list[Path]:
        """Rename every staged file into place; returns the paths written."""
        done = []
        try:
            for path, tmp in list(self._staged.items()):
                if path.exists() and not self.force:  # appeared while the command ran
                    raise InputError(f"{path}: exists (created while this command ran); pass --force to overwrite it")
                os.replace(tmp, path)
                del self._staged[path]
                done.append(path)
        except OSError as exc:
            self.discard()
            raise InputError(f"{path}: cannot write: {_os_reason(exc)}") from None
        except BaseException:
            self.discard()
            raise
        return done

    def discard(self) -> None:
        """Remove every staged temporary file (nothing reaches its final name)."""
        for tmp in self._staged.values():
            with contextlib.suppress(OSError):
                tmp.unlink()
        self._staged.clear()

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.discard()  # whatever was not committed


def write_new_file(path: Path, text: str, force: bool) -> None:
    """Write `text` atomically, refusing to replace an existing file unless `force`."""
    with Outputs(force) as outputs:
        outputs.add(Path(path))
        outputs.write_text(Path(path), text)
        outputs.commit()


def check_budget(budget: float | None, budget_clock: str = "wall") -> None:
    """--budget and --budget-clock, checked before any work (for every command that plans)."""
    from relotamp.clock import CLOCKS

    if budget is not None and not (math.isfinite(budget) and budget > 0):
        raise InputError(f"--budget must be positive and finite (seconds), got {budget:g}")
    if budget_clock not in CLOCKS:
        raise InputError(f"--budget-clock must be one of {', '.join(CLOCKS)}, got {budget_clock!r}")


def is_tty() -> bool:
    return sys.stderr.isatty()
