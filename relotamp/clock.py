"""The clock a planning run's budget is measured on: wall time (the default) or the CPU
time of the process (`--budget-clock cpu`), so that the same task and seed give the same
plan on a busy machine.

The planner keeps `ctx.deadline` on the run's clock (`ctx.clock.now()`; `ctx.expired()`,
`ctx.time_left()`).  Components receive a deadline as the interfaces have always promised,
a `time.monotonic()` value:

* on the wall clock it is exactly `ctx.deadline`;
* on the CPU clock it is a `Deadline`, a float whose value is the `time.monotonic()` at
  which the remaining CPU budget would run out if the process had a core to itself (a
  plugin that compares it with `time.monotonic()` keeps working, and stops no later than
  the CPU budget allows), and which also carries the CPU target: `passed(deadline)` and
  `time_left(deadline)` read the right clock, and the built-in components use them, so
  their answers do not depend on the machine's load.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

CLOCKS = ("wall", "cpu")


@dataclass(frozen=True)
class Clock:
    """A named time source: `wall` is `time.monotonic`, `cpu` is `time.process_time`."""

    name: str = "wall"

    def __post_init__(self) -> None:
        if self.name not in CLOCKS:
            raise ValueError(f"unknown budget clock {self.name!r}; expected one of {', '.join(CLOCKS)}")

    def now(self) -> float:
        return time.process_time() if self.name == "cpu" else time.monotonic()

    def deadline(self, budget: float) -> float:
        """The deadline `budget` seconds from now, on this clock."""
        return self.now() + budget


WALL = Clock("wall")
CPU = Clock("cpu")


def clock(name: str) -> Clock:
    return CPU if name == "cpu" else WALL if name == "wall" else Clock(name)


class Deadline(float):
    """A `time.monotonic()` deadline (see the module docstring) that knows its run's clock
    and its target on that clock."""

    clock: Clock
    target: float

    def __new__(cls, run_clock: Clock, target: float) -> Deadline:
        value = time.monotonic() + (target - run_clock.now())
        obj = super().__new__(cls, value)
        obj.clock, obj.target = run_clock, target
        return obj

    def __reduce__(self):  # pickles as the plain monotonic value (another process, another clock)
        return (float, (float(self),))


def for_components(run_clock: Clock, target: float) -> float:
    """The deadline to hand a component: the plain value on the wall clock (unchanged
    behaviour), a `Deadline` on any other."""
    if run_clock.name == "wall":
        return target
    return Deadline(run_clock, target)


def time_left(deadline: float | None) -> float:
    """Seconds left before `deadline` on the clock it was made on (inf for None)."""
    if deadline is None:
        return float("inf")
    if isinstance(deadline, Deadline):
        return deadline.target - deadline.clock.now()
    return deadline - time.monotonic()


def passed(deadline: float | None) -> bool:
    """True once `deadline` is reached (`time.monotonic() >= deadline` for a plain float)."""
    return time_left(deadline) <= 0
