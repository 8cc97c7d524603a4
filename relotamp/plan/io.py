"""Reading and writing plan files (JSON, plan schema version 1).

`load_plan` reports a malformed file as an `InputError` (exit code 2) that names the file,
the line and column of a JSON syntax error or the field path of each schema problem, without
pydantic's documentation links or a traceback.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from relotamp.errors import InputError, Issue
from relotamp.plan.model import PLAN_SCHEMA_VERSION, Plan
from relotamp.validation_messages import issue_from_error

_MESSAGES = {
    "extra_forbidden": f"unknown field (not part of plan schema version {PLAN_SCHEMA_VERSION}; check the spelling)",
    "missing": "required field is missing",
}


class _NonFinite(ValueError):
    pass


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _NonFinite(f"number {text} is out of range")
    return value


def _reject_constant(name: str) -> float:
    raise _NonFinite(f"{name} is not allowed; plan numbers must be finite")


def _issue(err: dict[str, Any]) -> Issue:
    return issue_from_error(err, _MESSAGES)


def plan_from_document(data: Any, source: str) -> Plan:
    """Validate a parsed JSON document into a `Plan`, or raise `InputError` naming every issue."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: a plan file must hold a JSON object at the top level, got {type(data).__name__}")
    version = data.get("version", PLAN_SCHEMA_VERSION)
    if version != PLAN_SCHEMA_VERSION:
        raise InputError(
            f"{source}: plan schema version {version!r} is not supported "
            f"(this relotamp reads version {PLAN_SCHEMA_VERSION})"
        )
    try:
        return Plan.model_validate(data)
    except ValidationError as exc:
        issues = [_issue(e) for e in exc.errors()]
    lines = "\n".join("  " + i.format(source) for i in issues)
    raise InputError(f"{source}: not a valid plan, {len(issues)} problem(s)\n{lines}")


def load_plan(path: str | Path) -> Plan:
    """Read and validate a plan file; `InputError` with a clear message if that fails."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a directory, expected a plan file (JSON)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (expected a JSON plan)") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        data = json.loads(text, parse_float=_finite_float, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}") from None
    except _NonFinite as exc:
        raise InputError(f"{path}: not valid plan JSON: {exc}") from None
    return plan_from_document(data, str(path))


def plan_json(plan: Plan) -> str:
    """The canonical file text of a plan (indented JSON, trailing newline)."""
    return plan.model_dump_json(indent=2) + "\n"


def save_plan(plan: Plan, path: str | Path, force: bool = False) -> None:
    """Write `plan` as JSON; refuses to replace an existing file unless `force`."""
    path = Path(path)
    if path.exists() and not force:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(plan_json(plan), encoding="utf-8")
