"""The legend of a scene: what each colour means, for the figures' legend and the Meshcat
page's overlay, so both list the same entries in the same colours."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

from relotamp.scene.colours import GRAPH_COLOURS, GRAPH_LABELS, PALETTE, PATH_COLOURS, PATH_LABELS, SEED_COLOUR
from relotamp.scene.model import Scene


@dataclass(frozen=True)
class LegendEntry:
    """One legend row: a filled `patch` (face and edge colour), a `line`, a dashed
    outline (`dashed`) or a `marker` ('*' or 'X')."""

    label: str
    kind: Literal["patch", "line", "dashed", "marker"]
    colour: str
    edge: str | None = None
    marker: str | None = None
    hatch: str | None = None  # a patch's hatching in the figures (matplotlib's pattern)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def legend_entries(scene: Scene) -> list[LegendEntry]:
    """The entries for what `scene` shows: objects, goals, robot, fixed obstacles and map
    cells when there are any, each path kind present,
    prerelocation poses, an executed run's path and poses, PT-graph edge kinds, and a landscape's optimum and seeds."""
    entries = [
        LegendEntry("object (start)", "patch", PALETTE["object_start"], PALETTE["object_edge"]),
        LegendEntry("goal", "patch", PALETTE["object_goal"], PALETTE["goal_edge"]),
        LegendEntry("robot (start)", "patch", PALETTE["robot"], PALETTE["robot_edge"]),
    ]
    if any(f.kind == "obstacle" for f in scene.fixed):
        entries.append(
            LegendEntry("fixed obstacle", "patch", PALETTE["fixed_obstacle"], PALETTE["fixed_edge"], hatch="////")
        )
    if any(f.kind == "map" for f in scene.fixed):
        entries.append(LegendEntry("occupied (map)", "patch", PALETTE["map_occupied"]))
    kinds = sorted({t.kind for t in scene.paths}, key=list(PATH_COLOURS).index)
    entries += [LegendEntry(PATH_LABELS[k], "line", PATH_COLOURS[k]) for k in kinds]
    if scene.prerelocations:
        entries.append(LegendEntry("prerelocation pose", "dashed", PALETTE["prerelocation_pose"]))
    gkinds = sorted({e.kind for e in scene.graph_edges}, key=list(GRAPH_COLOURS).index)
    entries += [LegendEntry("PT-graph: " + GRAPH_LABELS[k], "line", GRAPH_COLOURS[k]) for k in gkinds]
    if scene.executed is not None:
        entries.append(LegendEntry("executed path (record)", "line", PALETTE["executed"]))
        entries.append(LegendEntry("executed car, objects (record)", "dashed", PALETTE["executed"]))
    land = scene.landscape
    if land is not None:
        entries.append(LegendEntry("prerelocation o_pre (optimum)", "marker", "#ffffff", "#000000", "*"))
        if land.seeds:
            entries.append(LegendEntry("seeds", "marker", SEED_COLOUR, "#ffffff", "X"))
    return entries
