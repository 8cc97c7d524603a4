"""Export benchmark records as OMPL benchmark logs, one per scenario, for Planner Arena.

The layout is the one OMPL's `Benchmark::saveResultsToStream` writes and
`ompl_benchmark_statistics.py` (OMPL 2.0.1) reads: each scenario is an experiment, each
method a planner, each (instance, seed) run a run.  The reader is strict about a few
things, which the writer below respects: the experiment name and host name are single
tokens, the count lines end in fixed words ("planners", "enum type", ...), every run line
ends in "; ", and the setup blocks must be closed by a line starting "|>>>".
"""

from __future__ import annotations

import re
from datetime import datetime
from typing import Any

from relotamp import __version__
from relotamp.bench.ledger_read import STATUSES
from relotamp.bench.summary import instance_id, method_order, sort_key

SIGNATURE = "relotamp version "
"""First line of every log written here (read back to recognise our own files)."""

# (property line, record -> value); the names become columns of the `runs` table.
RUN_PROPERTIES: tuple[tuple[str, Any], ...] = (
    ("time REAL", lambda r: r.get("planning_time") if r.get("planning_time") is not None else r.get("wall_time")),
    ("solved BOOLEAN", lambda r: r["status"] == "success"),
    ("status ENUM", lambda r: STATUSES.index(r["status"])),
    ("cpu time REAL", lambda r: r.get("cpu_time")),
    ("wall time REAL", lambda r: r.get("wall_time")),
    ("pushing length REAL", lambda r: r.get("pushing_length")),
    ("path length REAL", lambda r: r.get("path_length")),
    ("actions INTEGER", lambda r: r.get("n_actions")),
    ("prerelocations INTEGER", lambda r: r.get("n_prerelocations")),
    ("obstacle relocations INTEGER", lambda r: r.get("n_obstacle_relocations")),
    ("instance INTEGER", lambda r: r.get("instance")),
    ("seed INTEGER", lambda r: r.get("seed")),
)


def log_name(scenario: str) -> str:
    """A file and experiment name for a scenario: one token of [A-Za-z0-9._-], a path's file
    stem rather than the whole path ('../shared/x/data_4o.txt' -> 'data_4o')."""
    from relotamp.files import readable_stem

    return readable_stem(scenario)


def _value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)  # 'nan' and 'inf' are read as missing
    return ""  # not a number: leave the cell empty rather than break the row


def _search_fields(records: list[dict[str, Any]]) -> dict[str, str]:
    """Numeric fields of the planners' search statistics -> run property line.

    Each becomes a column `search_<name>` of the database; fields whose cleaned names
    collide keep the first.
    """
    kinds: dict[str, str] = {}
    for r in records:
        for k, v in (r.get("search") or {}).items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                continue
            kinds[k] = "REAL" if isinstance(v, float) or kinds.get(k) == "REAL" else "INTEGER"
    lines: dict[str, str] = {}
    for k, kind in sorted(kinds.items()):
        words = re.sub(r"[^A-Za-z0-9]+", " ", k).strip()
        line = f"search {words} {kind}"
        if all(existing.rsplit(" ", 1)[0] != line.rsplit(" ", 1)[0] for existing in lines.values()):
            lines[k] = line
    return lines


def _block(text: str) -> list[str]:
    """A <<<| ... |>>> block; no inner line may start with the closing token."""
    inner = [(" " + line if line.startswith("|>>>") else line) for line in text.splitlines()]
    return ["<<<|", *inner, "|>>>"]


def _one_line(text: Any) -> str:
    return re.sub(r"\s+", " ", str(text)).replace(" = ", " is ").strip()


def _date(records: list[dict[str, Any]]) -> str:
    stamps = sorted(str(r["started"]) for r in records if r.get("started"))
    if not stamps:
        return "unknown"
    try:
        return datetime.fromisoformat(stamps[0].replace("Z", "+00:00")).strftime("%Y-%m-%d %H:%M:%S")
    except ValueError:
        return _one_line(stamps[0])


def _seed(records: list[dict[str, Any]]) -> str:
    seeds = sorted({r["seed"] for r in records}, key=lambda s: sort_key((s,)))
    if len(seeds) <= 3:
        return ",".join(str(s) for s in seeds)
    return f"{seeds[0]}..{seeds[-1]}"


def ompl_log_text(
    scenario: str, records: list[dict[str, Any]], n_objects: int | None = None, name: str | None = None
) -> str:
    """The log of one scenario (an OMPL experiment named `name`, default `log_name(scenario)`)."""
    by_method: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_method.setdefault(r["method"], []).append(r)
    budgets = sorted({float(r["budget"]) for r in records if isinstance(r.get("budget"), int | float)})
    machine = next((r["machine"] for r in records if isinstance(r.get("machine"), dict)), {})
    host = _one_line(machine.get("node") or "unknown").replace(" ", "_") or "unknown"
    exp_props = [f"scenario VARCHAR(1024) = {_one_line(scenario) or 'unnamed'}"]
    if n_objects is not None:
        exp_props.append(f"n_objects INTEGER = {n_objects}")
    setup = [
        f"relotamp benchmark scenario {scenario}",
        f"methods: {', '.join(method_order(by_method))}",
        f"budgets (s): {', '.join(f'{b:g}' for b in budgets) or 'unknown'}",
        f"runners: {', '.join(sorted({str(r.get('runner')) for r in records if r.get('runner')})) or 'unknown'}",
    ]
    cpu = [f"{k}: {machine[k]}" for k in ("platform", "cpu", "cores") if machine.get(k) is not None]
    lines = [
        f"{SIGNATURE}{__version__}",
        f"Experiment {log_name(name or scenario)}",
        f"{len(exp_props)} experiment properties",
        *exp_props,
        f"Running on {host}",
        f"Starting at {_date(records)}",
        *_block("\n".join(setup)),
        *_block("\n".join(cpu) or "unknown"),
        f"{_seed(records)} is the random seed",
        f"{budgets[-1] if budgets else 0:g} seconds per run",
        "0 MB per run",
        f"{max(len(rs) for rs in by_method.values())} runs per planner",
        f"{sum(float(r.get('wall_time') or 0.0) for r in records):.6g} seconds spent to collect the data",
        "1 enum type",
        "|".join(("status", *STATUSES)),
        f"{len(by_method)} planners",
    ]
    for method in method_order(by_method):
        runs = sorted(by_method[method], key=lambda r: sort_key(instance_id(r)))
        search = _search_fields(runs)
        props = [p for p, _ in RUN_PROPERTIES]
        props += list(search.values())
        method_budgets = sorted({float(r["budget"]) for r in runs if isinstance(r.get("budget"), int | float)})
        common = [f"method = {_one_line(method)}", f"budget = {', '.join(f'{b:g}' for b in method_budgets)}"]
        lines += [_one_line(method) or "unnamed", f"{len(common)} common properties", *common]
        lines += [f"{len(props)} properties for each run", *props, f"{len(runs)} runs"]
        for r in runs:
            values = [_value(get(r)) for _, get in RUN_PROPERTIES]
            stats = r.get("search") or {}
            values += [_value(stats.get(k)) for k in search]
            lines.append("".join(v + "; " for v in values))
        lines.append(".")
    return "\n".join(lines) + "\n"
