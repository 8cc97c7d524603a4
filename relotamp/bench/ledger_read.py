"""Reading a benchmark ledger (`DIR/ledger.jsonl`, one record per line) for reports.

The runner appends records while it runs, so a ledger may end in a half-written line
(the runner was killed): that line is skipped with a warning.  Anything else that is not
a record is an error naming its line, because silently dropping runs would bias the
success rates.  A resumed or repeated run appends a new record with the same key; the
last one wins.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from relotamp.errors import InputError

LEDGER_NAME = "ledger.jsonl"
FORMAT_PREFIX = "relotamp-bench-record/"
STATUSES = ("success", "no_plan", "timeout", "crash", "rejected")
REQUIRED = ("scenario", "instance", "method", "seed", "status")


@dataclass
class Ledger:
    """The records of one ledger (last record per key, in order of first appearance)."""

    path: Path
    records: list[dict[str, Any]]
    lines: int = 0
    replaced: int = 0
    skipped: list[int] = field(default_factory=list)


def ledger_path(directory: Path) -> Path:
    """The ledger file of a benchmark directory, with a clear error when it is missing."""
    directory = Path(directory)
    if not directory.exists():
        raise InputError(f"{directory}: no such directory")
    if not directory.is_dir():
        raise InputError(f"{directory}: not a directory (expected a benchmark directory holding {LEDGER_NAME})")
    path = directory / LEDGER_NAME
    if not path.is_file():
        raise InputError(f"{directory}: no {LEDGER_NAME} (run `relotamp bench ... --out {directory}` first)")
    return path


def _check(record: Any, where: str) -> dict[str, Any]:
    if not isinstance(record, dict):
        raise InputError(f"{where}: expected a JSON object, got {type(record).__name__}")
    fmt = record.get("format")
    if fmt is not None and not str(fmt).startswith(FORMAT_PREFIX):
        raise InputError(f"{where}: format {fmt!r} is not a relotamp benchmark record ({FORMAT_PREFIX}N)")
    missing = [k for k in REQUIRED if k not in record]
    if missing:
        raise InputError(f"{where}: record lacks {', '.join(missing)}")
    if record["status"] not in STATUSES:
        raise InputError(f"{where}: status {record['status']!r} is not one of {', '.join(STATUSES)}")
    return record


def record_key(record: dict[str, Any]) -> str:
    """The record's `key`, or the one the format defines when a writer left it out."""
    key = record.get("key")
    if key:
        return str(key)
    return f"{record['scenario']}|{record['instance']}|{record['method']}|{record['seed']}"


def read_ledger(path: Path) -> Ledger:
    """Parse a ledger file; see the module docstring for the rules."""
    path = Path(path)
    # bytes, line by line: a line cut inside a multi-byte character spoils only that line
    numbered = [(i, line) for i, line in enumerate(path.read_bytes().split(b"\n"), start=1) if line.strip()]
    by_key: dict[str, dict[str, Any]] = {}
    ledger = Ledger(path, [], lines=len(numbered))
    for pos, (lineno, line) in enumerate(numbered):
        where = f"{path}:{lineno}"
        try:
            raw = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            reason = exc.msg if isinstance(exc, json.JSONDecodeError) else "not UTF-8"
            if pos == len(numbered) - 1:
                warnings.warn(f"{where}: skipped a truncated last line ({reason})", stacklevel=2)
                ledger.skipped.append(lineno)
                continue
            col = f" at column {exc.colno}" if isinstance(exc, json.JSONDecodeError) else ""
            raise InputError(f"{where}: malformed record ({reason}{col})") from None
        record = _check(raw, where)
        key = record_key(record)
        if key in by_key:
            ledger.replaced += 1
        by_key[key] = record
    ledger.records = list(by_key.values())
    return ledger


def read_ledger_dir(directory: Path) -> Ledger:
    """Read `DIR/ledger.jsonl`; an empty ledger is an error (there is nothing to report)."""
    ledger = read_ledger(ledger_path(directory))
    if not ledger.records:
        raise InputError(f"{ledger.path}: no benchmark records")
    return ledger
