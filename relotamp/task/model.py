"""The task file model, schema version 1 (pydantic v2, strict, frozen).

Defaults are the paper's values (DESIGN.md §3), so a task may give only objects and goals.
Structural rules live here; rules that relate several fields (overlaps, bijection,
containment) live in `relotamp.task.checks` so that each can be reported with its own
field path and line.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from relotamp.task.angles import Angle

if TYPE_CHECKING:
    from relotamp.interfaces.controller import CarLimits

SCHEMA_VERSION = 1


class _Model(BaseModel):
    model_config = ConfigDict(strict=True, frozen=True, extra="forbid")


PositiveFloat = float  # documented positivity is enforced by Field(gt=0)


def _one_of_forms(*extra: dict[str, Any]):
    """json_schema_extra: the model's object form, or any of the short forms it accepts."""

    def patch(schema: dict[str, Any]) -> None:
        full = dict(schema)
        schema.clear()
        schema["anyOf"] = [full, *extra]
        if "title" in full:
            schema["title"] = full["title"]

    return patch


class Pose2(_Model):
    """A planar pose: x, y in metres, theta in radians (or "90 deg")."""

    model_config = ConfigDict(
        json_schema_extra=_one_of_forms(
            {
                "type": "array",
                "minItems": 2,
                "maxItems": 3,
                "description": "[x, y] or [x, y, theta]",
                "items": {"anyOf": [{"type": "number"}, {"type": "string"}]},
            }
        )
    )

    x: float
    y: float
    theta: Angle = 0.0

    @model_validator(mode="before")
    @classmethod
    def _from_sequence(cls, data: Any) -> Any:
        if isinstance(data, list | tuple):
            if len(data) not in (2, 3):
                raise ValueError(f"a pose is [x, y] or [x, y, theta], got {len(data)} numbers")
            return dict(zip(("x", "y", "theta"), data, strict=False))
        return data

    @field_validator("x", "y", "theta")
    @classmethod
    def _finite(cls, v: float) -> float:
        if not math.isfinite(v):
            raise ValueError("must be a finite number")
        return v

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.theta)


class Workspace(_Model):
    """The room: a rectangle [0, width] x [0, height] in metres, origin at a corner."""

    width: float = Field(4.0, gt=0, description="extent along x (m)")
    height: float = Field(5.2, gt=0, description="extent along y (m)")
    resolution: float = Field(0.1, gt=0, description="map resolution (m)")

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (0.0, 0.0, self.width, self.height)


class Robot(_Model):
    """Rear-axle simple car with a flat front bumper."""

    wheelbase: float = Field(0.29, gt=0, description="axle distance (m)")
    rear: float = Field(0.12, gt=0, description="rear axle to the back of the footprint, LB (m)")
    front: float = Field(0.375, gt=0, description="rear axle to the bumper, LF (m)")
    width: float = Field(0.285, gt=0, description="footprint width (m)")
    push_turning_radius: float | None = Field(
        None, gt=0, description="minimum turning radius while pushing, rho_p (m); default 1.43"
    )
    transit_turning_radius: float | None = Field(
        None, gt=0, description="minimum turning radius without an object, rho_np (m); default 1.09"
    )
    max_steer_push: Angle | None = Field(
        None, description="steering limit while pushing; derives rho_p = wheelbase / tan(limit)"
    )
    max_steer_transit: Angle | None = Field(
        None, description="steering limit in transit; derives rho_np = wheelbase / tan(limit)"
    )
    start: Pose2 = Field(default_factory=lambda: Pose2(x=0.5, y=0.4, theta=0.0))
    # Driving limits for timing a plan and tracking it (relotamp.plan.timing, controllers);
    # the planner ignores them.  Speeds and acceleration are the paper's MuSHR figures.
    push_speed: float = Field(0.295, gt=0, description="cruise speed while pushing an object (m/s)")
    transit_speed: float = Field(0.38, gt=0, description="cruise speed without an object (m/s)")
    max_acceleration: float = Field(
        0.73, gt=0, description="longitudinal acceleration and braking limit of the speed profile (m/s^2)"
    )
    max_steering: float = Field(
        0.34,
        gt=0,
        lt=math.pi / 2,
        description="physical steering limit a tracker may command (rad); MuSHR's is 0.34, above "
        "atan(wheelbase / rho_np) = 0.26 so that a tracker has room to correct",
    )
    max_steering_rate: float = Field(
        2.0,
        gt=0,
        description="steering servo rate limit (rad/s); a conservative figure for a hobby steering "
        "servo (0.1-0.2 s per 60 deg at the horn, less at the wheels): lock to lock in 0.34 s",
    )

    #: the driving limits: they time and track a plan, but the planner ignores them (and so
    #: does the task hash, `relotamp.plan.model.task_hash`)
    DRIVING_FIELDS: ClassVar[tuple[str, ...]] = (
        "push_speed",
        "transit_speed",
        "max_acceleration",
        "max_steering",
        "max_steering_rate",
    )

    @field_validator(*DRIVING_FIELDS)
    @classmethod
    def _finite_limit(cls, v: float) -> float:
        if not math.isfinite(v):
            raise ValueError("must be a finite number")
        return v

    def car_limits(self) -> CarLimits:
        """The `CarLimits` a controller tracks with (speed limit: the larger cruise speed)."""
        from relotamp.interfaces.controller import CarLimits

        return CarLimits(
            wheelbase=self.wheelbase,
            max_steering=self.max_steering,
            max_steering_rate=self.max_steering_rate,
            max_speed=max(self.push_speed, self.transit_speed),
            max_acceleration=self.max_acceleration,
        )

    @model_validator(mode="after")
    def _radii(self) -> Robot:
        for radius, steer, label in (
            (self.push_turning_radius, self.max_steer_push, "push"),
            (self.transit_turning_radius, self.max_steer_transit, "transit"),
        ):
            if radius is not None and steer is not None:
                raise ValueError(f"give either {label}_turning_radius or max_steer_{label}, not both")
            if steer is not None and not (0.0 < steer < math.pi / 2):
                raise ValueError(f"max_steer_{label} must be in (0, 90 deg), got {steer:.4f} rad")
        return self

    @property
    def rho_push(self) -> float:
        if self.push_turning_radius is not None:
            return self.push_turning_radius
        if self.max_steer_push is not None:
            return self.wheelbase / math.tan(self.max_steer_push)
        return 1.43

    @property
    def rho_transit(self) -> float:
        if self.transit_turning_radius is not None:
            return self.transit_turning_radius
        if self.max_steer_transit is not None:
            return self.wheelbase / math.tan(self.max_steer_transit)
        return 1.09


