"""The Meshcat viewer plugin: scene content and animation in the exported page, the CLI,
the live server, and a real browser (headless Chromium) rendering the page.

The exported page holds Meshcat's scene as msgpack messages in base64 `data:` URLs; a small
msgpack decoder below reads them back, so the tests check what the browser will be given
(object meshes at their paths, the animation's keyframes), not only our JSON manifest.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import re
import shutil
import struct
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import EXAMPLES

TASK = EXAMPLES / "tasks" / "three_blocks.yaml"
WINDOW = (800, 1000)


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """`relotamp plan TASK -o plan.json --html plan.html`: the README's main command."""
    out = tmp_path_factory.mktemp("viewer")
    plan, html = out / "plan.json", out / "plan.html"
    result = run_cli("plan", TASK, "-o", plan, "--html", html)
    assert result.exit_code == 0, result.output
    assert "HTML view written" in result.output
    return plan, html


@pytest.fixture(scope="module")
def page(planned):
    text = planned[1].read_text(encoding="utf-8")
    return text, decode_page(text), manifest_of(text)


@pytest.fixture(scope="session")
def chromium():
    """Debian's Chromium; installed with apt-get when missing (CI runs as root)."""
    exe = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
    if exe is None:
        why = _install_chromium()
        exe = shutil.which("chromium")
        if exe is None:
            pytest.skip(f"headless Chromium is not installed and could not be installed with apt-get: {why}")
    return exe


def _install_chromium() -> str:
    if shutil.which("apt-get") is None:
        return "no apt-get on this machine"
    if hasattr(os, "geteuid") and os.geteuid() != 0:
        return "not root (run `apt-get install chromium` as root)"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    try:
        for cmd in (["apt-get", "update", "-q"], ["apt-get", "install", "-y", "-q", "chromium"]):
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=env)
            if done.returncode != 0:
                return f"`{' '.join(cmd)}` failed: {done.stderr.strip()[-300:]}"
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    return ""


# ---------------------------------------------------------------------------- msgpack
def _unpack(buf: bytes, i: int = 0):
    """Decode one msgpack value at buf[i]; returns (value, next index).  Ext types (typed
    arrays) come back as ("ext", code, bytes)."""
    b = buf[i]
    i += 1
    if b <= 0x7F:
        return b, i
    if 0x80 <= b <= 0x8F:
        return _map(buf, i, b & 0x0F)
    if 0x90 <= b <= 0x9F:
        return _array(buf, i, b & 0x0F)
    if 0xA0 <= b <= 0xBF:
        n = b & 0x1F
        return buf[i : i + n].decode(), i + n
    if b >= 0xE0:
        return b - 0x100, i
    if b == 0xC0:
        return None, i
    if b in (0xC2, 0xC3):
        return b == 0xC3, i
    sizes = {0xC4: 1, 0xC5: 2, 0xC6: 4}  # bin
    if b in sizes:
        n = int.from_bytes(buf[i : i + sizes[b]], "big")
        i += sizes[b]
        return bytes(buf[i : i + n]), i + n
    if b in (0xC7, 0xC8, 0xC9):  # ext 8/16/32
        k = {0xC7: 1, 0xC8: 2, 0xC9: 4}[b]
        n = int.from_bytes(buf[i : i + k], "big")
        code = buf[i + k]
        i += k + 1
        return ("ext", code, bytes(buf[i : i + n])), i + n
    if b == 0xCA:
        return struct.unpack(">f", buf[i : i + 4])[0], i + 4
    if b == 0xCB:
        return struct.unpack(">d", buf[i : i + 8])[0], i + 8
    ints = {0xCC: (1, False), 0xCD: (2, False), 0xCE: (4, False), 0xCF: (8, False)}
    ints.update({0xD0: (1, True), 0xD1: (2, True), 0xD2: (4, True), 0xD3: (8, True)})
    if b in ints:
        n, signed = ints[b]
        return int.from_bytes(buf[i : i + n], "big", signed=signed), i + n
    if b in (0xD4, 0xD5, 0xD6, 0xD7, 0xD8):  # fixext
        n = {0xD4: 1, 0xD5: 2, 0xD6: 4, 0xD7: 8, 0xD8: 16}[b]
        return ("ext", buf[i], bytes(buf[i + 1 : i + 1 + n])), i + 1 + n
    if b in (0xD9, 0xDA, 0xDB):  # str 8/16/32
        k = {0xD9: 1, 0xDA: 2, 0xDB: 4}[b]
        n = int.from_bytes(buf[i : i + k], "big")
        i += k
        return buf[i : i + n].decode(), i + n
    if b in (0xDC, 0xDD):
        k = 2 if b == 0xDC else 4
        return _array(buf, i + k, int.from_bytes(buf[i : i + k], "big"))
    if b in (0xDE, 0xDF):
        k = 2 if b == 0xDE else 4
        return _map(buf, i + k, int.from_bytes(buf[i : i + k], "big"))
    raise ValueError(f"msgpack byte {b:#x} at {i - 1} not understood")


