"""`relotamp report`: a benchmark ledger as Markdown tables, a CSV, plots and OMPL logs.

Every number comes from `relotamp.bench.summary`; this module only lays it out and
writes the files.  Existing files are replaced only when they are recognisably outputs
of an earlier report (by a signature each kind of file carries), never a user's file.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shlex
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from relotamp import __version__
from relotamp.bench.ledger_read import STATUSES, Ledger, read_ledger_dir
from relotamp.bench.ompl_log import SIGNATURE as OMPL_SIGNATURE
from relotamp.bench.ompl_log import log_name, ompl_log_text
from relotamp.bench.plots import PNG_SIGNATURE
from relotamp.bench.stats import MeanSd, Quartiles
from relotamp.bench.summary import MethodSummary, Quality, ScenarioSummary, summarise
from relotamp.errors import InputError

MD_SIGNATURE = "<!-- written by `relotamp report`; rerunning it replaces this file -->"

CSV_COLUMNS = (
    "scenario",
    "n_objects",
    "method",
    "runs",
    "successes",
    "success_rate",
    "success_ci95_low",
    "success_ci95_high",
    *STATUSES[1:],
    "planning_time_median_s",
    "planning_time_q1_s",
    "planning_time_q3_s",
    "cpu_time_median_s",
    "pushing_length_mean_m",
    "pushing_length_sd_m",
    "path_length_mean_m",
    "path_length_sd_m",
    "prerelocations_mean",
    "common_successes",
    "common_planning_time_median_s",
    "common_planning_time_q1_s",
    "common_planning_time_q3_s",
    "common_pushing_length_mean_m",
    "common_pushing_length_sd_m",
    "common_path_length_mean_m",
    "common_path_length_sd_m",
)

MEANINGS = """\
*Success* = the planner returned a plan **and the independent verifier accepted it**; the
success rate counts every other outcome (no plan, timeout, crash, rejected plan) as a
failure, and its interval is the Wilson score 95 % interval.  *Planning time* is the
planner's own wall time, median [first–third quartile], over successes only.  *Pushing*
and *path* are the total pushing length and total path length (push + transit) of the
plan, mean ± sample sd, over successes only (no sd for a single success).  *Common*
restricts times and lengths to the instances (instance, seed) that **every** method of
the scenario solved, which compares plan quality on the same problems; its count is the
number of such instances."""


# ---------------------------------------------------------------- number formatting
def _num(x: float, digits: int = 2) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def fmt_rate(g: MethodSummary) -> str:
    return f"{g.successes}/{g.runs} ({_num(100 * g.success_rate, 0)} %)"


def fmt_ci(g: MethodSummary) -> str:
    lo, hi = g.success_ci
    return f"{100 * lo:.0f}–{100 * hi:.0f} %"


def fmt_quartiles(q: Quartiles) -> str:
    if q.n == 0:
        return "–"
    return f"{_num(q.median)} [{_num(q.q1)}–{_num(q.q3)}]"


def fmt_mean_sd(m: MeanSd) -> str:
    if m.n == 0:
        return "–"
    return _num(m.mean) if math.isnan(m.sd) else f"{_num(m.mean)} ± {_num(m.sd)}"


def _csv_num(x: float | None) -> str:
    return "" if x is None or not math.isfinite(x) else repr(float(x))


# ---------------------------------------------------------------- markdown
def _cell(x: Any) -> str:
    return " ".join(str(x).split()).replace("|", "\\|")


def md_table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


OVERALL_HEADER = [
    "scenario",
    "m",
    "method",
    "success",
    "95 % CI",
    "time (s) median [IQR]",
    "pushing (m)",
    "path (m)",
    "common",
]


def overall_rows(scenarios: list[ScenarioSummary]) -> list[list[str]]:
    """The overall table (also printed by the CLI)."""
    return [
        [
            s.name,
            "–" if s.n_objects is None else str(s.n_objects),
            g.method,
            fmt_rate(g),
            fmt_ci(g),
            fmt_quartiles(g.quality.planning_time),
            fmt_mean_sd(g.quality.pushing_length),
            fmt_mean_sd(g.quality.path_length),
            str(g.common.n),
        ]
        for s in scenarios
        for g in s.methods
    ]


def _quality_rows(s: ScenarioSummary, pick: Callable[[MethodSummary], Quality]) -> list[list[str]]:
    return [
        [
            g.method,
            str(pick(g).n),
            fmt_quartiles(pick(g).planning_time),
            fmt_quartiles(pick(g).cpu_time),
            fmt_mean_sd(pick(g).pushing_length),
            fmt_mean_sd(pick(g).path_length),
            fmt_mean_sd(pick(g).prerelocations),
        ]
        for g in s.methods
    ]


QUALITY_HEADER = [
    "method",
    "n",
    "time (s) median [IQR]",
    "CPU time (s) median [IQR]",
    "pushing (m)",
    "path (m)",
    "prerelocations",
]


def _failures(records: list[dict[str, Any]], limit: int = 8) -> list[list[Any]]:
    counts = Counter(
        (r["method"], r["status"], " ".join(str(r.get("message") or "").split())[:160])
        for r in records
        if r["status"] != "success"
    )
    return [[m, st, n, msg or "–"] for (m, st, msg), n in counts.most_common(limit)]


def scenario_section(s: ScenarioSummary, records: list[dict[str, Any]]) -> str:
    m = "m unknown" if s.n_objects is None else f"m = {s.n_objects}"
    parts = [f"## Scenario `{s.name}` ({m})"]
    if len(s.n_objects_seen) > 1:
        parts.append(f"Instances have different numbers of objects: {', '.join(map(str, s.n_objects_seen))}.")
    parts.append(
        md_table(
            ["method", "runs", "success", "95 % CI", *STATUSES[1:]],
            [[g.method, g.runs, fmt_rate(g), fmt_ci(g), *(g.statuses[k] for k in STATUSES[1:])] for g in s.methods],
        )
    )
    parts.append("Over each method's successes:")
    parts.append(md_table(QUALITY_HEADER, _quality_rows(s, lambda g: g.quality)))
    n_methods = len(s.methods)
    parts.append(
        f"Over the **{len(s.common_instances)} common successes** (instances, with seed, that all "
        f"{n_methods} method{'s' if n_methods != 1 else ''} solved):"
    )
    none = [g.method for g in s.methods if g.successes == 0]
    if none:
        parts.append(f"(Empty because {', '.join(none)} solved no instance.)")
    else:
        parts.append(md_table(QUALITY_HEADER, _quality_rows(s, lambda g: g.common)))
    phases = phase_cpu_table(s)
    if phases:
        parts.append(
            "Where the CPU time goes: mean seconds per successful run (exclusive by phase, see docs/plan-files.md):"
        )
        parts.append(phases)
    fails = _failures(records)
    if fails:
        parts.append("Most frequent failures:")
        parts.append(md_table(["method", "status", "runs", "message"], fails))
    return "\n\n".join(parts)


def phase_cpu_table(s: ScenarioSummary) -> str:
    """Mean CPU per phase of each method's successes (empty when no record has phases)."""
    from relotamp.plan.model import PHASES

    have = [g for g in s.methods if g.phase_cpu is not None]
    if not have:
        return ""
    seen = {k for g in have for k in g.phase_cpu.seconds}
    names = [p for p in PHASES if p in seen] + sorted(seen - set(PHASES) - {"other", "total"})
    header = ["method", "n", *names, "other", "total", "optimiser calls (failed)"]
    rows = [
        [
            g.method,
            g.phase_cpu.n,
            *(_num(g.phase_cpu.seconds.get(k, 0.0)) for k in [*names, "other", "total"]),
            f"{g.phase_cpu.optimizer_calls:.0f} ({g.phase_cpu.optimizer_failures:.0f})",
        ]
        for g in have
    ]
    return md_table(header, rows)


