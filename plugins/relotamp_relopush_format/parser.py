"""The ReloPush text format (DESIGN.md §8), one instance per line:

    mo:name,x,y,th,n_side;...!robot:x,y,yaw!goal:name,x,y,th,n_side;...!assign:obj,goal;...

Metres and radians; `n_side` is the number of pushing faces.  Objects are the benchmark's
0.15 m blocks: a square when n_side is 4, otherwise a regular n-gon of the same apothem.
Hand-written because no library reads this format.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

from relotamp import limits
from relotamp.errors import Issue, TaskFileError
from relotamp.inputs import read_text_input
from relotamp.interfaces.task_loader import TaskLoader

BLOCK_SIDE = 0.15
SECTIONS = ("mo", "robot", "goal", "assign")


#: a decimal number as the published files write them (no '1_0', 'inf', 'nan' or hex)
_NUMBER_RE = re.compile(r"[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?", re.ASCII)


def _number(text: str, what: str, source: str, line: int) -> float:
    if not _NUMBER_RE.fullmatch(text):
        raise TaskFileError(source, [Issue(what, f"expected a decimal number, got {text[:40]!r}", line)])
    value = float(text)
    if not math.isfinite(value):
        raise TaskFileError(source, [Issue(what, f"expected a finite number, got {text!r}", line)])
    return value


def _shape(n_side: int) -> dict[str, Any]:
    if n_side == 4:
        return {"square": BLOCK_SIDE}
    apothem = BLOCK_SIDE / 2
    circum = apothem / math.cos(math.pi / n_side)
    # vertices between faces so that face 0's outward normal is +x, as for the square
    return {
        "vertices": [
            [circum * math.cos(math.pi / n_side * (2 * k + 1)), circum * math.sin(math.pi / n_side * (2 * k + 1))]
            for k in range(n_side)
        ]
    }


def parse_line(text: str, source: str = "<relopush>", line: int = 1) -> dict[str, Any]:
    """One ReloPush line -> a task-file document (schema version 1)."""
    text = text.strip()
    if not text:
        raise TaskFileError(source, [Issue("", "empty line: expected 'mo:...!robot:...!goal:...!assign:...'", line)])
    parts = text.split("!")
    found: dict[str, str] = {}
    for part in parts:
        key, sep, body = part.partition(":")
        if not sep or key not in SECTIONS:
            raise TaskFileError(
                source, [Issue("", f"unknown section {part[:20]!r}; expected sections {', '.join(SECTIONS)}", line)]
            )
        if key in found:
            raise TaskFileError(source, [Issue(key, "section appears twice", line)])
        found[key] = body
    missing = [s for s in SECTIONS if s not in found]
    if missing:
        raise TaskFileError(source, [Issue("", f"truncated line: missing section(s) {', '.join(missing)}", line)])

    def records(key: str, width: int) -> list[list[str]]:
        out = []
        lim = limits.current()
        for k, rec in enumerate(r for r in found[key].split(";") if r.strip()):
            if k >= lim.max_objects:
                message = limits.limit_error(f"the number of {key} records", "larger", "max_objects", lim.max_objects)
                raise TaskFileError(source, [Issue(key, message, line)])
            fields = rec.split(",")
            if len(fields) != width:
                raise TaskFileError(
                    source,
                    [
                        Issue(
                            f"{key}[{k}]", f"expected {width} comma-separated fields, got {len(fields)}: {rec!r}", line
                        )
                    ],
                )
            out.append([f.strip() for f in fields])
        if not out:
            raise TaskFileError(source, [Issue(key, "section is empty", line)])
        return out

    def pose(fields: list[str], where: str) -> list[float]:
        return [_number(f, where, source, line) for f in fields]

    def n_side(text: str, where: str) -> int:
        value = _number(text, where, source, line)
        if value != int(value) or value < 3:
            raise TaskFileError(source, [Issue(where, f"n_side must be an integer >= 3, got {text!r}", line)])
        lim = limits.current()
        if value > lim.max_polygon_vertices:
            message = limits.limit_error("n_side", text, "max_polygon_vertices", lim.max_polygon_vertices)
            raise TaskFileError(source, [Issue(where, message, line)])
        return int(value)

    objects, shapes = [], {}
    for k, (name, x, y, th, ns) in enumerate(records("mo", 5)):
        shapes[name] = _shape(n_side(ns, f"mo[{k}].n_side"))
        objects.append({"name": name, "shape": shapes[name], "pose": pose([x, y, th], f"mo[{k}]")})
    robot_fields = found["robot"].split(",")
    if len(robot_fields) != 3:
        raise TaskFileError(source, [Issue("robot", f"expected x,y,yaw, got {found['robot']!r}", line)])
    goals = []
    for k, (name, x, y, th, ns) in enumerate(records("goal", 5)):
        n_side(ns, f"goal[{k}].n_side")
        goals.append({"name": name, "pose": pose([x, y, th], f"goal[{k}]")})
    assignment: dict[str, str] = {}
    for k, (obj, goal) in enumerate(records("assign", 2)):
        if obj in assignment:
            raise TaskFileError(source, [Issue(f"assign[{k}]", f"object '{obj}' is assigned twice", line)])
        assignment[obj] = goal
    return {
        "version": 1,
        "name": f"{Path(source.split('#')[0]).stem}#{line - 1}",
        "robot": {"start": pose(robot_fields, "robot")},
        "objects": objects,
        "goals": goals,
        "assignment": assignment,
    }


def read_lines(path: Path) -> list[str]:
    """Non-empty lines of a ReloPush file (the published files have no trailing newline)."""
    text = read_text_input(path, "ReloPush text file")  # drops a byte-order mark; InputError if unreadable
    return [ln for ln in text.splitlines() if ln.strip()]


class ReloPushTextLoader(TaskLoader):
    """Loads `*.txt` files in the ReloPush format; entry N is line N (0-based)."""

    suffixes = (".txt",)

    def count(self, path: Path) -> int:
        return len(read_lines(path))

    def load(self, path: Path, index: int) -> tuple[dict[str, Any], int]:
        lines = read_lines(path)
        return parse_line(lines[index], f"{path}#{index}", index + 1), index + 1
