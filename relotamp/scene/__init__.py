"""The 2-D content of a scene (room, objects, goals, robot, plan paths, PT-graph, a cost
landscape), read by the matplotlib figures (`relotamp.figures`) and the Meshcat viewer
plugin, so both show the same content in the same colours."""

from relotamp.scene.build import build_scene, check_plan_for_task
from relotamp.scene.colours import (
    GRAPH_COLOURS,
    GRAPH_LABELS,
    LANDSCAPE_CMAP,
    PALETTE,
    PATH_COLOURS,
    PATH_LABELS,
    SEED_COLOUR,
    hex_to_rgb,
    landscape_colours,
)
from relotamp.scene.graph import ptgraph_content
from relotamp.scene.landscape import cost_landscape
from relotamp.scene.model import (
    ExecutedTrace,
    GraphEdge,
    GraphVertex,
    Landscape,
    PathTrace,
    PrerelocationMark,
    Scene,
    SceneFixed,
    SceneObject,
)

__all__ = [
    "ExecutedTrace",
    "GRAPH_COLOURS",
    "GRAPH_LABELS",
    "LANDSCAPE_CMAP",
    "PALETTE",
    "PATH_COLOURS",
    "PATH_LABELS",
    "SEED_COLOUR",
    "GraphEdge",
    "GraphVertex",
    "Landscape",
    "PathTrace",
    "PrerelocationMark",
    "Scene",
    "SceneFixed",
    "SceneObject",
    "build_scene",
    "check_plan_for_task",
    "cost_landscape",
    "hex_to_rgb",
    "landscape_colours",
    "ptgraph_content",
]
