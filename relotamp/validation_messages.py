"""Pydantic validation errors as relotamp `Issue`s: field paths in user terms, plain
messages, no documentation links.  Shared by task and plan files."""

from __future__ import annotations

from typing import Any

from relotamp.errors import Issue

_PREFIXES = ("Value error, ", "Assertion failed, ")


def format_loc(loc: tuple[Any, ...]) -> str:
    """('objects', 2, 'pose') -> 'objects[2].pose'."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def field_loc(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """Drop pydantic's internal location parts (validator and union-branch names)."""
    return tuple(
        p
        for p in loc
        if not (isinstance(p, str) and (p.startswith(("function-", "tagged-union", "literal")) or "[" in p))
    )


def issue_from_error(err: dict[str, Any], messages: dict[str, str], line: int | None = None) -> Issue:
    """One pydantic error dict -> an `Issue` (message overrides by error type in `messages`)."""
    msg = messages.get(err["type"], err["msg"])
    for prefix in _PREFIXES:
        if msg.startswith(prefix):
            msg = msg[len(prefix) :]
    if err["type"] != "missing" and "input" in err and not isinstance(err["input"], dict | list):
        msg = f"{msg} (got {err['input']!r})"
    return Issue(format_loc(field_loc(err["loc"])), msg, line)
