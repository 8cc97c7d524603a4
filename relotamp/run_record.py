"""Reading the record of an executed run (`relotamp execute --record run.jsonl`).

The executor plugin writes the record; `relotamp view --run` and `relotamp simulate --run`
show it beside the plan.  Both read it here, through `load_run`, so there is one parser and
one set of error messages (an `InputError`, exit 2, naming the file and line).

Line types (docs/execution.md): `meta` (first), `pose` (body `car` or an object name,
executor time `t`, message `stamp`, room-frame x, y, theta), `command`, `event`, `end`
(the `ExecutionReport`).  Times are on the executor's clock; `ExecutedRun.t0` is when the
motion started, so `t - t0` is on the same base as the timed plan (`time_plan`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from relotamp.errors import InputError
from relotamp.plan.model import Plan, plan_hash, task_hash

if TYPE_CHECKING:
    from relotamp.task.model import Task

_POSE_FIELDS = ("t", "x", "y", "theta")


def read_lines(path: Path) -> list[dict[str, Any]]:
    """The JSON objects of a record file, one per non-empty line (InputError otherwise)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such record file") from None
    except IsADirectoryError:
        raise InputError(f"{path} is a directory, not a record file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the record: {exc}") from None
    lines: list[dict[str, Any]] = []
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            value = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{number}: not a JSON line of a run record ({exc.msg})") from None
        if not isinstance(value, dict) or not isinstance(value.get("type"), str):
            raise InputError(f"{path}:{number}: a record line must be a JSON object with a 'type'")
        lines.append(value)
    return lines


@dataclass(frozen=True)
class ExecutedRun:
    """A record, parsed: pose tracks as (N, 4) arrays of t, x, y, theta (executor clock)."""

    path: Path
    meta: dict[str, Any]
    car: np.ndarray
    objects: dict[str, np.ndarray] = field(default_factory=dict)
    n_commands: int = 0
    events: tuple[dict[str, Any], ...] = ()
    end: dict[str, Any] | None = None
    t0: float = 0.0

    @property
    def outcome(self) -> str:
        return str(self.end.get("outcome", "")) if self.end else "unfinished"

    @property
    def reason(self) -> str:
        return str(self.end.get("reason", "")) if self.end else "the record has no end line"

    @property
    def message(self) -> str:
        return str(self.end.get("message", "")) if self.end else ""

    @property
    def cross_track_max(self) -> float:
        return _number(self.end.get("cross_track_max")) if self.end else math.nan

    @property
    def cross_track_median(self) -> float:
        return _number(self.end.get("cross_track_median")) if self.end else math.nan

    @property
    def replans(self) -> int:
        return int(self.end.get("replans", 0) or 0) if self.end else 0

    @property
    def duration(self) -> float:
        """Seconds from the motion's start to the last car pose."""
        return max(0.0, float(self.car[-1, 0]) - self.t0)

    @property
    def final_car(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self.car[-1, 1:])  # type: ignore[return-value]

    def final_objects(self) -> dict[str, tuple[float, float, float]]:
        """Each observed object's last pose: the end report's, else its last pose line."""
        final = {n: tuple(float(v) for v in track[-1, 1:]) for n, track in self.objects.items()}
        for name, pose in ((self.end or {}).get("object_poses") or {}).items():
            if isinstance(pose, list | tuple) and len(pose) == 3:
                final[name] = tuple(float(v) for v in pose)
        return final  # type: ignore[return-value]

    def summary(self) -> str:
        """One line for people: outcome, reason, cross-track, length of the run."""
        parts = [f"{self.outcome} ({self.reason})" if self.reason != self.outcome else self.outcome]
        if math.isfinite(self.cross_track_max):
            parts.append(f"cross-track max {100 * self.cross_track_max:.2f} cm")
        parts.append(f"{self.duration:.1f} s, {len(self.car)} car poses, {self.n_commands} commands")
        if self.replans:
            parts.append(f"{self.replans} re-plan(s)")
        return "; ".join(parts)


