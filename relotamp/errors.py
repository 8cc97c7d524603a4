"""Exceptions that the CLI turns into clear messages and exit codes (never tracebacks)."""

from __future__ import annotations

from dataclasses import dataclass


class RelotampError(Exception):
    """Base of every error relotamp reports to a user as a message."""

    exit_code = 1


class InputError(RelotampError):
    """Bad user input (task file, CLI option, plan file): exit code 2."""

    exit_code = 2


@dataclass(frozen=True)
class Issue:
    """One problem in an input file: where it is and which rule it breaks."""

    path: str
    message: str
    line: int | None = None
    #: how many problems this issue stands for ("... and 40 more overlapping pairs": 40)
    count: int = 1

    def format(self, source: str | None = None) -> str:
        where = source or ""
        if self.line is not None:
            where = f"{where}:{self.line}" if where else f"line {self.line}"
        field = f" {self.path}:" if self.path else ""
        prefix = f"{where}:" if where else ""
        return f"{prefix}{field} {self.message}".strip()


class TaskFileError(InputError):
    """A task file that cannot be loaded; carries every issue found, each with its place."""

    def __init__(self, source: str, issues: list[Issue]):
        from relotamp.limits import current

        self.source = source
        self.issues = list(issues)
        cap = current().max_reported_issues
        keep = [k < cap or i.count > 1 for k, i in enumerate(self.issues)]  # summaries always
        shown = [i for i, kept in zip(self.issues, keep, strict=True) if kept]
        hidden = sum(i.count for i, kept in zip(self.issues, keep, strict=True) if not kept)
        lines = "\n".join("  " + i.format(source) for i in shown)
        if hidden:
            lines += f"\n  ... and {hidden} more (max_reported_issues)"
        total = sum(i.count for i in self.issues)
        super().__init__(f"{source}: {total} problem(s)\n{lines}")


class PluginError(RelotampError):
    """A plugin that is broken, missing or conflicting."""


class UnknownComponentError(PluginError, KeyError):
    """A (kind, name) lookup that found nothing; the message lists what is available."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class DuplicateComponentError(PluginError):
    """Two plugins registered the same (kind, name): a broken installation, exit code 2."""

    exit_code = 2


class ComponentError(RelotampError):
    """A component (a plugin's optimiser, transit planner, sequencer...) raised during
    planning, or returned something the planner cannot use: the run ends, exit code 1, and
    the message names the component, its plugin and distribution, and what happened."""

    def __init__(self, message: str, component: str = ""):
        super().__init__(message)
        self.component = component