def _array(buf, i, n):
    out = []
    for _ in range(n):
        v, i = _unpack(buf, i)
        out.append(v)
    return out, i


def _map(buf, i, n):
    out = {}
    for _ in range(n):
        k, i = _unpack(buf, i)
        v, i = _unpack(buf, i)
        out[k] = v
    return out, i


def decode_page(text: str) -> list[dict]:
    """Every Meshcat command embedded in an exported page, in order."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', text)
    return [_unpack(base64.b64decode(b))[0] for b in blobs]


def manifest_of(text: str) -> dict:
    m = re.search(r'<script type="application/json" id="relotamp-scene">(.*?)</script>', text, re.S)
    assert m, "the page has no relotamp manifest"
    return json.loads(m.group(1))


# ---------------------------------------------------------------------------- the page
def test_page_has_every_object_goal_robot_and_path(page, planned):
    text, commands, manifest = page
    from relotamp.plan.io import load_plan
    from relotamp.task.loader import load_task

    task, plan = load_task(TASK), load_plan(planned[0])
    assert "<title>relotamp · three-blocks</title>" in text
    objects = {c["path"] for c in commands if c.get("type") == "set_object"}
    for o in task.objects:
        assert f"/relotamp/objects/{o.name}" in objects
        assert f"/relotamp/goals/{o.name}" in objects
        assert f"/relotamp/labels/objects/{o.name}" in objects  # the name, as text mesh
    for side in ("south", "north", "west", "east"):
        assert f"/relotamp/room/walls/{side}" in objects
    assert {"/relotamp/robot/body", "/relotamp/robot/bumper"} <= objects
    kinds = {a.kind for a in plan.actions}
    assert {"push", "transit", "prerelocation"} <= kinds  # this task needs a prerelocation
    for i, a in enumerate(plan.actions):
        leaf = f"a{i:02d}" + (f"_{a.object}" if a.object else "")
        assert f"/relotamp/plan/path/{a.kind}/{leaf}" in objects
    pre = [i for i, a in enumerate(plan.actions) if a.kind == "prerelocation"]
    for i in pre:
        assert f"/relotamp/plan/prerelocation/{i:02d}_{plan.actions[i].object}/o_pre" in objects
    assert "/relotamp/ptgraph/direct" in objects and "/relotamp/ptgraph/through_blocking" in objects
    # the PT-graph is hidden at first when a plan is shown, and can be toggled on
    hidden = [
        c
        for c in commands
        if c.get("type") == "set_property" and c["path"] == "/relotamp/ptgraph" and c["property"] == "visible"
    ]
    assert hidden and hidden[-1]["value"] is False
    assert manifest["ptgraph"]["visible"] is False
    assert [o["name"] for o in manifest["objects"]] == [o.name for o in task.objects]


def test_page_animation_moves_robot_and_carries_objects(page, planned):
    _, commands, manifest = page
    from relotamp.geometry import RobotFootprint
    from relotamp.plan.io import load_plan
    from relotamp.task.loader import load_task

    task, plan = load_task(TASK), load_plan(planned[0])
    anims = [c for c in commands if c.get("type") == "set_animation"]
    assert len(anims) == 1
    tracks = {}
    for clip in anims[0]["animations"]:
        for track in clip["clip"]["tracks"]:
            tracks[(clip["path"], track["name"])] = track["keys"]
    n_frames = manifest["animation"]["frames"]
    robot = tracks[("/relotamp/robot", ".position")]
    assert len(robot) == n_frames  # a key every frame
    assert np.allclose(robot[0]["value"][:2], task.robot.start.as_tuple()[:2])
    assert manifest["animation"]["duration"] > plan.metrics.path_length / 0.5  # default 0.5 m/s plus pauses
    fp = RobotFootprint(task.robot.rear, task.robot.front, task.robot.width)
    quat = tracks[("/relotamp/robot", ".quaternion")]
    for o in task.objects:
        keys = tracks[(f"/relotamp/objects/{o.name}", ".position")]
        assert np.allclose(keys[0]["value"][:2], o.pose.as_tuple()[:2], atol=1e-9)
        goal = task.goal(task.resolved_assignment()[o.name]).pose
        assert np.allclose(keys[-1]["value"][:2], (goal.x, goal.y), atol=1e-6)  # ends at its goal
        assert 2 < len(keys) < n_frames  # keys only where it moves
        # while pushed, the object sits at the bumper: its key equals the carried pose
        pushes = [a for a in plan.actions if a.object == o.name and a.kind != "transit"]
        poly = o.shape.polygon()
        checked = 0
        for key in keys[1:-1]:
            f = int(key["time"])  # Meshcat keys are frame numbers (the clip has the fps)
            rx, ry = robot[f]["value"][:2]
            qw, qz = quat[f]["value"][3], quat[f]["value"][2]
            th = 2 * np.arctan2(qz, qw)
            for a in pushes:
                X_WO = fp.carried_object_pose(np.array([rx, ry, th]), poly, a.face)
                if np.hypot(*(X_WO[:2] - np.array(key["value"][:2]))) < 1e-6:
                    checked += 1
                    break
        assert checked >= 0.8 * (len(keys) - 2), f"{o.name}: keys away from the bumper"


def test_plan_html_needs_a_known_viewer(tmp_path):
    result = run_cli("plan", TASK, "--html", tmp_path / "x.html", "--viewer", "no-such-viewer")
    assert result.exit_code == 2
    assert "no viewer named 'no-such-viewer'" in result.output
    assert not (tmp_path / "x.html").exists()


def test_view_html_refuses_to_overwrite_and_checks_inputs(tmp_path, planned):
    target = tmp_path / "view.html"
    target.write_text("keep me")
    result = run_cli("view", TASK, planned[0], "--html", target)
    assert result.exit_code == 2 and "exists; pass --force" in result.output
    assert target.read_text() == "keep me"
    result = run_cli("view", TASK, tmp_path / "missing.json", "--html", tmp_path / "v.html")
    assert result.exit_code == 2 and "no such file" in result.output
    result = run_cli("view", TASK, "--camera", "side", "--html", tmp_path / "v.html")
    assert result.exit_code == 2 and "--camera" in result.output
    other = tmp_path / "other.yaml"
    other.write_text(TASK.read_text().replace("[1.2, 2.0, 0]", "[1.3, 2.0, 0]"))
    result = run_cli("view", other, planned[0], "--html", tmp_path / "v.html")
    assert result.exit_code == 2 and "another task" in result.output


def test_view_task_only_html_with_force(tmp_path):
    target = tmp_path / "task.html"
    target.write_text("old")
    result = run_cli("view", TASK, "--html", target, "--force", "--infeasible")
    assert result.exit_code == 0, result.output
    text = target.read_text(encoding="utf-8")
    manifest = manifest_of(text)
    assert manifest["animation"] is None and manifest["ptgraph"]["visible"] is True
    paths = {c["path"] for c in decode_page(text) if c.get("type") == "set_object"}
    assert any(p.startswith("/relotamp/ptgraph/infeasible/") for p in paths)  # grouped by reason


def test_view_screenshot_options_are_checked(tmp_path):
    result = run_cli("view", TASK, "--screenshot", tmp_path / "s.png", "--window", "wide")
    assert result.exit_code == 2 and "--window must be WIDTHxHEIGHT" in result.output


def test_show_serves_live_on_localhost():
    from relotamp_meshcat_viewer.viewer import MeshcatViewer

    from relotamp.task.loader import load_task

    viewer = MeshcatViewer(graph=False)
    url = viewer.show(load_task(TASK))
    assert url.startswith("http://localhost:")
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200
        assert b"meshcat" in response.read().lower()


# ---------------------------------------------------------------------------- browser
def screenshot(chromium: str, html: Path, png: Path, window: tuple[int, int] = WINDOW) -> np.ndarray:
    """Render the page in headless Chromium (relotamp's own `view --screenshot` helper)."""
    from PIL import Image

    from relotamp.cli.view_commands import render_screenshot

    render_screenshot(chromium, html, png, window, timeout=45)
    return np.asarray(Image.open(png).convert("RGB"))


def hsv(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (degrees), saturation and value of an RGB uint8 image."""
    rgb = img.astype(float) / 255.0
    mx, mn = rgb.max(axis=-1), rgb.min(axis=-1)
    d = np.where(mx > mn, mx - mn, 1.0)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    h = np.where(mx == r, (g - b) / d % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)) * 60.0
    h = np.where(mx > mn, h, 0.0)
    s = np.where(mx > 0, (mx - mn) / np.where(mx > 0, mx, 1.0), 0.0)
    return h, s, mx


def colour_masks(img: np.ndarray) -> dict[str, np.ndarray]:
    """Pixels of the object (yellow), goal (teal) and robot (grey-blue) colours, by hue,
    saturation and value (robust to Meshcat's lighting, which mostly shifts brightness)."""
    h, s, v = hsv(img)
    return {
        "object": (h > 42) & (h < 60) & (s > 0.45) & (v > 0.6),
        "goal": (h > 170) & (h < 190) & (s > 0.5) & (v > 0.35),
        "robot": (h > 200) & (h < 260) & (s > 0.05) & (s < 0.3) & (v > 0.5) & (v < 0.8),
    }


def polygon_mask(shape, xy_px: np.ndarray, shrink: float = 0.25) -> np.ndarray:
    """Pixels inside a convex polygon (pixel coordinates), shrunk towards its centroid."""
    c = xy_px.mean(axis=0)
    P = c + (1 - shrink) * (xy_px - c)
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]]
    inside = np.ones(shape, dtype=bool)
    n = len(P)
    area = np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])
    sign = 1.0 if area > 0 else -1.0
    for k in range(n):
        a, b = P[k], P[(k + 1) % n]
        cross = (b[0] - a[0]) * (rows - a[1]) - (b[1] - a[1]) * (cols - a[0])
        inside &= sign * cross >= 0
    return inside


