"""The "meshcat" viewer: a task and plan in pydrake's built-in Meshcat.

`show` serves the scene live on localhost (the URL stays valid while this viewer object
lives); `export_html` writes Meshcat's self-contained page (`Meshcat.StaticHtml()`: the
three.js viewer, the scene tree and the animation in one file that opens offline).  The
exported page also carries a small JSON manifest (`<script id="relotamp-scene">`) naming
the task, the objects, the scene paths, the camera bounds and the animation length, for
tools and tests that inspect the file without a browser.
"""

from __future__ import annotations

import html as html_lib
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from relotamp.errors import InputError
from relotamp.files import write_text_atomic
from relotamp.interfaces.viewer import Viewer

if TYPE_CHECKING:
    from relotamp.plan.model import Plan
    from relotamp.run_record import ExecutedRun
    from relotamp.task.model import Task

CAMERAS = ("top", "3d")
#: margin (m) around the room in the top view
VIEW_MARGIN = 0.2
#: ambient light intensity of the flat top view (about the palette's colours on screen)
FLAT_AMBIENT = 3.14159


class MeshcatViewer(Viewer):
    """Room, objects and goals with names, robot, PT-graph, plan paths and the animation.

    Options (all keyword; `relotamp view` and `relotamp plan --html` pass them):

    * camera: "top" (orthographic, looking down, like the paper's figures; pan and zoom
      with the mouse) or "3d" (perspective, orbit with the mouse).
    * graph: include the PT-graph of the start state; graph_visible: whether it is shown
      at first (default: shown without a plan, hidden with one; toggle /relotamp/ptgraph
      in the controls); infeasible: add the infeasible candidates, grouped by reason.
    * labels: object and goal names as text in the scene.
    * speed (m/s), fps, pause (s between actions), autoplay, loop: the animation.
    * port: the live server's port (default: the first free one from 7000).
    * landscape: an object name or action index: the cost landscape L(P1) + L(P2) of
      that prerelocation of the plan (`relotamp.scene.cost_landscape`).
    """

    def __init__(
        self,
        camera: str = "top",
        graph: bool = True,
        graph_visible: bool | None = None,
        infeasible: bool = False,
        labels: bool = True,
        speed: float = 0.5,
        fps: float = 20.0,
        pause: float = 0.4,
        autoplay: bool = False,
        loop: bool = False,
        port: int | None = None,
        landscape: str | int | None = None,
    ):
        if camera not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
        for name, value in (("speed", speed), ("fps", fps)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not (isinstance(pause, int | float) and math.isfinite(pause) and pause >= 0):
            raise ValueError(f"pause must be a non-negative number of seconds, got {pause!r}")
        if port is not None and not (isinstance(port, int) and 0 < port < 65536):
            raise ValueError(f"port must be an integer in 1..65535, got {port!r}")
        self.camera = camera
        self.graph = bool(graph)
        self.graph_visible = graph_visible
        self.infeasible = bool(infeasible)
        self.labels = bool(labels)
        self.speed = float(speed)
        self.fps = float(fps)
        self.pause = float(pause)
        self.autoplay = bool(autoplay)
        self.loop = bool(loop)
        self.port = port
        self.landscape = landscape
        self._live = None  # the Meshcat that `show` serves
        self.last_manifest: dict[str, Any] | None = None

    #: `show` and `export_html` take `run=` (an executed run beside the plan)
    supports_run = True

    # ------------------------------------------------------------------ Viewer API
    def show(self, task: Task, plan: Plan | None = None, *, run: ExecutedRun | None = None) -> str:
        """Serve the scene on localhost and return its URL (valid while this object lives)."""
        if self._live is None:
            self._live = self._new_meshcat(self.port)
        self._build(self._live, task, plan, run)
        return self._live.web_url()

    def export_html(
        self, task: Task, plan: Plan | None, path: Path, overwrite: bool = False, *, run: ExecutedRun | None = None
    ) -> Path:
        """Write the self-contained page to `path` (refuses an existing file unless
        `overwrite`); returns the path.  With `run`, the executed run beside the plan:
        its car path, the car (and observed objects) animated on the timed plan's clock,
        and a summary box."""
        path = Path(path)
        if path.is_dir():
            raise InputError(f"{path} is a directory; give a file name such as out/plan.html")
        if path.exists() and not overwrite:
            raise InputError(f"{path} exists; pass --force to overwrite it")
        meshcat = self._live if self._live is not None else self._new_meshcat(None)
        manifest = self._build(meshcat, task, plan, run)
        page = with_manifest(meshcat.StaticHtml(), manifest, title=f"relotamp · {task.name or 'task'}")
        return write_text_atomic(path, page)

    # ------------------------------------------------------------------ internals
    @staticmethod
    def _new_meshcat(port: int | None):
        import logging

        from pydrake.geometry import Meshcat, MeshcatParams

        logging.getLogger("drake").setLevel(logging.WARNING)  # the URL is reported by the caller
        params = MeshcatParams()
        params.host = "localhost"
        params.port = port
        params.show_stats_plot = False
        try:
            return Meshcat(params)
        except RuntimeError as exc:
            raise InputError(f"cannot start Meshcat: {exc}") from None

    def _build(self, meshcat, task: Task, plan: Plan | None, run: ExecutedRun | None = None) -> dict[str, Any]:
        from relotamp.scene import build_scene, check_plan_for_task
        from relotamp.scene.legend import legend_entries
        from relotamp_meshcat_viewer.scene import ROOT, draw_scene

        if plan is not None:
            check_plan_for_task(task, plan)
        scene = build_scene(task, plan, graph=self.graph, infeasible=self.infeasible, landscape=self.landscape, run=run)
        graph_visible = self.graph_visible if self.graph_visible is not None else plan is None
        meshcat.DeleteRecording()
        info = draw_scene(meshcat, scene, labels=self.labels, graph_visible=graph_visible)
        bounds = self._set_camera(meshcat, scene.bounds)
        animation = self._animate(meshcat, task, plan, run, info) if plan is not None and plan.actions else None
        manifest = {
            "task": task.name,
            "root": ROOT,
            "legend": [e.as_dict() for e in legend_entries(scene)],
            "camera": {"mode": self.camera, **bounds},
            "objects": [
                {
                    "name": o.name,
                    "goal": o.goal_name,
                    "path": info["objects"][o.name],
                    "start": [float(v) for v in o.start],
                    "goal_pose": [float(v) for v in o.goal],
                    "start_xy": np.round(o.start_xy, 6).tolist(),
                    "goal_xy": np.round(o.goal_xy, 6).tolist(),
                }
                for o in scene.objects
            ],
            "robot": {"path": info["robot"], "start": [float(v) for v in scene.robot_start]},
            "paths": sorted({f"{ROOT}/plan/path/{t.kind}" for t in scene.paths}),
            "prerelocations": [
                {"object": m.object, "action": m.action, "pose": m.pose.tolist()} for m in scene.prerelocations
            ],
            "ptgraph": {
                "vertices": len(scene.graph_vertices),
                "edges": {
                    k: sum(e.kind == k for e in scene.graph_edges) for k in sorted({e.kind for e in scene.graph_edges})
                },
                "visible": bool(graph_visible),
            },
            "animation": animation,
            "run": None if run is None else run_manifest(run, info["run"], scene),
            "landscape": None
            if scene.landscape is None
            else {
                "object": scene.landscape.object,
                "action": scene.landscape.action,
                "heading": scene.landscape.heading,
                "o_pre": scene.landscape.o_pre.tolist(),
                "cost_at_o_pre": scene.landscape.cost_at_o_pre,
                "range": list(scene.landscape.finite_range),
                "seeds": [{"label": k, "pose": p.tolist()} for k, p in scene.landscape.seeds],
            },
        }
        self.last_manifest = manifest
        return manifest

    def _animate(
        self, meshcat, task: Task, plan: Plan, run: ExecutedRun | None, info: dict[str, Any]
    ) -> dict[str, Any]:
        """Set the animation (the plan's robot and objects; an executed run's car and
        observed objects beside them) and return its manifest entry."""
        from relotamp_meshcat_viewer.animation import add_animation, plan_timeline, run_timeline

        # beside a run, the plan plays on its timed clock, the one the car drove by
        timed = run is not None
        timeline = plan_timeline(task, plan, speed=self.speed, fps=self.fps, pause=self.pause, timed=timed)
        also = ()
        if run is not None:
            moving = info["run"]
            executed = run_timeline(run, tuple(n for n in moving["objects"] if n in run.objects), self.fps)
            also = ((executed, moving["robot"], moving["objects"]),)
        add_animation(
            meshcat,
            timeline,
            info["robot"],
            info["objects"],
            info["labels"],
            z=info["z"],
            autoplay=self.autoplay,
            loop=self.loop,
            also=also,
        )
        frames = max([timeline.n_frames, *(t.n_frames for t, _, _ in also)])
        return {
            "fps": timeline.fps,
            "frames": frames,
            "duration": (frames - 1) / timeline.fps,
            "clock": "timed plan" if timed else f"{self.speed:g} m/s with pauses",
        }

    def _set_camera(self, meshcat, room: tuple[float, float, float, float]) -> dict[str, float]:
        from pydrake.math import RigidTransform, RotationMatrix

        x0, y0, x1, y1 = room
        if self.camera == "top":
            m = VIEW_MARGIN
            bounds = {"xmin": x0 - m, "xmax": x1 + m, "ymin": y0 - m, "ymax": y1 + m}
            # looking down -z, image up = +y: the camera's +y axis is world -z
            X_WC = RigidTransform(RotationMatrix.MakeXRotation(-np.pi / 2), [0.0, 0.0, 10.0])
            meshcat.Set2dRenderMode(X_WC, **bounds)
            # flat, even light: from above the colours read as in the figures (and as the
            # palette); the 3-D view keeps Meshcat's shading for depth cues
            for light in ("SpotLight", "PointLightNegativeX", "PointLightPositiveX", "FillLight"):
                meshcat.SetProperty(f"/Lights/{light}", "visible", False)
            meshcat.SetProperty("/Lights/AmbientLight/<object>", "intensity", FLAT_AMBIENT)
            return bounds
        meshcat.ResetRenderMode()
        # Meshcat's lights without the spot light (its cone shows as a wedge on the floor)
        meshcat.SetProperty("/Lights/SpotLight", "visible", False)
        for light in ("PointLightNegativeX", "PointLightPositiveX", "FillLight"):
            meshcat.SetProperty(f"/Lights/{light}", "visible", True)
        meshcat.SetProperty("/Lights/AmbientLight/<object>", "intensity", 1.2)
        meshcat.SetProperty("/Grid", "visible", False)  # it would flicker through the floor
        meshcat.SetProperty("/Axes", "visible", False)
        cx, cy, h = 0.5 * (x0 + x1), 0.5 * (y0 + y1), y1 - y0
        meshcat.SetCameraPose(np.array([cx, y0 - 0.12 * h, 0.5 * h]), np.array([cx, cy - 0.02 * h, 0.0]))
        return {"xmin": x0, "xmax": x1, "ymin": y0, "ymax": y1}


def run_manifest(run: ExecutedRun, paths: dict[str, Any], scene: Any) -> dict[str, Any]:
    """The executed run in the page's manifest: its file, how it ended, its figures, its
    final poses and the scene paths that show it."""
    from relotamp_meshcat_viewer.scene import ROOT

    def finite(v: float) -> float | None:
        return float(v) if math.isfinite(v) else None

    return {
        "record": str(run.path),
        "outcome": run.outcome,
        "reason": run.reason,
        "message": run.message,
        "cross_track_max": finite(run.cross_track_max),
        "cross_track_median": finite(run.cross_track_median),
        "replans": run.replans,
        "duration": run.duration,
        "car_poses": len(run.car),
        "commands": run.n_commands,
        "summary": scene.executed.summary,
        "car_final": [float(v) for v in run.final_car],
        "objects_final": {n: [float(v) for v in p] for n, p in scene.executed.objects_final.items()},
        "path": f"{ROOT}/run/path",
        "robot": paths["robot"],
        "objects": paths["objects"],
    }


def with_manifest(page: str, manifest: dict[str, Any], title: str) -> str:
    """Meshcat's page with a <title>, the JSON manifest and the overlay (legend, metre
    scale, the room framed to the window) inserted before </body>."""
    from relotamp_meshcat_viewer.overlay import overlay_html

    page = page.replace("<title>Drake MeshCat</title>", f"<title>{html_lib.escape(title)}</title>", 1)
    blob = json.dumps(manifest, separators=(",", ":")).replace("</", "<\\/")
    script = f'<script type="application/json" id="relotamp-scene">{blob}</script>\n'
    script += overlay_html(manifest.get("legend", []), manifest.get("run"))
    at = page.rfind("</body>")
    return page[:at] + script + page[at:] if at >= 0 else page + script
