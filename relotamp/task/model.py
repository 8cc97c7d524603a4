"""The task file model, schema version 1 (pydantic v2, strict, frozen).

Defaults are the paper's values (DESIGN.md §3), so a task may give only objects and goals.
Structural rules live here; rules that relate several fields (overlaps, bijection,
containment) live in `relotamp.task.checks` so that each can be reported with its own
field path and line.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationInfo, field_validator, model_validator

from relotamp import limits
from relotamp.task.angles import Angle

if TYPE_CHECKING:
    from relotamp.interfaces.controller import CarLimits

SCHEMA_VERSION = 1

#: fields whose numbers are not the task's to bound (free-form component options)
_UNBOUNDED_FIELDS = frozenset({"options"})


def _over(value: Any, bound: float, where: str = "") -> tuple[str, float] | None:
    """(index path, number) of the first float in a number or (nested) list/tuple of numbers
    whose magnitude is over `bound`; None when all are within."""
    if isinstance(value, float):
        return (where, value) if abs(value) > bound else None
    if isinstance(value, list | tuple):
        for i, v in enumerate(value):
            found = _over(v, bound, f"{where}[{i}]")
            if found is not None:
                return found
    return None


def _in_range(value: float, field: str, low: float | None = None, high: float | None = None) -> float:
    """`value` within the limits `low` (name min_resolution etc.) and `high`, else ValueError."""
    lim = limits.current()
    if low is not None and value < low:
        name = "min_object_size" if field == "object size" else "min_resolution"
        raise ValueError(
            f"{field} is {value:g} m; the smallest allowed is {low:g} m ({name}; lower it with "
            f"{limits.ENV_LIMITS}={name}=N)"
        )
    if high is not None and value > high:
        raise ValueError(limits.limit_error(field, f"{value:g} m", "max_room_size", f"{lim.max_room_size:g} m"))
    return value


class _Model(BaseModel):
    # allow_inf_nan=False: every float field (and list of floats) is finite
    model_config = ConfigDict(strict=True, frozen=True, extra="forbid", allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _bounded(cls, value: Any, info: ValidationInfo) -> Any:
        """Every number of a task is finite and within `max_abs_number` (new fields too)."""
        if info.field_name in _UNBOUNDED_FIELDS:
            return value
        lim = limits.current()
        found = _over(value, lim.max_abs_number)
        if found is not None:
            where, number = found
            what = f"the magnitude of {info.field_name}{where}"
            raise ValueError(limits.limit_error(what, f"{number:g}", "max_abs_number", f"{lim.max_abs_number:g}"))
        return value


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
    """The room: the rectangle [0, width] x [0, height] (m, origin at a corner), or a simple
    polygon `boundary`, or the extent of a ROS occupancy `map` (whose occupied cells become
    fixed geometry).  With a boundary or a map, width and height are its bounding box's
    extent (filled in when absent)."""

    width: float = Field(4.0, gt=0, description="extent along x (m); with a boundary or map, its bounding box's")
    height: float = Field(5.2, gt=0, description="extent along y (m); with a boundary or map, its bounding box's")
    resolution: float = Field(0.1, gt=0, description="map resolution (m)")
    boundary: list[tuple[float, float]] | None = Field(
        None, description="the room as a simple polygon [[x, y], ...] (m); default: the width x height rectangle"
    )
    map: str | None = Field(
        None,
        min_length=1,
        description="a ROS map_server map (YAML + PGM/PNG), relative to the task file: its extent is the room, "
        "its occupied (and unknown) cells fixed obstacles",
    )
    #: the read `relotamp.task.maps.OccupancyMap` of `map` (None without one)
    _map: Any = PrivateAttr(None)

    @model_validator(mode="before")
    @classmethod
    def _extent(cls, data: Any, info: ValidationInfo) -> Any:
        """Fill width and height from the boundary's or the map's bounding box (and check
        them when given), so that `bounds` is that box whatever the form."""
        if not isinstance(data, dict) or (data.get("boundary") is None and data.get("map") is None):
            return data
        if data.get("boundary") is not None and data.get("map") is not None:
            raise ValueError("give either a boundary or a map, not both")
        data = dict(data)
        box = None
        if isinstance(data.get("map"), str) and data["map"]:
            box = _read_map(data["map"], info).bounds
        elif isinstance(data.get("boundary"), list):
            data["boundary"] = [tuple(v) if isinstance(v, list) else v for v in data["boundary"]]
            box = _boundary_box(data["boundary"])
        if box is None:
            return data  # malformed: the field validators say why
        for key, extent in (("width", box[2] - box[0]), ("height", box[3] - box[1])):
            given = data.get(key)
            if isinstance(given, int | float) and not isinstance(given, bool):
                if abs(given - extent) > 1e-9 * max(1.0, extent):
                    source = "map" if data.get("map") else "boundary"
                    raise ValueError(
                        f"{key} {given:g} m does not match the {source}'s extent {extent:g} m; leave {key} out"
                    )
            else:
                data[key] = float(extent)
        return data

    @field_validator("width", "height")
    @classmethod
    def _room_size(cls, v: float, info: ValidationInfo) -> float:
        return _in_range(v, f"the room's {info.field_name}", high=limits.current().max_room_size)

    @field_validator("resolution")
    @classmethod
    def _resolution(cls, v: float) -> float:
        return _in_range(v, "the resolution", low=limits.current().min_resolution)

    @field_validator("boundary")
    @classmethod
    def _simple_polygon(cls, v: list[tuple[float, float]] | None) -> list[tuple[float, float]] | None:
        if v is None:
            return v
        from relotamp.task.room import check_boundary

        check_boundary(v)  # raises ValueError with the reason
        return v

    @model_validator(mode="after")
    def _attach_map(self, info: ValidationInfo) -> Workspace:
        if self.map is not None:
            self._map = _read_map(self.map, info)
        return self

    @property
    def occupancy(self):
        """The `OccupancyMap` of `map`, or None."""
        return self._map

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax): the rectangle, or the boundary's or map's bounding box."""
        if self._map is not None:
            return self._map.bounds
        if self.boundary is not None:
            return _boundary_box(self.boundary)
        return (0.0, 0.0, self.width, self.height)

    @property
    def is_rectangle(self) -> bool:
        """The plain width x height room of schema version 1 (no boundary, no map)."""
        return self.boundary is None and self.map is None