def _distinct(records: list[dict[str, Any]], field: str) -> list[tuple[str, int]]:
    counts = Counter(
        ", ".join(f"{k}: {v}" for k, v in sorted(_flat(r[field]).items()))
        if isinstance(r[field], dict)
        else str(r[field])
        for r in records
        if r.get(field) is not None
    )
    return counts.most_common()


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def read_invocations(directory: Path) -> list[dict[str, Any]]:
    """The `relotamp bench` invocations recorded in `DIR/config.json` (none when absent).

    The report can stand without them, so a damaged config is a warning, not an error.
    """
    from relotamp.bench.ledger import CONFIG_FORMAT, CONFIG_NAME

    path = Path(directory) / CONFIG_NAME
    if not path.is_file():
        return []
    try:
        config = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        warnings.warn(f"{path}: not readable as JSON ({exc}); the report omits the commands", stacklevel=2)
        return []
    if not isinstance(config, dict) or config.get("format") != CONFIG_FORMAT:
        warnings.warn(f"{path}: not a {CONFIG_FORMAT} file; the report omits the commands", stacklevel=2)
        return []
    return [i for i in config.get("invocations", []) if isinstance(i, dict)]


def _invocation_line(inv: dict[str, Any]) -> str:
    when = inv.get("time", "?")
    if isinstance(inv.get("argv"), list):
        command = "relotamp " + " ".join(shlex.quote(str(a)) for a in inv["argv"])
    else:
        command = json.dumps({k: v for k, v in inv.items() if k != "time"}, sort_keys=True)
    extra = f" ({inv['to_run']} of {inv['runs']} runs to do)" if "runs" in inv and "to_run" in inv else ""
    command = command.replace("`", "'")
    return f"* {when}: `{command}`{extra}"


