"""The `--html` replay: a Meshcat recording of the simulated run, with the plan's path,
goals and prerelocations as a ghost drawn by the Meshcat viewer plugin (the same scene
code as `relotamp view`), and an executed run's record as another (`simulate --run`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from relotamp.errors import InputError
from relotamp.files import write_text_atomic

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.run_record import ExecutedRun
    from relotamp.task.model import Task

#: what the viewer draws that the simulation shows itself (room, blocks, car, their labels)
_DUPLICATES = ("room", "objects", "robot", "labels/objects", "assignment")


def new_meshcat() -> Any:
    """A Meshcat on localhost, not announced (only its StaticHtml page is used)."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatParams

    logging.getLogger("drake").setLevel(logging.WARNING)
    params = MeshcatParams()
    params.host = "localhost"
    params.show_stats_plot = False
    try:
        return Meshcat(params)
    except RuntimeError as exc:
        raise InputError(f"cannot start Meshcat: {exc}") from None


def draw_ghost(meshcat: Any, task: Task, plan: Plan, run: ExecutedRun | None = None) -> None:
    """The plan as a ghost: its paths by kind, goal tiles and names, prerelocation marks;
    with `run`, the executed run as a second ghost (its car path, the car and the observed
    objects at their final poses, its summary), as `relotamp view --run` draws it."""
    from relotamp_meshcat_viewer.scene import ROOT, draw_scene

    from relotamp.scene import build_scene

    draw_scene(meshcat, build_scene(task, plan, graph=False, run=run), labels=True, graph_visible=False)
    for leaf in _DUPLICATES:
        meshcat.Delete(f"{ROOT}/{leaf}")


def set_camera(meshcat: Any, task: Task) -> None:
    """The viewer's 3-D camera: from beyond the south wall, looking at the room's centre
    (set after the run: the visualiser's first publish resets the scene's camera)."""
    import numpy as np

    x0, y0, x1, y1 = task.workspace.bounds
    cx, cy, h = 0.5 * (x0 + x1), 0.5 * (y0 + y1), y1 - y0
    meshcat.ResetRenderMode()
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)
    meshcat.SetCameraPose(np.array([cx, y0 - 0.12 * h, 0.8 * h]), np.array([cx, cy - 0.02 * h, 0.0]))


def write_page(meshcat: Any, path: Path, title: str, overwrite: bool) -> Path:
    """Write Meshcat's self-contained page (with the recording) to `path`, atomically."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    page = meshcat.StaticHtml().replace("<title>Drake MeshCat</title>", f"<title>{title}</title>", 1)
    return write_text_atomic(path, page)