def _number(value: Any) -> float:
    return float(value) if isinstance(value, int | float) else math.nan


def _tracks(path: Path, lines: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    rows: dict[str, list[tuple[float, ...]]] = {}
    for i, line in enumerate(lines):
        if line["type"] != "pose":
            continue
        try:
            values = tuple(float(line[k]) for k in _POSE_FIELDS)
            body = str(line["body"])
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{path}: pose line {i + 1} needs body, t, x, y and theta") from None
        if not all(math.isfinite(v) for v in values):
            raise InputError(f"{path}: pose line {i + 1} has a non-finite number")
        rows.setdefault(body, []).append(values)
    return {body: np.array(r, dtype=float) for body, r in rows.items()}


def load_run(path: Path) -> ExecutedRun:
    """The record at `path`, parsed and checked (InputError: missing, malformed, no car pose)."""
    path = Path(path)
    lines = read_lines(path)
    if not lines or lines[0]["type"] != "meta":
        raise InputError(f"{path}: not a run record (its first line must be the 'meta' line of `relotamp execute`)")
    tracks = _tracks(path, lines)
    car = tracks.pop("car", None)
    if car is None:
        raise InputError(f"{path}: the record has no car pose: nothing to show")
    events = tuple(line for line in lines if line["type"] == "event")
    commands = [line for line in lines if line["type"] == "command"]
    ends = [line for line in lines if line["type"] == "end"]
    starts = [_number(e.get("t")) for e in events if e.get("what") == "start"]
    t0 = starts[0] if starts and math.isfinite(starts[0]) else float(car[0, 0])
    return ExecutedRun(path, lines[0], car, tracks, len(commands), events, ends[-1] if ends else None, t0)


def check_run(run: ExecutedRun, task: Task, plan: Plan | None) -> None:
    """InputError when the record is of another task or plan: its meta's hashes (records
    written since they were added), else its task name and number of actions."""
    meta, where = run.meta, run.path
    if meta.get("task_hash") is not None:
        if meta["task_hash"] != task_hash(task):
            raise InputError(f"{where}: the record is of another task (its task_hash does not match this task file)")
    elif meta.get("task") != task.name:
        raise InputError(f"{where}: the record is of task {meta.get('task')!r}, not {task.name!r}")
    if plan is None:
        return
    if meta.get("plan_hash") is not None:
        if meta["plan_hash"] != plan_hash(plan):
            raise InputError(f"{where}: the record is of another plan (its plan_hash does not match this plan file)")
    elif meta.get("n_actions") is not None and meta["n_actions"] != len(plan.actions):
        raise InputError(
            f"{where}: the record is of a plan of {meta['n_actions']} actions, this plan has {len(plan.actions)}"
        )


def load_checked_run(path: Path, task: Task, plan: Plan | None) -> ExecutedRun:
    """`load_run` then `check_run`: the one call of `view --run` and `simulate --run`."""
    run = load_run(path)
    check_run(run, task, plan)
    return run


@dataclass(frozen=True)
class ObjectErrors:
    """Where the run left each observed object: pose, distance and heading error to its
    goal (the verifier's heading measure), and whether both are within tolerance."""

    final_poses: dict[str, tuple[float, float, float]]
    position_errors: dict[str, float]
    heading_errors: dict[str, float]
    within_tolerance: dict[str, bool]


def object_errors(run: ExecutedRun, task: Task, position_tol: float, heading_tol: float) -> ObjectErrors:
    """The run's final object errors, as `relotamp simulate` measures its own (only the
    objects the record observed: those of an `--object-feedback` run)."""
    from relotamp.replan import goal_error

    names = {o.name for o in task.objects}
    final = {n: p for n, p in run.final_objects().items() if n in names}
    pos, head, ok = {}, {}, {}
    for name, pose in final.items():
        pos[name], head[name] = goal_error(task, name, pose)
        ok[name] = pos[name] <= position_tol and head[name] <= heading_tol
    return ObjectErrors(final, pos, head, ok)