def runs_section(ledger: Ledger, invocations: list[dict[str, Any]]) -> str:
    records = ledger.records
    lines = ["## Runs, versions and machine", ""]
    if invocations:
        lines += ["Commands (from config.json):", "", *(_invocation_line(i) for i in invocations), ""]
    stamps = sorted(str(r[k]) for r in records for k in ("started", "finished") if r.get(k))
    budgets = sorted({r["budget"] for r in records if isinstance(r.get("budget"), int | float)})
    seeds = sorted({r["seed"] for r in records}, key=str)
    lines.append(f"* budgets (s): {', '.join(f'{b:g}' for b in budgets) or 'not recorded'}")
    lines.append(f"* seeds: {', '.join(map(str, seeds[:20]))}{' …' if len(seeds) > 20 else ''}")
    lines.append(f"* runners: {', '.join(f'{v} ({n})' for v, n in _distinct(records, 'runner')) or 'not recorded'}")
    if stamps:
        lines.append(f"* from {stamps[0]} to {stamps[-1]}")
    total = sum(float(r.get("wall_time") or 0.0) for r in records)
    lines.append(f"* total run wall time: {total:.1f} s")
    for field in ("command", "config"):
        for value, n in _distinct(records, field):
            lines.append(f"* {field} ({n} records): `{_cell(value)}`")
    for field in ("versions", "machine"):
        seen = _distinct(records, field)
        if seen:
            lines += ["", md_table([field, "records"], [[v, n] for v, n in seen])]
    return "\n".join(lines)


def missing_runs(ledger: Ledger, invocations: list[dict[str, Any]]) -> tuple[int, int] | None:
    """(records, planned) when the ledger holds fewer runs than the largest `relotamp bench`
    selection recorded in config.json (an interrupted or still running benchmark), else None."""
    planned = max((int(i["runs"]) for i in invocations if isinstance(i.get("runs"), int)), default=0)
    n = len(ledger.records)
    return (n, planned) if n < planned else None


def partial_note(partial: tuple[int, int]) -> str:
    n, planned = partial
    return (
        f"partial: {n} of {planned} planned runs are in the ledger (the benchmark was interrupted or is "
        "still running; rerun the same `relotamp bench` command to complete it)"
    )


def report_markdown(
    ledger: Ledger,
    scenarios: list[ScenarioSummary],
    outputs: list[str],
    invocations: list[dict[str, Any]] | None = None,
) -> str:
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    partial = missing_runs(ledger, invocations or [])
    notes = f"{len(ledger.records)} records"
    if ledger.replaced:
        notes += f"; {ledger.replaced} earlier records replaced by later ones with the same key"
    if ledger.skipped:
        notes += f"; truncated line {', '.join(map(str, ledger.skipped))} skipped"
    by_scenario: dict[str, list[dict[str, Any]]] = {}
    for r in ledger.records:
        by_scenario.setdefault(str(r["scenario"]), []).append(r)
    parts = [
        MD_SIGNATURE,
        "# Benchmark report" + (f" (partial: {partial[0]} of {partial[1]} runs)" if partial else ""),
        *([f"**{partial_note(partial).capitalize()}.**"] if partial else []),
        f"Ledger `{ledger.path}` ({notes}); written {now} by relotamp {__version__}.",
        MEANINGS,
        "## Overall",
        md_table(OVERALL_HEADER, overall_rows(scenarios)),
        *(scenario_section(s, by_scenario[s.name]) for s in scenarios),
        runs_section(ledger, invocations or []),
    ]
    if outputs:
        parts.append("## Files\n\n" + "\n".join(f"* `{p}`" for p in outputs))
    return "\n\n".join(parts) + "\n"


# ---------------------------------------------------------------- CSV
def _time_cells(q: Quality) -> list[str]:
    """Median, first and third quartile of the planning time."""
    return [_csv_num(q.planning_time.median), _csv_num(q.planning_time.q1), _csv_num(q.planning_time.q3)]


def _length_cells(q: Quality) -> list[str]:
    """Mean and sd of the pushing length, then of the path length."""
    return [_csv_num(v) for v in (q.pushing_length.mean, q.pushing_length.sd, q.path_length.mean, q.path_length.sd)]


