"""`view` and `draw`: the task and plan in a viewer plugin (Meshcat), or as a 2-D figure."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import typer

from relotamp.cli.common import Outputs, err, out, reports_errors
from relotamp.errors import InputError

CAMERAS = ("top", "3d")


def _load(task_file: str, plan_file: Path | None):
    from relotamp.plan.io import load_plan
    from relotamp.scene import check_plan_for_task
    from relotamp.task.loader import load_task

    task = load_task(task_file)
    plan = load_plan(plan_file) if plan_file is not None else None
    if plan is not None:
        try:
            check_plan_for_task(task, plan)
        except InputError as exc:
            raise InputError(f"{plan_file}: {exc}") from None
    return task, plan


def create_viewer(name: str, **options):
    """The viewer plugin `name`, with options; InputError (exit 2) for an unknown name."""
    from relotamp.errors import UnknownComponentError
    from relotamp.plugin_manager import default_registry

    try:
        entry = default_registry().get("viewer", name)
    except UnknownComponentError as exc:
        raise InputError(f"--viewer: {exc}") from None
    try:
        return entry.create(**options)
    except TypeError as exc:  # a third-party viewer without these options: its defaults
        import warnings

        warnings.warn(
            f"viewer '{name}' does not take the options {sorted(options)} ({exc}); using its defaults", stacklevel=2
        )
        return entry.create()
    except ValueError as exc:
        raise InputError(f"viewer '{name}': {exc}") from None


def _window_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--window must be WIDTHxHEIGHT, e.g. 800x1000, got {text!r}") from None
    if not (100 <= w <= 4000 and 100 <= h <= 4000):
        raise InputError(f"--window sides must be 100..4000 pixels, got {text!r}")
    return w, h


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    raise InputError("--screenshot needs Chromium on the PATH (Debian: apt-get install chromium)")


#: flags for a quiet, offline, headless Chromium (no sandbox: it runs as root in CI)
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def render_screenshot(browser: str, page: Path, png: Path, size: tuple[int, int], timeout: float = 60.0) -> Path:
    """Open `page` in headless Chromium and save what it renders to `png`."""
    png = png.resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    png.unlink(missing_ok=True)  # so that a stale file is never taken for the result
    for attempt in range(2):  # a first start of Chromium can be slow
        with tempfile.TemporaryDirectory() as profile:
            cmd = [
                browser,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--screenshot={png}",
                Path(page).resolve().as_uri(),
            ]
            try:
                subprocess.run(cmd, capture_output=True, timeout=timeout, check=False)
            except subprocess.TimeoutExpired:
                continue
        if png.exists():
            return png
        if attempt:
            break
    raise InputError(f"Chromium did not write {png}")


@reports_errors
def view(
    task_file: str = typer.Argument(..., metavar="TASK", help="task file, or FILE.txt#N"),
    plan_file: Path | None = typer.Argument(None, metavar="[PLAN]", help="plan file (JSON) to show and animate"),
    html: Path | None = typer.Option(None, "--html", help="write the self-contained HTML page to this file"),
    serve: bool | None = typer.Option(
        None, "--serve/--no-serve", help="serve live on localhost (default: yes, unless --html is given)"
    ),
    viewer: str = typer.Option("meshcat", "--viewer", help="viewer plugin"),
    camera: str = typer.Option("top", "--camera", help="top (orthographic, from above) or 3d (perspective)"),
    graph: bool = typer.Option(True, "--graph/--no-graph", help="include the PT-graph of the start state"),
    infeasible: bool = typer.Option(False, "--infeasible", help="add the PT-graph's infeasible candidates (by reason)"),
    speed: float = typer.Option(0.5, "--speed", help="animation speed of the robot (m/s)"),
    autoplay: bool = typer.Option(False, "--autoplay", help="start the animation when the page opens"),
    port: int | None = typer.Option(None, "--port", help="port of the live server (default: first free from 7000)"),
    landscape: str | None = typer.Option(
        None, "--landscape", help="cost landscape of a prerelocation: object name or action index (needs PLAN)"
    ),
    screenshot: Path | None = typer.Option(
        None, "--screenshot", help="render the page in headless Chromium and save a PNG (needs `chromium`)"
    ),
    window: str = typer.Option("800x1000", "--window", help="screenshot size WIDTHxHEIGHT in pixels"),
    run_file: Path | None = typer.Option(
        None, "--run", metavar="RUN.jsonl", help="an executed run (`execute --record`) to show beside the plan"
    ),
    force: bool = typer.Option(False, "--force", help="overwrite existing --html/--screenshot files"),
) -> None:
    """Show a task (and a plan with its animation) in Meshcat.

    Serves live on localhost, prints the URL and waits until Ctrl-C; `--html FILE` writes
    one self-contained page that opens offline (add `--serve` to serve as well).  `--run`
    adds an executed run: the car's path, the car animated beside the plan, a summary.
    """
    if camera not in CAMERAS:
        raise InputError(f"--camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
    outputs = Outputs(force)
    outputs.add(html, "--html")
    outputs.add(screenshot, "--screenshot")
    size = _window_size(window) if screenshot is not None else None
    browser = _chromium() if screenshot is not None else None
    if serve is None:
        serve = html is None and screenshot is None
    if run_file is not None and plan_file is None:
        raise InputError("--run needs the PLAN the run executed")
    task, plan = _load(task_file, plan_file)
    run = None
    if run_file is not None:
        from relotamp.run_record import load_checked_run

        run = load_checked_run(run_file, task, plan)
    v = create_viewer(
        viewer,
        camera=camera,
        graph=graph,
        infeasible=infeasible,
        speed=speed,
        autoplay=autoplay,
        port=port,
        **({"landscape": landscape} if landscape is not None else {}),
    )
    with_run = {}
    if run is not None:
        if not getattr(v, "supports_run", False):
            raise InputError(f"--run: viewer '{viewer}' cannot show an executed run")
        with_run = {"run": run}
    with outputs:  # both files or neither
        page = None
        if html is not None:
            with outputs.writing(html) as page:
                v.export_html(task, plan, page, overwrite=True, **with_run)
        if screenshot is not None:
            with tempfile.TemporaryDirectory() as tmp, outputs.writing(screenshot) as png:
                page = page if page is not None else v.export_html(task, plan, Path(tmp) / "view.html", **with_run)
                render_screenshot(browser, page, png, size)
        outputs.commit()
    if run is not None:
        err.print(f"executed run {run_file}: {run.summary()}", markup=False, highlight=False)
    if html is not None:
        out.print(f"HTML view written to {html}", markup=False, highlight=False)
    if screenshot is not None:
        out.print(f"screenshot written to {screenshot}", markup=False, highlight=False)
    if not serve:
        return
    url = v.show(task, plan, **with_run)
    out.print(url, markup=False, highlight=False, soft_wrap=True)
    err.print("serving on localhost; open the URL in a browser; Ctrl-C stops", highlight=False)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        err.print("stopped", highlight=False)


@reports_errors
def draw(
    task_file: str = typer.Argument(..., metavar="TASK", help="task file, or FILE.txt#N"),
    plan_file: Path | None = typer.Argument(None, metavar="[PLAN]", help="plan file (JSON) whose paths to draw"),
    output: Path = typer.Option(..., "-o", "--output", help="figure file (.png, .pdf, .svg)"),
    graph: bool = typer.Option(False, "--graph", help="draw the PT-graph of the start state"),
    infeasible: bool = typer.Option(False, "--infeasible", help="with --graph: also the infeasible candidates"),
    landscape: str | None = typer.Option(
        None, "--landscape", help="cost landscape of a prerelocation: object name or action index (needs PLAN)"
    ),
    labels: bool = typer.Option(True, "--labels/--no-labels", help="object and goal names"),
    legend: bool = typer.Option(True, "--legend/--no-legend", help="a legend below the room"),
    axes: bool = typer.Option(True, "--axes/--no-axes", help="x and y axes in metres"),
    grid: bool = typer.Option(False, "--grid", help="a metre grid over the room (with --axes)"),
    title: str | None = typer.Option(None, "--title", help="title (default: the task name; '' for none)"),
    dpi: int = typer.Option(150, "--dpi", help="resolution of raster formats"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing output file"),
) -> None:
    """Draw a 2-D figure (matplotlib) of a task and plan: room, objects at start and goal,
    robot, paths coloured by kind, prerelocation poses; optionally the PT-graph."""
    from relotamp.figures import draw as draw_figure

    outputs = Outputs(force)
    outputs.add(output, "-o")
    if not 10 <= dpi <= 1200:
        raise InputError(f"--dpi must be between 10 and 1200, got {dpi}")
    if infeasible and not graph:
        raise InputError("--infeasible needs --graph")
    if grid and not axes:
        raise InputError("--grid needs the axes (drop --no-axes)")
    if landscape is not None and plan_file is None:
        raise InputError("--landscape needs a PLAN with a prerelocation")
    task, plan = _load(task_file, plan_file)
    with outputs, outputs.writing(output) as tmp:
        draw_figure(
            task,
            plan,
            tmp,
            overwrite=True,
            graph=graph,
            infeasible=infeasible,
            landscape=landscape,
            labels=labels,
            legend=legend,
            title=title,
            dpi=dpi,
            axes=axes,
            grid=grid,
        )
        outputs.commit()
    out.print(f"figure written to {output}", markup=False, highlight=False)
