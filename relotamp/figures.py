"""A matplotlib figure of a scene for papers and reports (`relotamp draw`).

The content comes from `relotamp.scene` (`build_scene`, the colours), which the Meshcat
viewer plugin reads too, so the figure and the interactive view show the same thing in the
same colours.  Matplotlib is imported only when drawing (Agg backend, no pyplot state).
The scene names are re-exported here for callers of `relotamp.figures`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from relotamp.errors import InputError
from relotamp.scene import (
    GRAPH_COLOURS,
    LANDSCAPE_CMAP,
    PALETTE,
    PATH_COLOURS,
    SEED_COLOUR,
    Landscape,
    Scene,
    build_scene,
    check_plan_for_task,
    cost_landscape,
    hex_to_rgb,
    landscape_colours,
    ptgraph_content,
)

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.task.model import Task

__all__ = [
    "GRAPH_COLOURS",
    "PALETTE",
    "PATH_COLOURS",
    "SEED_COLOUR",
    "build_scene",
    "check_plan_for_task",
    "cost_landscape",
    "draw",
    "figure",
    "hex_to_rgb",
    "landscape_colours",
    "ptgraph_content",
]

#: wall thickness drawn around the room (m) and the margin of the axes beyond it (m)
WALL = 0.05
MARGIN = 0.25


def figure(
    task: Task,
    plan: Plan | None = None,
    *,
    scene: Scene | None = None,
    graph: bool = False,
    infeasible: bool = False,
    landscape: str | int | None = None,
    labels: bool = True,
    legend: bool = True,
    title: str | None = None,
    width: float = 5.0,
    arrows: bool = False,
    axes: bool = True,
    grid: bool = False,
):
    """A matplotlib (Figure, Axes) of the scene, in data coordinates = metres; `axes`
    labels both axes in metres (ticks every 0.5 or 1 m), `grid` adds a metre grid.

    The axes keep an equal aspect; `fig.dpi` and `ax.transData` map metres to pixels of a
    PNG saved at that dpi without a tight bounding box (as `draw` does).  `arrows` draws
    each object's start-goal connection as an arrow towards the goal (scenario pictures)."""
    if scene is None:
        scene = build_scene(task, plan, graph=graph, infeasible=infeasible, landscape=landscape)
    fig, ax, bar_band = _axes(scene, legend, width, axes, grid)
    _room(ax, scene)
    if scene.landscape is not None:
        _landscape(fig, ax, scene.landscape)
    _graph(ax, scene)
    _objects_and_paths(ax, scene, arrows)
    if scene.landscape is not None:
        _landscape_marks(ax, scene.landscape, labels)
    if labels:
        _labels(ax, scene)
    title = scene.name if title is None else title
    if title:
        x0, _, _, y1 = scene.bounds
        ax.text(x0, y1 + WALL + 0.04, title, ha="left", va="bottom", fontsize=8, color=PALETTE["label"])
    if legend:
        _legend(fig, scene, bar_band)
    return fig, ax


#: inches around the room for the tick labels of `axes=True`: left, bottom, right, top
AXIS_BANDS = (0.45, 0.38, 0.12, 0.05)