def summary_csv(scenarios: list[ScenarioSummary]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for s in scenarios:
        for g in s.methods:
            q, c = g.quality, g.common
            w.writerow(
                [
                    s.name,
                    "" if s.n_objects is None else s.n_objects,
                    g.method,
                    g.runs,
                    g.successes,
                    _csv_num(g.success_rate),
                    _csv_num(g.success_ci[0]),
                    _csv_num(g.success_ci[1]),
                    *(g.statuses[k] for k in STATUSES[1:]),
                    *_time_cells(q),
                    _csv_num(q.cpu_time.median),
                    *_length_cells(q),
                    _csv_num(q.prerelocations.mean),
                    c.n,
                    *_time_cells(c),
                    *_length_cells(c),
                ]
            )
    return buf.getvalue()


# ---------------------------------------------------------------- writing
def _is_own(path: Path) -> bool:
    """Whether an existing file is an output of an earlier report (safe to replace)."""
    try:
        with path.open("rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    if path.suffix == ".md":
        return head.startswith(MD_SIGNATURE.encode())
    if path.suffix == ".csv":
        return head.startswith(",".join(CSV_COLUMNS[:3]).encode())
    if path.suffix == ".png":
        return head.startswith(b"\x89PNG") and PNG_SIGNATURE.encode() in head
    if path.suffix == ".log":
        return head.startswith(OMPL_SIGNATURE.encode())
    return False


def _check_writable(paths: list[Path]) -> None:
    for p in paths:
        if p.is_dir():
            raise InputError(f"{p} is a directory; the report needs to write a file there")
        if p.exists() and not _is_own(p):
            raise InputError(f"{p} exists and was not written by `relotamp report`; move it or pass --out-dir")


@dataclass
class ReportResult:
    """What `write_report` read and wrote."""

    ledger: Ledger
    scenarios: list[ScenarioSummary]
    written: list[Path]
    partial: tuple[int, int] | None = None  # (records, planned runs) of an incomplete benchmark


def _log_names(names: list[str]) -> dict[str, str]:
    """Scenario -> unique log name (distinct scenarios may clean up to the same name)."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for name in names:
        base = candidate = log_name(name)
        i = 2
        while candidate in used:
            candidate, i = f"{base}-{i}", i + 1
        used.add(candidate)
        out[name] = candidate
    return out


def write_report(directory: Path, out_dir: Path | None = None, plots: bool = True) -> ReportResult:
    """Read `DIR/ledger.jsonl` and write report.md, summary.csv, plots and OMPL logs."""
    ledger = read_ledger_dir(Path(directory))
    out_dir = Path(out_dir) if out_dir is not None else Path(directory)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir}: not a directory")
    scenarios = summarise(ledger.records)
    by_scenario: dict[str, list[dict[str, Any]]] = {}
    for r in ledger.records:
        by_scenario.setdefault(str(r["scenario"]), []).append(r)
    names = _log_names([s.name for s in scenarios])
    ompl_dir = out_dir / "ompl"
    logs = {s.name: ompl_dir / f"{names[s.name]}.log" for s in scenarios}
    md, csv_path = out_dir / "report.md", out_dir / "summary.csv"
    pngs = [out_dir / "comparison.png", out_dir / "comparison_common.png"] if plots else []
    targets = [md, csv_path, *pngs, *logs.values()]
    if ompl_dir.exists() and not ompl_dir.is_dir():
        raise InputError(f"{ompl_dir} exists and is not a directory")
    _check_writable(targets)

    ompl_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for s in scenarios:
        text = ompl_log_text(s.name, by_scenario[s.name], s.n_objects, name=names[s.name])
        logs[s.name].write_text(text, encoding="utf-8")
    # logs of scenarios no longer in the ledger would be read by `ompl/*.log`: remove ours
    for stale in sorted(set(ompl_dir.glob("*.log")) - set(logs.values())):
        if _is_own(stale):
            stale.unlink()
    written += logs.values()
    if plots:
        from relotamp.bench.plots import comparison_figure

        comparison_figure(scenarios, pngs[0])
        comparison_figure(scenarios, pngs[1], common=True)
        written += pngs
    csv_path.write_text(summary_csv(scenarios), encoding="utf-8")
    written.insert(0, csv_path)
    listed = [str(p.relative_to(out_dir)) for p in written]
    invocations = read_invocations(directory)
    md.write_text(report_markdown(ledger, scenarios, listed, invocations), encoding="utf-8")
    written.insert(0, md)
    return ReportResult(ledger, scenarios, written, missing_runs(ledger, invocations))
