"""Simulator interface: validating a plan in physics (e.g. Drake MultibodyPlant)."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task


@dataclass(frozen=True)
class ContactRecord:
    """A contact the plan did not foresee: the two parties (object names, `car`, `wall`),
    when it began and was last seen (simulated s), the plan action it began in, and its
    peak normal force (N).  `planned_clearance` (m), for the car and an object, is how
    close the plan itself brings the car's footprint to that object's planned pose in
    that action (NaN when not computed): near zero, the plan left no room for tracking
    errors."""

    a: str
    b: str
    start: float
    end: float
    action: int
    max_force: float
    planned_clearance: float = math.nan

    @property
    def parties(self) -> tuple[str, str]:
        return (self.a, self.b)


@dataclass(frozen=True)
class SlipRecord:
    """A pushed object that left the bumper: its pose in the car frame drifted by
    `distance` m / `angle` rad from the one it had when the push began (first crossing
    of the threshold, at `time` s, in plan action `action`)."""

    object: str
    action: int
    time: float
    distance: float
    angle: float


@dataclass(frozen=True)
class SimulationReport:
    """Final object poses (name -> (x, y, theta)), their errors to the goals (m, rad), and
    whether every object ended within tolerance.

    The fields after `extra` were added with the physics simulator (`drake-sim`); they
    have defaults, so a simulator that fills only the first ones still builds a report.
    `within_tolerance` is per object; `max_slip` is the largest drift (m, rad) of each
    pushed object on the bumper; `real_time_factor` is simulated over wall-clock seconds
    and `cpu_real_time_factor` simulated over CPU seconds of the process (one core)."""

    success: bool
    final_poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    position_errors: dict[str, float] = field(default_factory=dict)
    heading_errors: dict[str, float] = field(default_factory=dict)
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    within_tolerance: dict[str, bool] = field(default_factory=dict)
    position_tol: float = math.nan
    heading_tol: float = math.nan
    max_slip: dict[str, tuple[float, float]] = field(default_factory=dict)
    slips: tuple[SlipRecord, ...] = ()
    contacts: tuple[ContactRecord, ...] = ()
    tipped: tuple[str, ...] = ()
    max_cross_track_error: float = math.nan
    tracking_finished: bool = True
    sim_time: float = math.nan
    plan_duration: float = math.nan
    wall_time: float = math.nan
    cpu_time: float = math.nan

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.nan

    @property
    def cpu_real_time_factor(self) -> float:
        return self.sim_time / self.cpu_time if self.cpu_time > 0 else math.nan

    def failure_causes(self) -> list[str]:
        """Why objects missed their goals, as far as the run tells: 'slip', 'contact',
        'tipped', 'unfinished' (the car did not reach the end of the plan), or
        'tracking' when none of those was seen (the car's own tracking errors, carried
        from push to push, put the objects off).  Empty for a success."""
        if self.success:
            return []
        causes = []
        if self.slips:
            causes.append("slip")
        if self.contacts:
            causes.append("contact")
        if self.tipped:
            causes.append("tipped")
        if not self.tracking_finished:
            causes.append("unfinished")
        return causes or ["tracking"]

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (tuples become lists; derived figures included)."""
        d = asdict(self)
        d["real_time_factor"] = self.real_time_factor
        d["cpu_real_time_factor"] = self.cpu_real_time_factor
        d["failure_causes"] = self.failure_causes()
        return _finite(d)


def _finite(value: Any) -> Any:
    """JSON has no NaN or infinity: replace them by None, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


class Simulator(ABC):
    """Runs a verified plan open-loop or with a tracking controller in a physics engine.

    Contract: never modifies the plan; returns a report (not raises) when objects drift;
    raises `relotamp.errors.RelotampError` only when the simulation cannot be set up.

    A simulator whose `supports_html` is True also accepts the keywords
    `progress(t_sim, t_plan)` (a callback about once per simulated second), `html` (a
    path for a page replaying the run) and `overwrite` in `simulate`, and `run` (a
    `relotamp.run_record.ExecutedRun` drawn in that page beside the plan's ghost).
    """

    supports_html: bool = False

    @abstractmethod
    def simulate(self, task: Task, plan: Plan) -> SimulationReport:
        """Simulate the plan and measure where the objects end."""
