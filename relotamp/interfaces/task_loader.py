"""Task loader interface: foreign multi-task formats (e.g. the ReloPush text format)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any


class TaskLoader(ABC):
    """Reads task documents from a file format relotamp does not own.

    Contract: `count(path)` is the number of tasks in the file; `load(path, index)` returns
    `(document, line)` where `document` is a plain dict in the task-file schema (version 1)
    and `line` the 1-based line it came from (for error messages).  Both raise
    `relotamp.errors.TaskFileError` (with the line and the broken rule) for malformed input,
    never a bare exception.
    """

    #: lower-case file suffixes this loader claims, e.g. (".txt",)
    suffixes: tuple[str, ...] = ()
    #: source prefixes this loader claims, e.g. ("scenario",) for `scenario:NAME#N`; such a
    #: loader gets `Path(NAME)` (the text between the prefix and '#') instead of a file path
    schemes: tuple[str, ...] = ()

    @abstractmethod
    def count(self, path: Path) -> int:
        """Number of tasks in the file."""

    @abstractmethod
    def load(self, path: Path, index: int) -> tuple[dict[str, Any], int]:
        """Task `index` (0-based) as a task-file document and its line number."""
