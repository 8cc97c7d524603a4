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

from relotamp import limits
from relotamp.errors import InputError, Issue
from relotamp.inputs import read_text_input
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


#: longest integer literal in a plan file (a 64-bit seed has 20 digits)
MAX_INT_DIGITS = 30


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _NonFinite(f"an integer of {len(text)} digits is too long (at most {MAX_INT_DIGITS})")
    return int(text)


def _depth(data: Any) -> int:
    """Nesting depth of a parsed JSON value (iterative: safe on any depth)."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict | list):
            deepest = max(deepest, d)
            stack.extend((v, d + 1) for v in (node.values() if isinstance(node, dict) else node))
    return deepest


def _count_pieces(data: Any) -> int:
    """Pieces of a parsed plan document, counted before validation (tolerant of any shape)."""
    n = 0
    actions = data.get("actions") if isinstance(data, dict) else None
    for a in actions if isinstance(actions, list) else []:
        segments = a.get("segments") if isinstance(a, dict) else None
        for seg in segments if isinstance(segments, list) else []:
            pieces = seg.get("pieces") if isinstance(seg, dict) else None
            n += len(pieces) if isinstance(pieces, list) else 0
    return n


def check_plan_size(plan: Plan | dict, source: str) -> None:
    """A plan within `max_plan_pieces` (the verifier's and exporter's time is linear in it)."""
    lim = limits.current()
    if isinstance(plan, dict):
        pieces = _count_pieces(plan)
    else:
        pieces = sum(len(seg.pieces) for a in plan.actions for seg in a.segments)
    if pieces > lim.max_plan_pieces:
        raise InputError(
            f"{source}: actions[*].segments[*].pieces: "
            + limits.limit_error("the number of pieces", pieces, "max_plan_pieces", lim.max_plan_pieces)
        )


def _issue(err: dict[str, Any]) -> Issue:
    return issue_from_error(err, _MESSAGES)


def plan_from_document(data: Any, source: str) -> Plan:
    """Validate a parsed JSON document into a `Plan`, or raise `InputError` naming every issue."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: a plan file must hold a JSON object at the top level, got {type(data).__name__}")
    version = data.get("version", PLAN_SCHEMA_VERSION)
    if type(version) is not int or version != PLAN_SCHEMA_VERSION:  # true == 1 in Python
        raise InputError(
            f"{source}: plan schema version {version!r} is not supported "
            f"(this relotamp reads version {PLAN_SCHEMA_VERSION})"
        )
    lim = limits.current()
    if _depth(data) > lim.max_depth:
        raise InputError(
            f"{source}: "
            + limits.limit_error("the nesting depth", f"more than {lim.max_depth}", "max_depth", lim.max_depth)
        )
    check_plan_size(data, source)  # before validating 200 000 pieces
    try:
        return Plan.model_validate(data)
    except ValidationError as exc:
        issues = [_issue(e) for e in exc.errors()]
    lines = "\n".join("  " + i.format(source) for i in issues)
    raise InputError(f"{source}: not a valid plan, {len(issues)} problem(s)\n{lines}")


def load_plan(path: str | Path) -> Plan:
    """Read and validate a plan file; `InputError` with a clear message if that fails."""
    path = Path(path)
    text = read_text_input(path, "plan file (JSON)", "max_plan_file_bytes")
    lim = limits.current()
    try:
        data = json.loads(text, parse_float=_finite_float, parse_constant=_reject_constant, parse_int=_bounded_int)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}") from None
    except _NonFinite as exc:
        raise InputError(f"{path}: not valid plan JSON: {exc}") from None
    except RecursionError:
        raise InputError(
            f"{path}: " + limits.limit_error("the nesting depth", "too deep to read", "max_depth", lim.max_depth)
        ) from None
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
