"""The conventions every command follows, in one place (docs/cli.md):

* `-o/--output` is always a file and `--out-dir` always a directory; the old spellings
  stay as hidden options that warn (`renamed`);
* a plural choice is one option, repeatable or a comma list (`--method a,b --method c`);
* `--json` prints one JSON document on stdout and the human text on stderr (`emit_json`);
* help metavars name the value (`SECONDS`, `FILE`, `DIR`), never a Python type (`Command`).
"""

from __future__ import annotations

import json
import sys
import warnings
from typing import Any, TypeVar

from typer.core import TyperCommand, TyperGroup

from relotamp.errors import InputError

T = TypeVar("T")

#: option name -> the metavar its help shows
METAVARS = {
    "budget": "SECONDS",
    "grace": "SECONDS",
    "replan_budget": "SECONDS",
    "pose_timeout": "SECONDS",
    "duration": "SECONDS",
    "dt": "SECONDS",
    "seed": "SEED",
    "method": "METHOD",
    "methods": "METHOD",
    "check": "METHOD",
    "jobs": "N",
    "repeats": "N",
    "index": "N",
    "instance": "N",
    "layout": "N",
    "max_replans": "N",
    "objects": "M",
    "layouts": "K",
    "perturbations": "N",
    "instances": "START:STOP",
    "option": "COMPONENT.NAME=VALUE",
    "port": "PORT",
    "url": "URL",
    "dpi": "DPI",
    "window": "WxH",
    "speed": "M/S",
    "spacing": "METRES",
    "position_tol": "METRES",
    "start_tol": "METRES",
    "object_tol": "METRES",
    "max_cross_track": "METRES",
    "bounds_margin": "METRES",
    "noise": "METRES",
    "heading_tol": "RADIANS",
    "start_heading_tol": "RADIANS",
    "object_heading_tol": "RADIANS",
    "heading_noise": "RADIANS",
    "tolerance": "METRES[,RADIANS]",
    "frame": "X,Y,THETA",
    "start": "X,Y[,THETA]",
    "rate": "HZ",
    "min_pose_rate": "HZ",
    "time_scale": "FACTOR",
    "speedup": "FACTOR",
    "kind": "KIND",
    "budget_clock": "wall|cpu",
    "viewer": "NAME",
    "optimizer": "NAME",
    "sequencer": "NAME",
    "transit": "NAME",
    "clearing": "NAME",
    "controller": "NAME",
    "simulator": "NAME",
    "runner": "NAME",
    "primitive": "NAME",
    "camera": "top|3d",
    "physics": "kinematic|drake",
    "landscape": "OBJECT|N",
    "name": "NAME",
    "title": "TEXT",
    "ray_address": "HOST:PORT",
    "task": "TASK",
    "fault": "KIND[:ARGS]@[+]T",
    "sizes": "N[,N…]",
    "scenarios": "SCENARIO[,…]",
}

#: parameter names whose Path is a directory
DIRECTORY_PARAMS = {"out_dir", "directory", "output_dir", "legacy_out_dir"}


#: the option's value type (typer's name of it) -> metavar, for options not in METAVARS
TYPE_METAVARS = {"Path": "FILE", "float": "NUMBER", "int": "INTEGER", "str": "TEXT"}


def _metavar(param: Any) -> str:
    """The metavar of an option that has none: by its name, else by its type."""
    name = param.name or ""
    if name in METAVARS:
        return METAVARS[name]
    kind = param.bare_type().removeprefix("list[").removesuffix("]")
    if kind == "Path" and name in DIRECTORY_PARAMS:
        return "DIR"
    return TYPE_METAVARS.get(kind, "TEXT")


def name_metavars(params: list[Any]) -> None:
    """Give every option a metavar that names its value; a flag shows none, and an argument
    only its name (TASK), not a Python type next to it."""
    for param in params:
        if param.param_type_name == "argument":
            param.display_type_rich = lambda ctx: None
        elif param.metavar is None:
            param.metavar = "" if param.is_flag or param.count else _metavar(param)


class Command(TyperCommand):
    """A typer command whose help shows `--budget SECONDS`, `-o FILE`, and no `<bool>`."""

    def get_params(self, ctx: Any) -> list[Any]:
        params = super().get_params(ctx)
        name_metavars(params)
        return params


class Group(TyperGroup):
    """A typer group (the app, `scenarios`) with the same metavars as `Command`."""

    def get_params(self, ctx: Any) -> list[Any]:
        params = super().get_params(ctx)
        name_metavars(params)
        return params


#: every command's context: `-h` as well as `--help`
CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"]}


def renamed(new: T | None, old: T | None, new_flag: str, old_flag: str, default: T | None = None) -> T | None:
    """The value of an option whose old spelling `old_flag` is kept, hidden, for a release:
    the old one warns (deprecated) and may not be combined with the new one."""
    if old is None or old == [] or old == ():
        return default if new is None else new
    if new is not None and new != [] and new != default:
        raise InputError(f"{old_flag} is the old spelling of {new_flag}; give only {new_flag}")
    warnings.warn(f"{old_flag} is deprecated and will be removed; use {new_flag}", FutureWarning, stacklevel=2)
    return old


def split_list(values: list[str] | str | None, option: str) -> list[str]:
    """A repeatable option that also takes comma lists -> its distinct values, in order."""
    if values is None:
        return []
    items = [values] if isinstance(values, str) else list(values)
    names = [part.strip() for item in items for part in item.split(",")]
    names = list(dict.fromkeys(n for n in names if n))
    if not names and items:
        raise InputError(f"{option}: no value given")
    return names


def parse_seeds(values: list[str] | str | None, option: str = "--seed") -> list[int]:
    """`--seed 0 --seed 3`, `--seed 0,1,2` or `--seed 0:5` -> distinct non-negative seeds."""
    from relotamp.bench.planning import parse_range

    seeds: list[int] = []
    for part in split_list(values, option):
        if ":" in part:
            seeds.extend(parse_range(part))
            continue
        try:
            seeds.append(int(part))
        except ValueError:
            raise InputError(f"{option} {part!r}: expected integers like 0,1,2 or a range 0:5") from None
    for seed in seeds:
        check_seed(seed, option)
    return list(dict.fromkeys(seeds))


def check_seed(seed: int | None, option: str = "--seed") -> int | None:
    """A seed is a non-negative integer (the task schema's rule), checked before any work."""
    if seed is not None and seed < 0:
        raise InputError(f"{option} must be a non-negative integer, got {seed}")
    return seed


def emit_json(doc: Any) -> None:
    """Print one JSON document (a pydantic model or plain data) on stdout, newline-terminated."""
    data = doc.model_dump(mode="json") if hasattr(doc, "model_dump") else doc
    sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")
    sys.stdout.flush()
