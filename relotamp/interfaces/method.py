"""Method presets (the `method` kind): which component of each kind, with which options."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

KINDS = ("primitive", "transit_planner", "clearing", "optimizer", "sequencer")
#: registry kind of each preset slot
SLOT_KIND = {
    "primitive": "motion_primitive",
    "transit_planner": "transit_planner",
    "clearing": "clearing",
    "optimizer": "optimizer",
    "sequencer": "sequencer",
}


@dataclass(frozen=True)
class MethodPreset:
    """A named, versioned combination of components; `options` maps a component name to its
    constructor keyword arguments."""

    name: str
    version: int
    sequencer: str
    optimizer: str | None
    primitive: str = "dubins"
    transit_planner: str = "hybrid-astar"
    clearing: str | None = "straight-line"
    description: str = ""
    options: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.name}-v{self.version}"

    def as_factory(self):
        return lambda: self

    def components(self) -> dict[str, str | None]:
        return {slot: getattr(self, slot) for slot in KINDS}

    def with_overrides(
        self, components: dict[str, str | None] | None = None, options: dict[str, dict[str, Any]] | None = None
    ) -> MethodPreset:
        merged = {k: dict(v) for k, v in self.options.items()}
        for name, opts in (options or {}).items():
            merged.setdefault(name, {}).update(opts)
        return replace(self, options=merged, **{k: v for k, v in (components or {}).items() if k in KINDS})
