"""What the BOSS seeds yield: descents, verified optima and CPU per seed kind and per band of
seed violation, from optimiser records (docs/methods.md, "Seeds worth a descent").

usage: .venv/bin/python scripts/seed_yield.py RECORDS.jsonl [RECORDS.jsonl ...]

The records are those of `relotamp plan ... --records FILE.jsonl` (one optimiser call per
line, each with its `runs`).  Descents served from the optimiser's memo cost nothing and are
left out of the counts.  "calls lost" is the number of successful calls whose every verified
run would be gone without the runs of that kind or band; "calls dearer" those whose best
verified cost would rise.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable

BANDS = (0.0, 0.1, 0.2, 0.3, 0.5, 0.7, float("inf"))


def load(paths: list[str]) -> list[dict]:
    calls = []
    for path in paths:
        with open(path) as f:
            calls += [json.loads(line) for line in f if line.strip()]
    return calls


def effect(calls: list[dict], dropped: Callable[[dict], bool]) -> tuple[int, int]:
    """(calls lost, calls dearer) without the runs `dropped` selects."""
    lost = dearer = 0
    for call in calls:
        verified = [r for r in call.get("runs", []) if r.get("verified")]
        if not verified:
            continue
        kept = [r for r in verified if not dropped(r)]
        if not kept:
            lost += 1
        elif min(r["verified_cost"] for r in kept) > min(r["verified_cost"] for r in verified) + 1e-9:
            dearer += 1
    return lost, dearer


def row(calls: list[dict], label: str, selected: Callable[[dict], bool]) -> str:
    runs = [r for c in calls for r in c.get("runs", []) if not r.get("memoised") and selected(r)]
    lost, dearer = effect(calls, selected)
    cpu = sum(r.get("cpu_time", 0.0) for r in runs)
    return f"| {label} | {len(runs)} | {sum(bool(r.get('verified')) for r in runs)} | {cpu:.1f} | {lost} | {dearer} |"


def main() -> None:
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    calls = load(sys.argv[1:])
    runs = [r for c in calls for r in c.get("runs", []) if not r.get("memoised")]
    successes = sum(c.get("cost") is not None for c in calls)
    print(f"{len(calls)} calls ({successes} successful), {len(runs)} descents not from the memo")
    print(
        f"optimiser CPU {sum(c.get('cpu_time', 0.0) for c in calls):.1f} s, of it in descents "
        f"{sum(r.get('cpu_time', 0.0) for r in runs):.1f} s\n"
    )
    print("| runs | descents | verified | CPU s | calls lost | calls dearer |")
    print("|---|---|---|---|---|---|")
    for kind in sorted({r["seed"] for r in runs}):
        print(row(calls, f"seed {kind}", lambda r, kind=kind: r["seed"] == kind))
    for lo, hi in zip(BANDS, BANDS[1:], strict=False):
        print(row(calls, f"seed violation {lo:g}-{hi:g} m", lambda r, lo=lo, hi=hi: _band(r, lo, hi)))


def _band(run: dict, lo: float, hi: float) -> bool:
    v = run.get("seed_violation")
    return v is not None and run["seed"] != "start" and lo <= v < hi


if __name__ == "__main__":
    main()