def _axes(scene: Scene, legend: bool, width: float, axes: bool = True, grid: bool = False):
    """A figure sized to the room (plus bands below for the legend and a colour bar, and
    around it for the metre axes)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MultipleLocator

    x0, y0, x1, y1 = scene.bounds
    w, h = x1 - x0 + 2 * MARGIN, y1 - y0 + 2 * MARGIN
    bar_band = 0.6 if scene.landscape is not None else 0.0  # inches for the landscape's colour bar
    band = (0.75 if legend else 0.0) + bar_band
    left, below, right, top = AXIS_BANDS if axes else (0.0, 0.0, 0.0, 0.0)
    ax_w = width - left - right
    ax_h = ax_w * h / w
    # a height of whole 1/50 inches (the slack above the room): whole pixels at 50, 100, 150, … dpi
    fig_h = math.ceil((ax_h + band + below + top) * 50 - 1e-9) / 50
    fig = Figure(figsize=(width, fig_h), dpi=150)
    FigureCanvasAgg(fig)  # the Agg backend, without pyplot's global state
    ax = fig.add_axes((left / width, (band + below) / fig_h, ax_w / width, ax_h / fig_h))
    ax.set_xlim(x0 - MARGIN, x1 + MARGIN)
    ax.set_ylim(y0 - MARGIN, y1 + MARGIN)
    ax.set_aspect("equal", adjustable="box")
    if not axes:
        ax.set_axis_off()
        return fig, ax, bar_band
    step = 0.5 if max(x1 - x0, y1 - y0) <= 6 else 1.0
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MultipleLocator(step))
    ax.tick_params(labelsize=6, length=2, pad=1.5, colors=PALETTE["label"])
    ax.set_xlabel("x (m)", fontsize=7, labelpad=1, color=PALETTE["label"])
    ax.set_ylabel("y (m)", fontsize=7, labelpad=1, color=PALETTE["label"])
    for spine in ax.spines.values():
        spine.set_linewidth(0.4)
    if grid:
        ax.grid(True, color=PALETTE["label"], alpha=0.2, lw=0.4, zorder=0.6)
        ax.set_axisbelow(False)
    return fig, ax, bar_band


def _rect(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def _room(ax, scene: Scene) -> None:
    from matplotlib.patches import Polygon

    x0, y0, x1, y1 = scene.bounds
    walls = _rect(x0 - WALL, y0 - WALL, x1 + WALL, y1 + WALL)
    ax.add_patch(Polygon(walls, closed=True, facecolor=PALETTE["wall"], edgecolor="none", zorder=0))
    ax.add_patch(Polygon(_rect(x0, y0, x1, y1), closed=True, facecolor=PALETTE["floor"], zorder=0.5))


def _landscape(fig, ax, land: Landscape) -> None:
    """The cost heat map and its colour bar."""
    lo, hi = land.finite_range
    mesh = ax.pcolormesh(
        land.xs,
        land.ys,
        np.ma.masked_invalid(land.cost),
        cmap=LANDSCAPE_CMAP,
        vmin=lo,
        vmax=hi,
        shading="nearest",
        zorder=0.6,
        rasterized=True,
    )
    fig_h = fig.get_figheight()
    cax = fig.add_axes((0.12, 0.36 / fig_h, 0.76, 0.09 / fig_h))
    bar = fig.colorbar(mesh, cax=cax, orientation="horizontal", extend="max")
    bar.ax.tick_params(labelsize=6)
    bar.set_label(
        f"L(P1) + L(P2) of {land.object} (m) at heading {np.degrees(land.heading):.0f} deg "
        f"(P1 on face {land.start_face}, P2 on face {land.departure_face}); dark = low",
        fontsize=6,
    )


def _graph(ax, scene: Scene) -> None:
    from matplotlib.patches import Polygon

    room = Polygon(_rect(*scene.bounds), closed=True, transform=ax.transData)
    for e in scene.graph_edges:
        if len(e.xy):
            width = 0.6 if e.kind == "infeasible" else 0.9
            (line,) = ax.plot(*e.xy.T, color=GRAPH_COLOURS[e.kind], lw=width, alpha=0.7, zorder=1)
            line.set_clip_path(room)  # infeasible candidates may leave the room
    for v in scene.graph_vertices:
        colour = PALETTE["goal_edge"] if v.at_goal else PALETTE["object_edge"]
        ax.plot(*v.pose[:2], marker=(3, 0, np.degrees(v.pose[2]) - 90), ms=3, color=colour, zorder=1.1, lw=0)


def _objects_and_paths(ax, scene: Scene, arrows: bool) -> None:
    """Start-goal connections, goals, the robot's paths, prerelocation poses, the objects at
    their starts and the robot, bottom to top."""
    from matplotlib.patches import Polygon

    def outline(xy, face, edge, zorder, lw=0.6, ls="-"):
        ax.add_patch(Polygon(xy, closed=True, facecolor=face, edgecolor=edge, lw=lw, ls=ls, zorder=zorder))

    for o in scene.objects:  # dotted lines connect start and goal, as in the paper
        if arrows:
            style = {"arrowstyle": "-|>", "ls": ":", "lw": 0.8, "color": PALETTE["assignment"], "shrinkB": 6}
            ax.annotate("", xy=tuple(o.goal[:2]), xytext=tuple(o.start[:2]), arrowprops=style, zorder=1.2)
        else:
            xs, ys = [o.start[0], o.goal[0]], [o.start[1], o.goal[1]]
            ax.plot(xs, ys, ls=":", lw=0.8, color=PALETTE["assignment"], zorder=1.2)
    for o in scene.objects:
        outline(o.goal_xy, PALETTE["object_goal"], PALETTE["goal_edge"], 2)
    for t in scene.paths:
        ax.plot(*t.xy.T, color=PATH_COLOURS[t.kind], lw=1.4, zorder=3, solid_capstyle="round")
    for m in scene.prerelocations:
        outline(m.xy, "none", PALETTE["prerelocation_pose"], 3.5, lw=1.2, ls="--")
        for p in m.robot_poses:
            tip = (p[0] + 0.12 * np.cos(p[2]), p[1] + 0.12 * np.sin(p[2]))
            style = {"arrowstyle": "->", "color": PALETTE["prerelocation_pose"], "lw": 1.0}
            ax.annotate("", xy=tip, xytext=(p[0], p[1]), arrowprops=style, zorder=3.6)
    for o in scene.objects:
        outline(o.start_xy, PALETTE["object_start"], PALETTE["object_edge"], 4)
    outline(scene.robot_start_xy, PALETTE["robot"], PALETTE["robot_edge"], 4)
    ax.plot(*scene.bumper_start_xy.T, color=PALETTE["bumper"], lw=2.5, zorder=4.1, solid_capstyle="butt")


def _landscape_marks(ax, land: Landscape, labels: bool) -> None:
    """The optimum o_pre and the optimiser's seeds on the landscape."""
    ax.plot(*land.o_pre[:2], marker="*", ms=9, color="white", mec="black", mew=0.6, lw=0, zorder=6)
    for label, p in land.seeds:
        ax.plot(*p[:2], marker="X", ms=7, color=SEED_COLOUR, mec="white", mew=0.5, lw=0, zorder=6)
        if labels:
            ax.text(p[0] + 0.06, p[1] + 0.06, label, fontsize=5, color=SEED_COLOUR, zorder=6)


