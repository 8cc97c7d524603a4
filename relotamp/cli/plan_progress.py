"""What `relotamp plan` shows while it searches: elapsed time, objects placed (the depth of
the node being searched) and the most placed so far, DFS nodes and backtracks.  Redrawn in
place on a terminal; off a terminal (a pipe, a CI log) one line every few seconds, as the
benchmark's progress does."""

from __future__ import annotations

import threading
import time
from typing import Any

from rich.markup import escape

from relotamp.cli.common import err

#: seconds between the lines printed when stderr is not a terminal
LINE_EVERY = 5.0


def progress_text(label: str, elapsed: float, progress: Any | None, budget: float | None) -> str:
    """'planning three_blocks: 12 s of 60 s · placed 2/3 (best 3) · 40 DFS nodes, 5 backtracks'."""
    of = f" of {budget:g} s" if budget is not None else ""
    text = f"planning {label}: {elapsed:.0f} s{of}"
    if progress is None:
        return text
    text += f" · placed {progress.placed}/{progress.n_objects} (best {progress.best})"
    s = progress.stats
    if s is not None and (s.dfs_nodes or s.backtracks):
        text += f" · {s.dfs_nodes} DFS nodes, {s.backtracks} backtracks"
    return text


class PlanProgress:
    """`with PlanProgress(label, budget) as watch: plan_task(..., progress=watch)`."""

    def __init__(self, label: str, budget: float | None, every: float = LINE_EVERY):
        self.label, self.budget, self.every = label, budget, every
        self.latest: Any | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._status: Any = None
        self._start = time.monotonic()

    def __call__(self, progress: Any) -> None:  # the planner's callback, after each step
        self.latest = progress

    def text(self) -> str:
        return progress_text(self.label, time.monotonic() - self._start, self.latest, self.budget)

    def __enter__(self) -> PlanProgress:
        self._start = time.monotonic()
        if err.is_terminal:
            self._status = err.status(escape(self.text()), spinner="dots")
            self._status.__enter__()
            self._thread = threading.Thread(target=self._redraw, args=(0.2,), daemon=True)
        else:
            self._thread = threading.Thread(target=self._lines, daemon=True)
        self._thread.start()
        return self

    def _redraw(self, every: float) -> None:
        while not self._stop.wait(every):
            self._status.update(escape(self.text()))

    def _lines(self) -> None:
        while not self._stop.wait(self.every):
            err.print(self.text(), markup=False, highlight=False)

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._status is not None:
            self._status.__exit__(None, None, None)
