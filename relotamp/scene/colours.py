"""The colours of every scene element, shared by the matplotlib figures and the Meshcat view.

They follow the paper's figures: objects at their start poses yellow, goals teal; push
transfers (yellow-orange) and transits (blue) as in the path figure; prerelocation pushes
(P1) purple and obstacle relocations red.  PT-graph edges: direct pushes green, routes
through a blocking object's vertex orange, via a prerelocation purple, infeasible
candidates grey.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from relotamp.scene.model import Landscape

#: every colour of the scene, as "#rrggbb" (the viewer converts them to Rgba)
PALETTE: dict[str, str] = {
    "floor": "#fafafa",
    "wall": "#4d4d4d",
    "object_start": "#f5c400",  # yellow, as the paper's "initial" poses
    "object_goal": "#1a9c9c",  # teal, as the paper's "goal" poses
    "object_edge": "#5a4a00",
    "goal_edge": "#0b5757",
    "assignment": "#9a9a9a",
    "robot": "#8c8fa3",
    "robot_edge": "#3d3f4d",
    "bumper": "#1f1f1f",
    "label": "#1a1a1a",
    "prerelocation_pose": "#7570b3",
    # fixed obstacles: brown and hatched, so they never read as a movable (yellow) object;
    # occupied map areas in the wall's colour (the map says "wall" there)
    "fixed_obstacle": "#9c7a5b",
    "fixed_edge": "#3b2b1d",
    "map_occupied": "#4d4d4d",
    # an executed run (`--run`): magenta, a colour no plan path or PT-graph edge uses
    "executed": "#d4009e",
}

#: robot path colour by action kind
PATH_COLOURS: dict[str, str] = {
    "push": "#f08c00",  # push transfer (the paper's yellow path)
    "transit": "#4575b4",  # transit (the paper's blue path)
    "prerelocation": "#7570b3",  # P1 of a prerelocation
    "obstacle_relocation": "#d7302f",  # clearing a blocking object
}

PATH_LABELS: dict[str, str] = {
    "push": "push transfer",
    "transit": "transit",
    "prerelocation": "prerelocation push (P1)",
    "obstacle_relocation": "obstacle relocation",
}

#: PT-graph edge colour by kind
GRAPH_COLOURS: dict[str, str] = {
    "direct": "#2ca02c",
    "through_blocking": "#d95f02",
    "via_prerelocation": "#7570b3",
    "infeasible": "#b0b0b0",
}

#: markers of an optimiser's seeds on a cost landscape
SEED_COLOUR = "#e7298a"

GRAPH_LABELS: dict[str, str] = {
    "direct": "direct push to the goal",
    "through_blocking": "through a blocking object",
    "via_prerelocation": "via prerelocation",
    "infeasible": "infeasible candidate",
}


def hex_to_rgb(colour: str) -> tuple[float, float, float]:
    """'#rrggbb' -> (r, g, b) in [0, 1]."""
    c = colour.lstrip("#")
    return tuple(int(c[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


#: colour map of cost landscapes: dark = low cost, as in the paper's figure; neutral, so the
#: yellow objects and teal goals stay distinct on it
LANDSCAPE_CMAP = "bone"


def landscape_colours(landscape: Landscape) -> np.ndarray:
    """RGB (ny, nx, 3) in [0, 1] of a landscape's costs; NaN cells light grey."""
    from matplotlib import colormaps

    lo, hi = landscape.finite_range
    t = np.clip((landscape.cost - lo) / (hi - lo), 0.0, 1.0)
    rgb = colormaps[LANDSCAPE_CMAP](np.nan_to_num(t, nan=1.0))[..., :3]
    rgb[~np.isfinite(landscape.cost)] = 0.85
    return rgb