def _labels(ax, scene: Scene) -> None:
    for o in scene.objects:
        top = o.start_xy[:, 1].max()
        ax.text(o.start[0], top + 0.03, o.name, ha="center", va="bottom", fontsize=7, color=PALETTE["label"], zorder=5)
        below = o.goal_xy[:, 1].min()  # below the goal: an arriving object's name stays clear
        ax.text(
            o.goal[0],
            below - 0.03,
            o.goal_name,
            ha="center",
            va="top",
            fontsize=7,
            color=PALETTE["goal_edge"],
            zorder=5,
        )
    for m in scene.prerelocations:
        colour = PALETTE["prerelocation_pose"]
        ax.text(
            m.pose[0],
            m.xy[:, 1].min() - 0.03,
            f"{m.object} pre",
            ha="center",
            va="top",
            fontsize=6,
            color=colour,
            zorder=5,
        )


def _legend(fig, scene: Scene, bar_band: float) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from relotamp.scene.legend import legend_entries

    handles = []
    for e in legend_entries(scene):
        if e.kind == "patch":
            handles.append(Patch(facecolor=e.colour, edgecolor=e.edge, label=e.label))
        elif e.kind == "dashed":
            handles.append(Patch(facecolor="none", edgecolor=e.colour, ls="--", label=e.label))
        elif e.kind == "line":
            lw = 1.0 if e.label.startswith("PT-graph") else 1.6
            handles.append(Line2D([], [], color=e.colour, lw=lw, label=e.label))
        else:
            size = 8 if e.marker == "*" else 7
            handles.append(Line2D([], [], marker=e.marker, color=e.colour, mec=e.edge, lw=0, ms=size, label=e.label))
    fig.legend(
        handles=handles,
        loc="lower center",
        ncol=2,
        fontsize=6,
        frameon=False,
        borderaxespad=0.2,
        bbox_to_anchor=(0.5, bar_band / fig.get_figheight()),
    )


def draw(
    task: Task,
    plan: Plan | None = None,
    path: str | Path | None = None,
    *,
    overwrite: bool = False,
    graph: bool = False,
    infeasible: bool = False,
    landscape: str | int | None = None,
    labels: bool = True,
    legend: bool = True,
    title: str | None = None,
    width: float = 5.0,
    dpi: int = 150,
    arrows: bool = False,
    axes: bool = True,
    grid: bool = False,
) -> Path:
    """Write a PNG (or any matplotlib format, by suffix) figure of the scene to `path`.

    Refuses to replace an existing file unless `overwrite`.  Returns the path."""
    if path is None:
        raise ValueError("draw() needs the output path")
    path = Path(path)
    if path.exists() and not overwrite:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    if path.is_dir():
        raise InputError(f"{path} is a directory")
    if plan is not None:
        check_plan_for_task(task, plan)
    fig, _ = figure(
        task,
        plan,
        graph=graph,
        infeasible=infeasible,
        landscape=landscape,
        labels=labels,
        legend=legend,
        title=title,
        width=width,
        arrows=arrows,
        axes=axes,
        grid=grid,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(path, dpi=dpi)
    except ValueError as exc:  # unknown format suffix
        raise InputError(f"{path}: {exc}") from None
    return path