def _boundary_box(vertices: list[Any]) -> tuple[float, float, float, float] | None:
    try:
        xs = [float(v[0]) for v in vertices]
        ys = [float(v[1]) for v in vertices]
    except (TypeError, ValueError, IndexError):
        return None
    if not xs or not all(math.isfinite(q) for q in xs + ys):
        return None
    return (min(xs), min(ys), max(xs), max(ys))


def _read_map(name: str, info: ValidationInfo):
    """The map `name`, relative to the validation context's `base_dir` (the task file's
    folder; the current directory without one).  `MapError` is a ValueError here."""
    from pathlib import Path

    from relotamp.task.maps import MapError, read_map_cached

    base = Path((info.context or {}).get("base_dir", "."))
    try:
        return read_map_cached(base / name)
    except MapError as exc:
        raise ValueError(str(exc)) from None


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

    @field_validator("wheelbase", "rear", "front", "width", "push_turning_radius", "transit_turning_radius")
    @classmethod
    def _length(cls, v: float | None, info: ValidationInfo) -> float | None:
        if v is None:
            return v
        lim = limits.current()
        return _in_range(v, f"the robot's {info.field_name}", low=lim.min_resolution, high=lim.max_room_size)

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
        for label, rho in (("push", self.rho_push), ("transit", self.rho_transit)):
            _in_range(rho, f"the {label} turning radius", low=limits.current().min_resolution)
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
            lim = limits.current()
            if len(data["vertices"]) > lim.max_polygon_vertices:
                raise ValueError(
                    limits.limit_error(
                        "the number of vertices",
                        len(data["vertices"]),
                        "max_polygon_vertices",
                        lim.max_polygon_vertices,
                    )
                )
            data = dict(data)
            data["vertices"] = [tuple(v) if isinstance(v, list) else v for v in data["vertices"]]
        return data

    @model_validator(mode="after")
    def _one_of(self) -> Shape:
        if (self.square is None) == (self.vertices is None):
            raise ValueError("give exactly one of 'square' (side length) or 'vertices'")
        lim = limits.current()
        if self.square is not None:
            _in_range(self.square, "object size", low=lim.min_object_size, high=lim.max_room_size)
        if self.vertices is not None:
            from relotamp.geometry import ConvexPolygon

            ConvexPolygon.from_vertices(self.vertices)  # raises ValueError with the reason
            xs, ys = [v[0] for v in self.vertices], [v[1] for v in self.vertices]
            _in_range(min(max(xs) - min(xs), max(ys) - min(ys)), "object size", low=lim.min_object_size)
            _in_range(max(max(xs) - min(xs), max(ys) - min(ys)), "object size", high=lim.max_room_size)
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


class ObstacleSpec(_Model):
    """A fixed convex obstacle: never moved, never touched (a pillar, a shelf, a table)."""

    name: str = Field(min_length=1)
    shape: Shape = Field(
        description="the obstacle's convex polygon, in an object's forms (0.5, {square: ..}, {vertices: ..})"
    )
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
    obstacles: list[ObstacleSpec] = Field(
        default_factory=list, description="fixed convex obstacles; they never move and nothing may touch them"
    )
    assignment: dict[str, str] | Literal["by_name", "by_order"] | None = Field(
        None,
        description="object name -> goal name; or 'by_name' (goal named like the object); "
        "or 'by_order'. Default: by_name when every object has a same-named goal, else by_order",
    )
    planner: PlannerSettings = Field(default_factory=PlannerSettings)

    @field_validator("version", mode="before")
    @classmethod
    def _integer_version(cls, v: Any) -> Any:
        if type(v) is not int:  # 1.0 and true compare equal to 1
            raise ValueError(f"version must be the integer {SCHEMA_VERSION}, got {v!r}")
        return v

    @field_validator("objects", "goals", "obstacles", mode="before")
    @classmethod
    def _not_too_many(cls, v: Any, info: ValidationInfo) -> Any:
        lim = limits.current()
        if isinstance(v, list) and len(v) > lim.max_objects:
            raise ValueError(
                limits.limit_error(f"the number of {info.field_name}", len(v), "max_objects", lim.max_objects)
            )
        return v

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
