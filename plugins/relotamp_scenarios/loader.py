"""`scenario:NAME#N` -> instance N of scenario NAME (see `relotamp.bench.scenarios`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from relotamp.interfaces.task_loader import TaskLoader


class ScenarioLoader(TaskLoader):
    """Claims the `scenario:` prefix; NAME is a registered scenario name (or a scenario path)."""

    schemes = ("scenario",)

    def count(self, path: Path) -> int:
        from relotamp.bench.scenarios import resolve_scenario

        return resolve_scenario(str(path)).n_instances

    def load(self, path: Path, index: int) -> tuple[dict[str, Any], int]:
        from relotamp.bench.scenarios import resolve_scenario

        return resolve_scenario(str(path)).document(index), index + 1
