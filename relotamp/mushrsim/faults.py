"""Faults `mushr-sim` injects at a simulated time, for the executor's safety tests.

Each fault is a small frozen dataclass with a `parse`able text form for the CLI
(`--fault KIND[:ARGS]@TIME`): `drop-link[:close|silent]`, `stale-pose[:all]`,
`nudge:NAME:DX,DY[,DTHETA]`, `pose-offset:DX,DY[,DTHETA]`.  `@T` is simulated seconds
since the simulator started; `@+T` is seconds after the first command that moves the car
(how a test aims a fault at the middle of a plan without knowing when the client starts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class DropLink:
    """Cut every client: close the sockets, or go silent (no FIN; pings time out)."""

    mode: str = "close"


@dataclass(frozen=True)
class StalePose:
    """Stop publishing the car's pose (and, with `everything`, the objects' poses)."""

    everything: bool = False


@dataclass(frozen=True)
class Nudge:
    """Move block `name` by (dx, dy, dtheta) in the room frame."""

    name: str
    dx: float
    dy: float
    dtheta: float = 0.0


@dataclass(frozen=True)
class PoseOffset:
    """Shift the car pose published from now on by (dx, dy, dtheta) in the car's own frame
    (dy is lateral): a motion-capture marker that slipped."""

    dx: float
    dy: float
    dtheta: float = 0.0


Fault = DropLink | StalePose | Nudge | PoseOffset


def _numbers(text: str, n_min: int, n_max: int, what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{what}: expected numbers separated by commas, got {text!r}") from None
    if not n_min <= len(values) <= n_max or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{what}: expected {n_min} to {n_max} finite numbers, got {text!r}")
    return values


@dataclass(frozen=True)
class Timed:
    """A fault and when: `t` seconds after the start, or after the first motion."""

    t: float
    fault: Fault
    after_motion: bool = False


def parse_fault(text: str) -> Timed:
    """`KIND[:ARGS]@[+]TIME` -> `Timed`; ValueError with the accepted forms."""
    forms = "(T: seconds, +T: after the first motion) drop-link[:close|silent]@T, stale-pose[:all]@T, nudge:NAME:DX,DY[,DTH]@T, pose-offset:DX,DY[,DTH]@T"
    spec, sep, when = text.rpartition("@")
    if not sep:
        raise ValueError(f"fault {text!r} has no '@TIME'; forms: {forms}")
    relative = when.startswith("+")
    try:
        t = float(when[1:] if relative else when)
    except ValueError:
        raise ValueError(f"fault {text!r}: time {when!r} is not a number") from None
    if not (math.isfinite(t) and t >= 0):
        raise ValueError(f"fault {text!r}: the time must be >= 0")
    kind, _, args = spec.partition(":")
    if kind == "drop-link":
        if args not in ("", "close", "silent"):
            raise ValueError(f"fault {text!r}: drop-link mode is close or silent")
        return Timed(t, DropLink(args or "close"), relative)
    if kind == "stale-pose":
        if args not in ("", "all"):
            raise ValueError(f"fault {text!r}: stale-pose takes nothing or 'all'")
        return Timed(t, StalePose(args == "all"), relative)
    if kind == "nudge":
        name, _, vec = args.partition(":")
        if not name:
            raise ValueError(f"fault {text!r}: nudge:NAME:DX,DY[,DTHETA]")
        return Timed(t, Nudge(name, *_numbers(vec, 2, 3, f"fault {text!r}")), relative)
    if kind == "pose-offset":
        return Timed(t, PoseOffset(*_numbers(args, 2, 3, f"fault {text!r}")), relative)
    raise ValueError(f"unknown fault {kind!r}; forms: {forms}")