def to_pixels(cam: dict, W: int, H: int):
    """World (x, y) -> pixel (col, row) of the top view: the camera bounds scaled to fit the
    W x H window and centred in it (the page's framing, overlay.py)."""
    s = min(W / (cam["xmax"] - cam["xmin"]), H / (cam["ymax"] - cam["ymin"]))
    c0 = 0.5 * (W - s * (cam["xmax"] - cam["xmin"]))
    r0 = 0.5 * (H - s * (cam["ymax"] - cam["ymin"]))

    def to_px(xy):
        xy = np.asarray(xy, float)
        return np.column_stack([c0 + (xy[:, 0] - cam["xmin"]) * s, r0 + (cam["ymax"] - xy[:, 1]) * s])

    return to_px


def test_browser_renders_objects_goals_and_robot_where_they_are(chromium, planned, tmp_path):
    """Headless Chromium renders the exported page.  The top view is orthographic and the
    page frames the manifest's camera bounds in the middle of the window (`to_pixels`).
    Asserted: inside every object's start square (shrunk by 25 %) >= 80 % of the pixels are
    the object yellow; inside every goal square >= 80 % are goal teal; inside the robot
    footprint >= 60 % are the robot's grey-blue; and the yellow pixels total at least 70 %
    of the three squares' area (so the objects are not merely hit by chance)."""
    html = planned[1]
    manifest = manifest_of(html.read_text(encoding="utf-8"))
    img = screenshot(chromium, html, tmp_path / "shot.png")
    H, W = img.shape[:2]
    assert (W, H) == WINDOW
    to_px = to_pixels(manifest["camera"], W, H)

    masks = colour_masks(img)
    total_area = 0
    for o in manifest["objects"]:
        for key, colour in (("start_xy", "object"), ("goal_xy", "goal")):
            region = polygon_mask((H, W), to_px(o[key]))
            assert region.sum() > 50, f"{o['name']} {key}: region too small ({region.sum()} px)"
            share = masks[colour][region].mean()
            assert share >= 0.8, f"{o['name']} {key}: only {share:.0%} of its pixels are {colour} colour"
        total_area += polygon_mask((H, W), to_px(o["start_xy"]), shrink=0.0).sum()
    assert masks["object"].sum() >= 0.7 * total_area

    from relotamp.geometry import RobotFootprint
    from relotamp.task.loader import load_task

    task = load_task(TASK)
    fp = RobotFootprint(task.robot.rear, task.robot.front, task.robot.width)
    robot_px = to_px(fp.polygon.at(np.array(manifest["robot"]["start"])))
    region = polygon_mask((H, W), robot_px, shrink=0.3)
    assert masks["robot"][region].mean() >= 0.6