class Shape(_Model):
    """A convex polygon: either `square: side` or explicit `vertices` (body frame, m)."""

    model_config = ConfigDict(
        json_schema_extra=_one_of_forms(
            {"type": "number", "exclusiveMinimum": 0, "description": "side of a square (m)"}
        )
    )

    square: float | None = Field(None, gt=0, description="side length of a square (m)")
    vertices: list[tuple[float, float]] | None = Field(
        None, description="convex polygon vertices in the object frame (m), origin inside"
    )

    @model_validator(mode="before")
    @classmethod
    def _from_number(cls, data: Any) -> Any:
        if isinstance(data, int | float) and not isinstance(data, bool):
            return {"square": data}
        if isinstance(data, dict) and "vertices" in data and isinstance(data["vertices"], list):
            data = dict(data)
            data["vertices"] = [tuple(v) if isinstance(v, list) else v for v in data["vertices"]]
        return data

    @model_validator(mode="after")
    def _one_of(self) -> Shape:
        if (self.square is None) == (self.vertices is None):
            raise ValueError("give exactly one of 'square' (side length) or 'vertices'")
        if self.vertices is not None:
            from relotamp.geometry import ConvexPolygon

            ConvexPolygon.from_vertices(self.vertices)  # raises ValueError with the reason
        return self

    def polygon(self):
        """The `ConvexPolygon` of this shape (geometry imported lazily)."""
        from relotamp.geometry import ConvexPolygon

        if self.square is not None:
            return ConvexPolygon.square(self.square)
        return ConvexPolygon.from_vertices(self.vertices)


class ObjectSpec(_Model):
    """A rigid object to rearrange."""

    name: str = Field(min_length=1)
    shape: Shape = Field(default_factory=lambda: Shape(square=0.15))
    mass: float = Field(0.44, gt=0, description="kg")
    friction: float = Field(0.73, ge=0, description="bumper-object friction coefficient")
    pose: Pose2


class GoalSpec(_Model):
    """A goal pose; met in any accepted orientation (default: the object's symmetries)."""

    name: str = Field(min_length=1)
    pose: Pose2
    orientations: list[Angle] | None = Field(
        None, description="accepted absolute headings; default: pose.theta plus the shape's symmetries"
    )


class PlannerSettings(_Model):
    """Which method to run and with what budget; `options` go to named components."""

    method: str = Field("relopush-boss", min_length=1)
    components: dict[str, str] = Field(
        default_factory=dict,
        description="override the method's components: keys primitive, transit_planner, clearing, optimizer, sequencer",
    )
    budget: float = Field(60.0, gt=0, description="wall-clock budget (s)")
    seed: int = Field(0, ge=0)
    options: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="per-component options, keyed by component name"
    )


class Task(_Model):
    """A rearrangement task: room, robot, objects, goals, assignment and planner settings."""

    version: Literal[1] = SCHEMA_VERSION
    name: str = ""
    workspace: Workspace = Field(default_factory=Workspace)
    robot: Robot = Field(default_factory=Robot)
    objects: list[ObjectSpec] = Field(min_length=1)
    goals: list[GoalSpec] = Field(min_length=1)
    assignment: dict[str, str] | Literal["by_name", "by_order"] | None = Field(
        None,
        description="object name -> goal name; or 'by_name' (goal named like the object); "
        "or 'by_order'. Default: by_name when every object has a same-named goal, else by_order",
    )
    planner: PlannerSettings = Field(default_factory=PlannerSettings)

    def resolved_assignment(self) -> dict[str, str]:
        """Object name -> goal name, after applying the default rule (not validated here)."""
        if isinstance(self.assignment, dict):
            return dict(self.assignment)
        goal_names = [g.name for g in self.goals]
        mode = self.assignment
        if mode is None:
            mode = "by_name" if all(o.name in goal_names for o in self.objects) else "by_order"
        if mode == "by_name":
            return {o.name: o.name for o in self.objects}
        return {o.name: g for o, g in zip(self.objects, goal_names, strict=False)}

    def object(self, name: str) -> ObjectSpec:
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(name)

    def goal(self, name: str) -> GoalSpec:
        for g in self.goals:
            if g.name == name:
                return g
        raise KeyError(name)
