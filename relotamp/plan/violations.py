"""What the plan verifier reports: one `Violation` per broken rule and place, gathered in a
`VerificationReport`; the tolerances every rule shares."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from relotamp.geometry.se2 import angle_distance

POSE_TOL = 1e-6
"""Position tolerance (m) of continuity, contact and object_before/object_after."""
ANGLE_TOL = 1e-6
"""Heading tolerance (rad) of continuity, contact and object_before/object_after."""
CURVATURE_RTOL = 1e-9
"""Relative tolerance on the curvature limits 1/rho."""
CONTACT_TOL = 1e-6
"""Penetration (m) that still counts as touching, consistent with `POSE_TOL`."""

RULES = (
    "task-hash",
    "continuity",
    "curvature",
    "reverse-push",
    "action",
    "contact",
    "object-moved",
    "collision",
    "workspace",
    "goal",
    "metrics",
    "malformed",
)


@dataclass(frozen=True)
class Violation:
    """One broken rule, at one place of the plan.

    `action` is the action index (None for plan-level rules: task-hash, the plan's robot
    start, goals, objects outside the room at the start); `segment` the segment index within
    the action; `s` the travelled length along the action (m) and `x`, `y` the rear-axle
    position there (for a goal, the object's final position).  `count` consecutive samples
    (or pieces, see `unit`) showed the same violation.
    """

    rule: str
    message: str
    action: int | None = None
    segment: int | None = None
    s: float | None = None
    x: float | None = None
    y: float | None = None
    count: int = 1
    objects: tuple[str, ...] = ()
    unit: str = "samples"

    def place(self) -> str:
        parts = ["plan" if self.action is None else f"action {self.action}"]
        if self.segment is not None:
            parts.append(f"segment {self.segment}")
        if self.s is not None:
            parts.append(f"s={self.s:.3f} m")
        if self.x is not None and self.y is not None:
            parts.append(f"at ({self.x:.3f}, {self.y:.3f})")
        return ", ".join(parts)

    def format(self) -> str:
        more = f" ({self.count} consecutive {self.unit})" if self.count > 1 else ""
        return f"{self.place()}: {self.rule}: {self.message}{more}"


@dataclass
class VerificationReport:
    """The verifier's verdict: `ok` iff there are no violations."""

    violations: list[Violation] = field(default_factory=list)
    n_actions: int = 0
    n_objects: int = 0
    n_samples: int = 0
    path_length: float = 0.0
    pushing_length: float = 0.0
    spacing: float = 0.01
    elapsed: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def rules(self) -> set[str]:
        """The rule codes that are broken."""
        return {v.rule for v in self.violations}

    def by_rule(self, rule: str) -> list[Violation]:
        return [v for v in self.violations if v.rule == rule]

    def summary(self) -> str:
        if self.ok:
            return (
                f"OK: {self.n_actions} actions, {self.path_length:.3f} m path "
                f"({self.pushing_length:.3f} m pushing), {self.n_objects} objects at their goals; "
                f"{self.n_samples} samples at <= {self.spacing:g} m checked in {self.elapsed:.3f} s"
            )
        return f"INVALID: {len(self.violations)} violation(s) of {', '.join(sorted(self.rules))}"

    def format(self) -> str:
        return "\n".join([*(v.format() for v in self.violations), self.summary()])

    def __repr__(self) -> str:  # a notebook shows the verdict and each violation, not the fields
        return f"<VerificationReport {self.format()}>"


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each run of True in a 1-D bool array (consecutive samples of one
    violation become one `Violation`)."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]]).astype(np.int8)
    d = np.diff(m)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, ends, strict=True)]


def pose_text(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f})"


def pose_error(a, b, period: float = 2 * math.pi) -> tuple[float, float]:
    """(distance, heading difference modulo `period`) between poses a and b."""
    d = math.hypot(a[0] - b[0], a[1] - b[1])
    return d, float(angle_distance(a[2], b[2], period))