def test_view_landscape_of_a_prerelocation(tmp_path, planned):
    from relotamp.plan.io import load_plan

    plan = load_plan(planned[0])
    i = next(i for i, a in enumerate(plan.actions) if a.kind == "prerelocation")
    obj = plan.actions[i].object
    target = tmp_path / "land.html"
    result = run_cli("view", TASK, planned[0], "--landscape", obj, "--no-graph", "--html", target)
    assert result.exit_code == 0, result.output
    text = target.read_text(encoding="utf-8")
    paths = {c["path"] for c in decode_page(text) if c.get("type") == "set_object"}
    assert {f"/relotamp/landscape/a{i:02d}_{obj}/heatmap", f"/relotamp/landscape/a{i:02d}_{obj}/optimum"} <= paths
    land = manifest_of(text)["landscape"]
    assert land["object"] == obj and land["action"] == i
    assert land["o_pre"] == list(plan.actions[i].object_after.as_tuple())
    result = run_cli("view", TASK, planned[0], "--landscape", "nobody", "--html", tmp_path / "x.html")
    assert result.exit_code == 2 and "no prerelocation of 'nobody'" in result.output


class DevTools:
    """A minimal Chrome DevTools Protocol client over `--remote-debugging-pipe` (fd 3
    carries commands to the browser, fd 4 its replies, NUL-terminated JSON), so a test can
    wait real seconds on a page and then capture it (Chromium's --virtual-time-budget
    sometimes hangs on pages that animate)."""

    def __init__(self, chromium: str, profile: Path, size: tuple[int, int]):
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def wire():  # in the child: the pipe ends become fds 3 and 4
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        from relotamp.cli.view_commands import CHROMIUM_FLAGS

        self.proc = subprocess.Popen(
            [
                chromium,
                *CHROMIUM_FLAGS,
                "--remote-debugging-pipe",
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=wire,
            pass_fds=(3, 4),
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buf = b""
        self._id = 0
        self.session = None

    def call(self, method: str, timeout: float = 20.0, **params):
        import select
        import time

        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if self.session and not method.startswith(("Target.", "Browser.")):
            msg["sessionId"] = self.session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        end = time.monotonic() + timeout
        while True:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                reply = json.loads(raw)
                if reply.get("id") == self._id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply.get("result", {})
            left = end - time.monotonic()
            if left <= 0 or not select.select([self._from_browser], [], [], left)[0]:
                raise TimeoutError(f"no reply to {method} in {timeout} s")
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self._buf += chunk

    def open(self, url: str) -> None:
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]
        self.call("Page.enable")
        self.call("Page.navigate", url=url)

    def screenshot(self) -> bytes:
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])

    def close(self) -> None:
        with contextlib.suppress(OSError, RuntimeError, TimeoutError):
            self.call("Browser.close", timeout=5)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)


