"""Angles in task files: a number in radians, or a string such as "90 deg" or "1.2 rad"."""

from __future__ import annotations

import math
import re
from typing import Annotated, Any

from pydantic import BeforeValidator, WithJsonSchema

_ANGLE_RE = re.compile(
    r"^\s*(?P<value>[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?)\s*(?P<unit>deg|degrees?|rad|radians?|°)?\s*$"
)


def parse_angle(value: Any) -> Any:
    """Convert "90 deg" / "1.5 rad" / "1.5" strings to radians; pass numbers through."""
    if isinstance(value, bool):
        raise ValueError("an angle must be a number in radians or a string like '90 deg', not a boolean")
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        match = _ANGLE_RE.match(value)
        if not match:
            raise ValueError(
                f"cannot read angle {value!r}: write radians as a number, or a string like '90 deg' or '1.57 rad'"
            )
        number = float(match.group("value"))
        unit = match.group("unit") or "rad"
        return math.radians(number) if unit.startswith("deg") or unit == "°" else number
    raise ValueError(f"an angle must be a number or a string like '90 deg', got {type(value).__name__}")


ANGLE_JSON_SCHEMA = {
    "anyOf": [
        {"type": "number"},
        {
            "type": "string",
            "pattern": r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*(deg|degrees?|rad|radians?|°)?\s*$",
        },
    ],
    "description": "radians, or a string such as '90 deg' or '1.57 rad'",
}

Angle = Annotated[float, BeforeValidator(parse_angle), WithJsonSchema(ANGLE_JSON_SCHEMA)]
