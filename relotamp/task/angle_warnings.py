"""Headings that are legal but probably a mistake: |θ| > 2π is most often degrees written
without "deg" (a heading of 90 means 90 rad, 5156 degrees).  The task still loads; the
loader warns with the field's path, so a user sees it before planning."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

from pydantic import BaseModel

#: headings outside [-LIMIT, LIMIT] (rad) get a warning
LIMIT = 2 * math.pi


def _walk(node: Any, path: str) -> Iterator[tuple[str, Any]]:
    if isinstance(node, BaseModel):
        yield path, node
        for name in type(node).model_fields:
            yield from _walk(getattr(node, name), f"{path}.{name}" if path else name)
    elif isinstance(node, list | tuple):
        for i, item in enumerate(node):
            yield from _walk(item, f"{path}[{i}]")


def _headings(node: Any, path: str) -> Iterator[tuple[str, float]]:
    fields = type(node).model_fields
    if {"x", "y", "theta"} <= set(fields):
        yield f"{path}.theta", node.theta
    for i, value in enumerate(getattr(node, "orientations", None) or ()):
        yield f"{path}.orientations[{i}]", value


def unusual_angles(task: BaseModel) -> list[str]:
    """One message per heading of `task` (a pose's θ, a goal's accepted orientations)
    outside [-2π, 2π]."""
    found = []
    for path, node in _walk(task, ""):
        for where, theta in _headings(node, path):
            if isinstance(theta, float) and math.isfinite(theta) and abs(theta) > LIMIT:
                found.append(
                    f"{where} = {theta:g} rad lies outside [-2π, 2π] ({math.degrees(theta):.0f} deg); "
                    f'if you meant degrees, write "{theta:g} deg"'
                )
    return found