def test_browser_plays_the_animation(chromium, planned, tmp_path):
    """The page's animation runs in the browser: with --autoplay at 2 m/s the first push
    ends 3.1 s into the animation; then the pushed object's goal square, teal at first, is
    (>= 80 %) object yellow, and its start square has < 20 % yellow left.  Screenshots are
    taken from 5 s on, until that holds or 60 s have passed: a loaded machine loads the page
    and renders (in software) late."""
    import io
    import time

    from PIL import Image

    from relotamp.plan.io import load_plan

    html = tmp_path / "auto.html"
    result = run_cli("view", TASK, planned[0], "--autoplay", "--speed", "2.0", "--no-graph", "--html", html)
    assert result.exit_code == 0, result.output
    manifest = manifest_of(html.read_text(encoding="utf-8"))
    plan = load_plan(planned[0])
    first = next(a.object for a in plan.actions if a.kind == "push")
    o = next(o for o in manifest["objects"] if o["name"] == first)

    def squares(img: np.ndarray) -> tuple[float, float]:
        """(share of object yellow on the goal square, on the start square)"""
        H, W = img.shape[:2]
        to_px = to_pixels(manifest["camera"], W, H)
        yellow = colour_masks(img)["object"]
        return (
            yellow[polygon_mask((H, W), to_px(o["goal_xy"]))].mean(),
            yellow[polygon_mask((H, W), to_px(o["start_xy"]))].mean(),
        )

    browser = DevTools(chromium, tmp_path / "profile", WINDOW)
    try:
        browser.open(html.as_uri())
        time.sleep(5.0)
        deadline = time.monotonic() + 55.0
        while True:
            at_goal, at_start = squares(np.asarray(Image.open(io.BytesIO(browser.screenshot())).convert("RGB")))
            if (at_goal >= 0.8 and at_start < 0.2) or time.monotonic() > deadline:
                break
            time.sleep(0.5)
    finally:
        browser.close()
    assert at_goal >= 0.8, f"{first} is not at its goal"
    assert at_start < 0.2, f"{first} did not leave its start"


