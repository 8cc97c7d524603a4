"""The record of an executed run: JSON lines of commands, poses and events with stamps.

Line types: `meta` (first: task name and hash, plan hash, topics, clock scale, start time), `pose` (body
`car` or an object name; receive time `t` on the executor's clock, the message `stamp`,
room-frame x, y, theta), `command` (time sent, speed, steering, action, plan index),
`event` (start, stop, re-plan, with a message) and `end` (the `ExecutionReport`).  The
file is opened exclusively unless `force`, so a record is never overwritten by accident.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import IO, Any

from relotamp.errors import InputError
from relotamp.run_record import read_lines


class RunRecord:
    """Append-only JSON-lines writer; `None` path = record nothing."""

    def __init__(self, path: Path | None, force: bool = False):
        self.path = path
        self._file: IO[str] | None = None
        if path is not None:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                self._file = open(path, "w" if force else "x", encoding="utf-8")  # noqa: SIM115 - closed by close()
            except FileExistsError:
                raise InputError(f"{path} exists; pass --force to overwrite it") from None
            except OSError as exc:
                raise InputError(f"cannot write the record {path}: {exc.strerror}") from None

    def write(self, kind: str, **fields: Any) -> None:
        if self._file is not None:
            self._file.write(json.dumps({"type": kind, **fields}, separators=(",", ":"), default=_plain) + "\n")

    def pose(self, body: str, t: float, stamp: float, pose: Any) -> None:
        if self._file is not None:
            self.write(
                "pose", body=body, t=round(t, 6), stamp=stamp, x=float(pose[0]), y=float(pose[1]), theta=float(pose[2])
            )

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def read_record(path: Path) -> list[dict[str, Any]]:
    """The lines of a record file, raw (`relotamp.run_record.load_run` parses them for
    `view --run` and `simulate --run`; this is the same reader)."""
    return read_lines(path)
