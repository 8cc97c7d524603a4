"""The limits on what relotamp reads: every input is refused past them with exit code 2
and a message naming the field (or file) and the limit, in bounded time and memory.

One frozen `Limits` holds the defaults below.  Override any of them with the environment
variable `RELOTAMP_LIMITS`, a comma-separated list of `NAME=VALUE` (it reaches `relotamp
bench` workers too), e.g.

    RELOTAMP_LIMITS=max_objects=20000,max_file_bytes=200000000 relotamp validate big.yaml

or, in code, `with override(max_objects=20000): ...`.  `current()` is the active set.
docs/task-files.md lists the limits for users.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, fields, replace

from relotamp.errors import InputError

ENV_LIMITS = "RELOTAMP_LIMITS"


@dataclass(frozen=True)
class Limits:
    """Every limit on input, with its default (see docs/task-files.md, "Limits")."""

    #: size of a task file (YAML, JSON, ReloPush), bytes (YAML that the libyaml fast path
    #: declines is read by ruamel in pure Python: 8 MiB of it take about 10 s)
    max_file_bytes: int = 8 * 1024 * 1024
    #: size of a plan file, bytes (JSON; a plan with every optimiser record can be large)
    max_plan_file_bytes: int = 64 * 1024 * 1024
    #: YAML: alias uses (`*name`) in one document
    yaml_max_aliases: int = 100
    #: YAML/JSON: nodes (keys, values, items) of a document, every alias expanded (an "alias
    #: bomb" is refused while it is read, before anything is expanded)
    max_nodes: int = 200_000
    #: YAML/JSON/plan: nesting depth of mappings and sequences
    max_depth: int = 64
    #: largest room side (m): workspace width and height
    max_room_size: float = 1000.0
    #: smallest map resolution (m); also the smallest robot length and turning radius
    min_resolution: float = 0.001
    #: smallest object (m): a square's side, and an object's extent
    min_object_size: float = 0.001
    #: the largest magnitude of any number in a task file (coordinates, masses, frictions,
    #: budgets, angles in rad, options are not checked)
    max_abs_number: float = 1e6
    #: objects (and so goals) in a task
    max_objects: int = 5000
    #: vertices of an object polygon, and a ReloPush `n_side`
    max_polygon_vertices: int = 1000
    #: pieces (arcs and straights) in a plan, over all actions
    max_plan_pieces: int = 20_000
    #: samples a plan may need at the verifier's/exporter's spacing (1e6 at 1 cm = 10 km)
    max_plan_samples: int = 2_000_000
    #: task-file errors printed before "... and N more"
    max_reported_issues: int = 20

    def describe(self) -> list[tuple[str, str]]:
        """(name, value) of every limit, for docs and `--help` texts."""
        return [(f.name, f"{getattr(self, f.name):g}") for f in fields(self)]


DEFAULTS = Limits()
_override: Limits | None = None
_env_cache: tuple[str, Limits] | None = None


def parse_limits(text: str, base: Limits = DEFAULTS, source: str = ENV_LIMITS) -> Limits:
    """'max_objects=20000,max_depth=100' -> `base` with those limits replaced."""
    known = {f.name: f.type for f in fields(Limits)}
    changes: dict[str, float | int] = {}
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in known:
            raise InputError(
                f"{source}: {item!r} is not NAME=VALUE with a known limit; limits: {', '.join(sorted(known))}"
            )
        try:
            number = float(value)
        except ValueError:
            raise InputError(f"{source}: {name}={value!r} is not a number") from None
        if not math.isfinite(number) or number <= 0:
            raise InputError(f"{source}: {name} must be a positive finite number, got {value!r}")
        if known[name] in ("int", int):
            if number != int(number):
                raise InputError(f"{source}: {name} must be a whole number, got {value!r}")
            number = int(number)
        changes[name] = number
    return replace(base, **changes)


def current() -> Limits:
    """The active limits: an `override()` in force, else the defaults with `RELOTAMP_LIMITS`."""
    global _env_cache
    if _override is not None:
        return _override
    text = os.environ.get(ENV_LIMITS, "")
    if not text:
        return DEFAULTS
    if _env_cache is None or _env_cache[0] != text:
        _env_cache = (text, parse_limits(text))
    return _env_cache[1]


@contextlib.contextmanager
def override(**changes: float | int) -> Iterator[Limits]:
    """Run a block with some limits changed (tests, or a program reading large inputs)."""
    global _override
    previous = _override
    _override = replace(current(), **changes)
    try:
        yield _override
    finally:
        _override = previous


def limit_error(what: str, value: object, name: str, limit: object) -> str:
    """The one wording of a limit hit: the field, its value and the limit's name and value."""
    return f"{what} is {value}; the limit is {limit} ({name}; raise it with {ENV_LIMITS}={name}=N)"