def test_page_has_a_legend_and_a_metre_scale_and_frames_the_room(chromium, planned, tmp_path):
    """In a wide window the room sits in the middle (the wall's dark columns are as far from
    the left edge as from the right), the legend lists what the scene shows, and the scale
    bar is as long as its label says at the room's pixels per metre."""
    import re

    from relotamp.scene.legend import legend_entries

    text = planned[1].read_text(encoding="utf-8")
    manifest = manifest_of(text)
    labels = [e["label"] for e in manifest["legend"]]
    assert labels[:3] == ["object (start)", "goal", "robot (start)"] and "transit" in labels
    legend = re.search(r'<div id="relotamp-legend">(.*?)</div></div>', text, re.S)
    assert legend is not None and all(label in legend.group(0) for label in labels)
    assert len(labels) == len(legend_entries_of(planned)) and legend_entries is not None

    W, H = 1400, 700
    img = screenshot(chromium, planned[1], tmp_path / "wide.png", (W, H))
    cam = manifest["camera"]
    s = min(W / (cam["xmax"] - cam["xmin"]), H / (cam["ymax"] - cam["ymin"]))
    wall = (img.astype(int).sum(axis=-1) < 3 * 90)[H // 2]  # the dark wall on the middle row
    cols = np.flatnonzero(wall)
    left, right = cols.min(), W - 1 - cols.max()
    assert left > 300 and abs(left - right) <= 6, (left, right)
    # the scale bar: the longest dark horizontal run in the bottom-left box
    box = img[H - 60 : H, 0:400].astype(int).sum(axis=-1) < 3 * 60
    run = max(_longest_run(row) for row in box)
    metres = next(m for m in (0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10, 20, 50) if m * s >= 80)
    assert abs(run - metres * s) <= 4, (run, metres * s)


def legend_entries_of(planned):
    from relotamp.plan.io import load_plan
    from relotamp.scene import build_scene
    from relotamp.scene.legend import legend_entries
    from relotamp.task.loader import load_task

    return legend_entries(build_scene(load_task(TASK), load_plan(planned[0]), graph=True))


def _longest_run(row: np.ndarray) -> int:
    best = cur = 0
    for v in row:
        cur = cur + 1 if v else 0
        best = max(best, cur)
    return best
