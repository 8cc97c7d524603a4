"""`relotamp import-map`: read a ROS map_server map and show the fixed geometry relotamp
makes of it (optionally as task-file fields, and as a figure)."""

from __future__ import annotations

from pathlib import Path

import typer

from relotamp.cli.common import Outputs, out, reports_errors


@reports_errors
def import_map(
    map_file: Path = typer.Argument(..., metavar="MAP", help="a ROS map_server YAML (with its PGM or PNG image)"),
    output: Path | None = typer.Option(
        None,
        "-o",
        "--output",
        help="write the geometry as task-file fields (workspace.boundary, obstacles) to this YAML",
    ),
    figure: Path | None = typer.Option(None, "--draw", help="draw the room and its occupied rectangles to this figure"),
    force: bool = typer.Option(False, "--force", help="overwrite existing output files"),
) -> None:
    """Read a ROS occupancy map: its extent becomes the room's boundary, its occupied and
    unknown cells merged rectangles of fixed geometry.  Prints what it made."""
    from relotamp.cli.task_commands import document_yaml
    from relotamp.task.maps import map_document, read_map

    outputs = Outputs(force)
    outputs.add(output, "-o")
    outputs.add(figure, "--draw")
    occ = read_map(map_file)
    rows, cols = occ.occupied.shape
    x0, y0, x1, y1 = occ.bounds
    cells = int(occ.occupied.sum())
    out.print(f"{map_file}: {cols} x {rows} cells at {occ.resolution:g} m ({occ.mode} mode)", highlight=False)
    out.print(f"  room: x {x0:g} .. {x1:g}, y {y0:g} .. {y1:g} m ({x1 - x0:g} x {y1 - y0:g} m)", highlight=False)
    share = 100.0 * cells / max(1, rows * cols)
    out.print(f"  occupied or unknown: {cells} cells ({share:.1f} %)", highlight=False)
    out.print(f"  fixed geometry: {len(occ.rectangles)} merged rectangle(s) covering them", highlight=False)
    with outputs:
        if output is not None:
            outputs.write_text(output, document_yaml(map_document(occ)))
        if figure is not None:
            with outputs.writing(figure) as tmp:
                _draw(occ, map_file, tmp, figure.suffix)
        for path in outputs.commit():
            out.print(f"written to {path}", highlight=False)


def _draw(occ, map_file: Path, tmp: Path, suffix: str) -> None:
    """A figure of the map's room: a task with no objects is not valid, so draw the room
    and its occupied rectangles directly with the scene's colours."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from relotamp.scene import PALETTE

    x0, y0, x1, y1 = occ.bounds
    w, h = x1 - x0, y1 - y0
    fig = Figure(figsize=(5.0, 5.0 * h / w + 0.3), dpi=150)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0 - 0.3 / fig.get_figheight()))
    ax.add_patch(Rectangle((x0, y0), w, h, facecolor=PALETTE["floor"], edgecolor=PALETTE["wall"], lw=2))
    for a, b, c, d in occ.rectangles.tolist():
        ax.add_patch(Rectangle((a, b), c - a, d - b, facecolor=PALETTE["map_occupied"], edgecolor="white", lw=0.3))
    ax.set_xlim(x0 - 0.05 * w, x1 + 0.05 * w)
    ax.set_ylim(y0 - 0.05 * h, y1 + 0.05 * h)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(f"{map_file.name}: {len(occ.rectangles)} rectangles", fontsize=8)
    fig.savefig(tmp, format=suffix.lstrip(".") or "png")
