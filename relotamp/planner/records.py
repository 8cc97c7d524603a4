"""Prerelocation-optimiser call records: building them, and choosing those a plan keeps.

The planner keeps one record per optimiser call in memory (`PlanningContext.optimizer_records`;
the benchmark reads them there).  A plan file holds only the records of the prerelocations
its actions use (`used_records`), and the per-optimiser summary in its search statistics
(`SearchStats.optimizers`); every record goes to a JSON-lines file on request
(`write_records`, `relotamp plan --records FILE.jsonl`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from relotamp.interfaces import PrerelocationProblem, PrerelocationResult
    from relotamp.plan.model import Action
    from relotamp.planner.context import PlanningContext

#: how close (m, rad) a prerelocation action's end pose must be to a record's o_pre
POSE_TOL = 1e-5


def optimizer_record(
    ctx: PlanningContext, problem: PrerelocationProblem, result: PrerelocationResult
) -> dict[str, Any]:
    """The record of one call: `object`, `start_face`, `goal_face`, what the optimiser
    reports in its `stats`, `optimizer` (the component's name when its stats do not say),
    `success`, and for a success its `solutions` (o_pre, departure face and cost of the
    result and of each alternative, best first) by which a plan finds the record of the
    prerelocation it uses."""
    record: dict[str, Any] = {
        "object": ctx.names[problem.obj],
        "start_face": problem.start_face,
        "goal_face": problem.goal_face,
        **result.stats,
    }
    record.setdefault("optimizer", ctx.params.get("optimizer_name") or type(ctx.prerelocation).__name__)
    record["success"] = bool(result.success)
    if result.success:
        record["solutions"] = [
            {
                "o_pre": [float(v) for v in r.o_pre],
                "departure_face": int(r.departure_face),
                "cost": float(r.cost) if math.isfinite(r.cost) else None,
            }
            for r in (result, *result.alternatives)
            if r.o_pre is not None
        ]
    return record


def _same_pose(a: list[float], x: float, y: float, theta: float) -> bool:
    if len(a) < 3:
        return False
    turn = math.remainder(float(a[2]) - theta, 2 * math.pi)
    return abs(float(a[0]) - x) <= POSE_TOL and abs(float(a[1]) - y) <= POSE_TOL and abs(turn) <= POSE_TOL


def used_records(actions: list[Action], records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The records of the prerelocations `actions` use, one per prerelocation action: the
    last call for its object and start face (the action's face) that returned a solution
    with the action's o_pre (where the action leaves the object) and departure face (the
    face of the object's next push).  A problem solved again in another state returns the
    same solution; the last call is the one closest to where it was used.  In call order."""
    keep: set[int] = set()
    for n, act in enumerate(actions):
        if act.kind != "prerelocation" or act.object_after is None:
            continue
        pose = act.object_after
        depart = next((a.face for a in actions[n + 1 :] if a.kind != "transit" and a.object == act.object), None)
        for i in range(len(records) - 1, -1, -1):
            rec = records[i]
            if rec.get("object") != act.object or rec.get("start_face") != act.face:
                continue
            if any(
                (depart is None or s.get("departure_face") == depart)
                and _same_pose(s.get("o_pre") or [], pose.x, pose.y, pose.theta)
                for s in rec.get("solutions") or []
            ):
                keep.add(i)
                break
    return [records[i] for i in sorted(keep)]


def write_records(records: list[dict[str, Any]], path: str | Path) -> None:
    """Every record as one line of JSON (non-finite numbers as null)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", encoding="utf-8") as fh:
        for rec in records:
            fh.write(json.dumps(_finite(rec), separators=(",", ":")) + "\n")


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        return _finite(value.tolist())
    return value
