"""Viewer interface: showing a task, a PT-graph and a plan (e.g. Meshcat)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


class Viewer(ABC):
    """Draws the room, objects, goals, robot and (optionally) a plan with its animation.

    Contract: `show` serves live and returns the URL; `export_html` writes one
    self-contained file and never overwrites an existing file unless `overwrite`.
    A viewer that can show an executed run beside the plan (`relotamp view --run`) sets
    `supports_run` and takes `run=` (a `relotamp.run_record.ExecutedRun`) in both.
    """

    supports_run: bool = False

    @abstractmethod
    def show(self, task: Task, plan: Plan | None = None) -> str:
        """Serve the scene live; return its URL."""

    @abstractmethod
    def export_html(self, task: Task, plan: Plan | None, path: Path, overwrite: bool = False) -> Path:
        """Write a self-contained HTML page of the scene."""
