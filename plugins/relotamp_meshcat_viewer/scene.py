"""Drawing a `relotamp.scene.Scene` into a pydrake Meshcat.

Scene tree (every folder can be toggled in Meshcat's "Open Controls" ▸ Scene panel):

    /relotamp/room/floor, /relotamp/room/walls/{south,north,west,east}
    /relotamp/goals/<object>               goal tiles (teal), flat on the floor
    /relotamp/objects/<object>             object prisms (yellow), animated
    /relotamp/robot/{body,bumper}          the footprint with its bumper, animated
    /relotamp/labels/objects/<object>      object names (follow their objects)
    /relotamp/labels/goals/<object>        goal names
    /relotamp/assignment                   dotted start-goal links, as in the paper
    /relotamp/plan/path/<kind>/a<i>_<obj>  robot path of action i, coloured by kind
    /relotamp/plan/prerelocation/<i>_<obj> o_pre outline and the robot poses of P1/P2
    /relotamp/ptgraph/vertices             pushing poses (small arrows)
    /relotamp/ptgraph/<kind>               PT-graph edges by kind
    /relotamp/ptgraph/infeasible/<reason>  infeasible candidates by reason (on request)
    /relotamp/landscape/a<i>_<obj>         cost landscape of a prerelocation (on request):
                                           heatmap, optimum (o_pre), seeds
    /relotamp/run/path                     an executed run's car path (`--run`, magenta)
    /relotamp/run/robot                    the executed car's outline, at its final pose
                                           (animated by `relotamp view`)
    /relotamp/run/objects/<object>         observed objects' outlines, final poses

Everything is built from triangle meshes and line segments (no mesh files), so the
self-contained HTML needs nothing else.  Heights: floor at z = 0, goal tiles 4 mm, paths
at 6 mm, robot 8 cm, objects 10 cm, labels 12 cm.
"""

from __future__ import annotations

import re

import numpy as np

from relotamp.scene import GRAPH_COLOURS, PALETTE, PATH_COLOURS, SEED_COLOUR, Scene, hex_to_rgb, landscape_colours

ROOT = "/relotamp"
Z_LANDSCAPE = 0.001
Z_GOAL = 0.004
Z_PATH = 0.006
Z_GRAPH = 0.008
ROBOT_HEIGHT = 0.08
OBJECT_HEIGHT = 0.10
Z_LABEL = 0.12
LABEL_HEIGHT = 0.07
WALL = 0.05
PATH_WIDTH = 0.02


def safe(name: str) -> str:
    """A Meshcat path element from a name ('/' separates paths; keep names readable)."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", name) or "_"


def rgba(colour: str, alpha: float = 1.0):
    from pydrake.geometry import Rgba

    r, g, b = hex_to_rgb(colour)
    return Rgba(r, g, b, alpha)


# ------------------------------------------------------------------------------ meshes
def prism(xy: np.ndarray, z0: float, z1: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (3, 2K) and faces (3, M) of a convex polygon (K, 2) extruded z0..z1."""
    xy = np.asarray(xy, float)
    K = len(xy)
    bottom = np.column_stack([xy, np.full(K, z0)])
    top = np.column_stack([xy, np.full(K, z1)])
    V = np.vstack([bottom, top])
    faces = []
    for k in range(1, K - 1):  # fans of the convex caps
        faces.append((0, k + 1, k))
        faces.append((K, K + k, K + k + 1))
    for k in range(K):
        n = (k + 1) % K
        faces.append((k, n, K + n))
        faces.append((k, K + n, K + k))
    return V.T.copy(), np.array(faces, dtype=np.int32).T.copy()


def ribbon(xy: np.ndarray, width: float, z: float) -> tuple[np.ndarray, np.ndarray] | None:
    """A flat strip of `width` along a polyline (N, 2): (vertices (3, 2N), faces (3, M))."""
    xy = np.asarray(xy, float)
    keep = np.concatenate([[True], np.hypot(*np.diff(xy, axis=0).T) > 1e-9])
    xy = xy[keep]
    if len(xy) < 2:
        return None
    d = np.gradient(xy, axis=0)
    d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    n = np.column_stack([-d[:, 1], d[:, 0]]) * (0.5 * width)
    left, right = xy + n, xy - n
    N = len(xy)
    V = np.column_stack([np.vstack([left, right]), np.full(2 * N, z)])
    i = np.arange(N - 1)
    # counter-clockwise seen from above, so the strip's normal points up (+z)
    faces = np.concatenate([np.stack([i, N + i, i + 1], 1), np.stack([i + 1, N + i, N + i + 1], 1)])
    return V.T.copy(), faces.astype(np.int32).T.copy()


def outline_segments(xy: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points (3, K) of a closed polygon's edges."""
    xy = np.asarray(xy, float)
    a = np.column_stack([xy, np.full(len(xy), z)])
    return a.T.copy(), np.roll(a, -1, axis=0).T.copy()


def polyline_segments(lines: list[np.ndarray], z: float) -> tuple[np.ndarray, np.ndarray] | None:
    starts, ends = [], []
    for xy in lines:
        if len(xy) >= 2:
            starts.append(xy[:-1])
            ends.append(xy[1:])
    if not starts:
        return None
    s, e = np.vstack(starts), np.vstack(ends)
    zcol = np.full((len(s), 1), z)
    return np.hstack([s, zcol]).T.copy(), np.hstack([e, zcol]).T.copy()


def arrow_segments(poses: np.ndarray, length: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Small arrows (a shaft and two barbs) at poses (N, 3), as line segments."""
    poses = np.asarray(poses, float).reshape(-1, 3)
    p = poses[:, :2]
    u = np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    tip = p + length * u
    barb = 0.35 * length
    segs = [(p, tip)]
    for a in (2.6, -2.6):
        c, s = np.cos(a), np.sin(a)
        v = np.column_stack([c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]])
        segs.append((tip, tip + barb * v))
    S = np.vstack([a for a, _ in segs])
    E = np.vstack([b for _, b in segs])
    zcol = np.full((len(S), 1), z)
    return np.hstack([S, zcol]).T.copy(), np.hstack([E, zcol]).T.copy()


# ------------------------------------------------------------------------------ drawing
def set_text(meshcat, path: str, text: str, colour: str, height: float = LABEL_HEIGHT) -> bool:
    from relotamp_meshcat_viewer.text import text_triangles

    V2, F = text_triangles(text, height)
    if len(F) == 0:
        return False
    V = np.column_stack([V2, np.zeros(len(V2))]).T.copy()
    meshcat.SetTriangleMesh(path, V, F.T.copy(), rgba(colour))
    return True


def draw_scene(meshcat, scene: Scene, *, labels: bool = True, graph_visible: bool = True) -> dict[str, object]:
    """Draw `scene` under /relotamp; returns the paths the animation moves:
    {"robot": path, "objects": {name: path}, "labels": {name: (path, offset)}, "z": {...}}."""
    meshcat.Delete(ROOT)
    _draw_room(meshcat, scene.bounds)
    _draw_fixed(meshcat, scene, labels)
    moving = _draw_objects(meshcat, scene, labels)
    _draw_robot(meshcat, scene)
    _draw_paths(meshcat, scene)
    _draw_prerelocations(meshcat, scene, labels)
    if scene.graph_vertices or scene.graph_edges:
        _draw_graph(meshcat, scene, graph_visible)
    if scene.landscape is not None:
        draw_landscape(meshcat, scene.landscape)
    run = _draw_executed(meshcat, scene) if scene.executed is not None else {}
    return {"robot": f"{ROOT}/robot", **moving, "run": run}


def _pose(x: float, y: float, theta: float = 0.0, z: float = 0.0):
    from pydrake.math import RigidTransform, RotationMatrix

    return RigidTransform(RotationMatrix.MakeZRotation(theta), [x, y, z])


def _draw_room(meshcat, bounds) -> None:
    x0, y0, x1, y1 = bounds
    V, F = prism([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], -0.002, 0.0)
    meshcat.SetTriangleMesh(f"{ROOT}/room/floor", V, F, rgba(PALETTE["floor"]))
    walls = {
        "south": [[x0 - WALL, y0 - WALL], [x1 + WALL, y0 - WALL], [x1 + WALL, y0], [x0 - WALL, y0]],
        "north": [[x0 - WALL, y1], [x1 + WALL, y1], [x1 + WALL, y1 + WALL], [x0 - WALL, y1 + WALL]],
        "west": [[x0 - WALL, y0], [x0, y0], [x0, y1], [x0 - WALL, y1]],
        "east": [[x1, y0], [x1 + WALL, y0], [x1 + WALL, y1], [x1, y1]],
    }
    for side, xy in walls.items():
        V, F = prism(xy, 0.0, 0.15)
        meshcat.SetTriangleMesh(f"{ROOT}/room/walls/{side}", V, F, rgba(PALETTE["wall"]))


#: heights of the fixed geometry: walls of a non-rectangular room and occupied map areas
#: as the room's walls; fixed obstacles taller than any object, in their own colour
FIXED_HEIGHT = {"wall": 0.15, "map": 0.15, "obstacle": 0.25}
FIXED_COLOUR = {"wall": "wall", "map": "map_occupied", "obstacle": "fixed_obstacle"}


def _draw_fixed(meshcat, scene: Scene, labels: bool) -> None:
    """The room's fixed pieces under /relotamp/room/fixed/KIND/NAME, drawn apart from the
    movable objects (brown and taller); never animated."""
    for i, f in enumerate(scene.fixed):
        V, F = prism(f.xy, 0.0, FIXED_HEIGHT[f.kind])
        path = f"{ROOT}/room/fixed/{f.kind}/{i:04d}_{safe(f.name)}"
        meshcat.SetTriangleMesh(path, V, F, rgba(PALETTE[FIXED_COLOUR[f.kind]]))
        if labels and f.kind == "obstacle":
            centre = f.xy.mean(axis=0)
            text = f"{ROOT}/labels/fixed/{i:04d}_{safe(f.name)}"
            if set_text(meshcat, text, f.name, PALETTE["fixed_edge"]):
                meshcat.SetTransform(text, _pose(centre[0], centre[1], z=FIXED_HEIGHT["obstacle"] + 0.02))


def _draw_objects(meshcat, scene: Scene, labels: bool) -> dict[str, object]:
    """Goal tiles, the objects (animated), their labels and the start-goal links; the
    moving paths: {"objects": ..., "labels": ..., "z": ...}."""
    object_paths: dict[str, str] = {}
    label_paths: dict[str, tuple[str, np.ndarray]] = {}
    z: dict[str, float] = {}
    links = []
    for o in scene.objects:
        name = safe(o.name)
        V, F = prism(o.body_xy, 0.0, Z_GOAL)  # the goal tile at its pose (mesh in the object frame)
        gpath = f"{ROOT}/goals/{name}"
        meshcat.SetTriangleMesh(gpath, V, F, rgba(PALETTE["object_goal"]))
        meshcat.SetTransform(gpath, _pose(*o.goal))
        V, F = prism(o.body_xy, 0.0, OBJECT_HEIGHT)
        opath = f"{ROOT}/objects/{name}"
        meshcat.SetTriangleMesh(opath, V, F, rgba(PALETTE["object_start"]))
        meshcat.SetTransform(opath, _pose(*o.start))
        meshcat.SetLineSegments(
            f"{opath}/outline", *outline_segments(o.body_xy, OBJECT_HEIGHT + 0.001), 1.0, rgba(PALETTE["object_edge"])
        )
        object_paths[o.name] = opath
        z[opath] = 0.0
        links.append(np.array([o.start[:2], o.goal[:2]]))
        if labels:
            r = float(np.max(np.hypot(*o.body_xy.T)))
            offset = np.array([0.0, r + 0.03])
            lpath = f"{ROOT}/labels/objects/{name}"
            if set_text(meshcat, lpath, o.name, PALETTE["label"]):
                meshcat.SetTransform(lpath, _pose(*(o.start[:2] + offset), z=Z_LABEL))
                label_paths[o.name] = (lpath, offset)
                z[lpath] = Z_LABEL
            # goal names below the goal, so that an arriving object's name does not cover them
            gl = f"{ROOT}/labels/goals/{name}"
            if set_text(meshcat, gl, o.goal_name, PALETTE["goal_edge"]):
                below = np.array([0.0, -(r + 0.03 + LABEL_HEIGHT)])
                meshcat.SetTransform(gl, _pose(*(o.goal[:2] + below), z=Z_LABEL))
    seg = polyline_segments(links, 0.003)
    if seg is not None:
        meshcat.SetLineSegments(f"{ROOT}/assignment", *seg, 1.0, rgba(PALETTE["assignment"]))
    return {"objects": object_paths, "labels": label_paths, "z": z}


def _draw_robot(meshcat, scene: Scene) -> None:
    V, F = prism(scene.robot_body_xy, 0.0, ROBOT_HEIGHT)
    meshcat.SetTriangleMesh(f"{ROOT}/robot/body", V, F, rgba(PALETTE["robot"]))
    fr = scene.bumper_body_xy
    bx = fr[0, 0]
    bumper = [[bx - 0.02, fr[0, 1]], [bx + 0.005, fr[0, 1]], [bx + 0.005, fr[1, 1]], [bx - 0.02, fr[1, 1]]]
    V, F = prism(bumper, 0.0, ROBOT_HEIGHT + 0.01)
    meshcat.SetTriangleMesh(f"{ROOT}/robot/bumper", V, F, rgba(PALETTE["bumper"]))
    meshcat.SetTransform(f"{ROOT}/robot", _pose(*scene.robot_start))


def _draw_paths(meshcat, scene: Scene) -> None:
    """The plan's paths by kind, one entry per action."""
    by_action: dict[tuple[str, int, str], list[np.ndarray]] = {}
    for t in scene.paths:
        by_action.setdefault((t.kind, t.action, t.object or ""), []).append(t.xy)
    for (kind, a, obj), lines in by_action.items():
        strip = ribbon(np.vstack(lines), PATH_WIDTH, Z_PATH)
        if strip is None:
            continue
        leaf = f"a{a:02d}" + (f"_{safe(obj)}" if obj else "")
        meshcat.SetTriangleMesh(f"{ROOT}/plan/path/{kind}/{leaf}", *strip, rgba(PATH_COLOURS[kind]))


Z_RUN = Z_PATH + 0.001


def _draw_executed(meshcat, scene: Scene) -> dict[str, object]:
    """The executed run (magenta): the car's path as a thinner ribbon over the plan's,
    and outlines (with a translucent fill) of the car and the observed objects at their
    final poses; returns the moving paths {"robot": path, "objects": {name: path}}."""
    run = scene.executed
    colour = PALETTE["executed"]
    base = f"{ROOT}/run"
    strip = ribbon(run.xy, 0.6 * PATH_WIDTH, Z_RUN)
    if strip is not None:
        meshcat.SetTriangleMesh(f"{base}/path", *strip, rgba(colour))
    robot = f"{base}/robot"
    meshcat.SetLineSegments(
        f"{robot}/outline", *outline_segments(scene.robot_body_xy, ROBOT_HEIGHT + 0.02), 2.0, rgba(colour)
    )
    V, F = prism(scene.robot_body_xy, 0.0, ROBOT_HEIGHT + 0.015)
    meshcat.SetTriangleMesh(f"{robot}/body", V, F, rgba(colour, 0.35))
    meshcat.SetTransform(robot, _pose(*run.car_final))
    objects = {}
    bodies = {o.name: o.body_xy for o in scene.objects}
    for name, pose in run.objects_final.items():
        path = f"{base}/objects/{safe(name)}"
        body = bodies[name]
        meshcat.SetLineSegments(f"{path}/outline", *outline_segments(body, OBJECT_HEIGHT + 0.02), 2.0, rgba(colour))
        V, F = prism(body, 0.0, OBJECT_HEIGHT + 0.015)
        meshcat.SetTriangleMesh(f"{path}/body", V, F, rgba(colour, 0.35))
        meshcat.SetTransform(path, _pose(*pose))
        objects[name] = path
    # the summary as text below the room: in the live view too, which has no HTML overlay
    x0, y0, x1, _ = scene.bounds
    text = f"{base}/summary"
    if set_text(meshcat, text, "executed: " + run.summary, colour, 0.5 * LABEL_HEIGHT):
        meshcat.SetTransform(text, _pose(0.5 * (x0 + x1), y0 - WALL - 0.06, z=0.35))  # over any wall
    return {"robot": robot, "objects": objects}


def _draw_prerelocations(meshcat, scene: Scene, labels: bool) -> None:
    colour = PALETTE["prerelocation_pose"]
    for m in scene.prerelocations:
        base = f"{ROOT}/plan/prerelocation/{m.action:02d}_{safe(m.object)}"
        meshcat.SetLineSegments(f"{base}/o_pre", *outline_segments(m.xy, Z_PATH + 0.002), 2.0, rgba(colour))
        # a translucent tile shows o_pre at any zoom (lines are one pixel wide in WebGL)
        V, F = prism(m.xy, Z_PATH, Z_PATH + 0.001)
        meshcat.SetTriangleMesh(f"{base}/tile", V, F, rgba(colour, 0.35))
        if m.robot_poses:
            arrows = arrow_segments(np.array(m.robot_poses), 0.15, Z_PATH + 0.002)
            meshcat.SetLineSegments(f"{base}/robot_poses", *arrows, 2.0, rgba(colour))
        if labels:
            lp = f"{base}/label"
            if set_text(meshcat, lp, f"{m.object} pre", colour, 0.8 * LABEL_HEIGHT):
                low = float(m.xy[:, 1].min())
                meshcat.SetTransform(lp, _pose(m.pose[0], low - 0.03 - 0.8 * LABEL_HEIGHT, z=Z_LABEL))


def _draw_graph(meshcat, scene: Scene, visible: bool) -> None:
    groot = f"{ROOT}/ptgraph"
    if scene.graph_vertices:
        poses = np.array([v.pose for v in scene.graph_vertices])
        meshcat.SetLineSegments(
            f"{groot}/vertices", *arrow_segments(poses, 0.08, Z_GRAPH), 1.0, rgba(PALETTE["robot_edge"])
        )
    groups: dict[str, list[np.ndarray]] = {}
    for e in scene.graph_edges:
        if len(e.xy) < 2:
            continue
        key = e.kind if e.kind != "infeasible" else f"infeasible/{safe(e.reason)}"
        groups.setdefault(key, []).append(e.xy)
    for key, lines in groups.items():
        seg = polyline_segments(lines, Z_GRAPH)
        if seg is not None:
            meshcat.SetLineSegments(f"{groot}/{key}", *seg, 1.5, rgba(GRAPH_COLOURS[key.split("/")[0]]))
    if not visible:
        meshcat.SetProperty(groot, "visible", False)


def landscape_path(landscape) -> str:
    return f"{ROOT}/landscape/a{landscape.action:02d}_{safe(landscape.object)}"


def draw_landscape(meshcat, landscape) -> None:
    """The heat map of L(P1) + L(P2) (dark = low, as the paper's figure) just above the
    floor, with the optimum o_pre (a white cross) and the seeds (pink crosses)."""
    base = landscape_path(landscape)
    X, Y = np.meshgrid(landscape.xs, landscape.ys)
    ny, nx = X.shape
    # three.js takes vertex colours as linear (material colours as sRGB): linearise them
    srgb = landscape_colours(landscape).reshape(-1, 3)
    rgb = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    V = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, Z_LANDSCAPE)])
    ok = np.isfinite(landscape.cost)
    idx = np.arange(X.size).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    cell = ok[:-1, :-1] & ok[:-1, 1:] & ok[1:, 1:] & ok[1:, :-1]
    faces = np.concatenate([np.stack([a[cell], b[cell], c[cell]], 1), np.stack([a[cell], c[cell], d[cell]], 1)])
    if len(faces):
        meshcat.SetTriangleColorMesh(f"{base}/heatmap", V.T.copy(), faces.astype(np.int32).T.copy(), rgb.T.copy())
    meshcat.SetLineSegments(
        f"{base}/optimum", *cross_segments(landscape.o_pre[None], 0.08, Z_LABEL), 3.0, rgba("#ffffff")
    )
    if landscape.seeds:
        poses = np.array([p for _, p in landscape.seeds])
        meshcat.SetLineSegments(f"{base}/seeds", *cross_segments(poses, 0.07, Z_LABEL), 3.0, rgba(SEED_COLOUR))


def cross_segments(poses: np.ndarray, size: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal crosses at the (x, y) of poses (N, >= 2)."""
    p = np.asarray(poses, float)[:, :2]
    h = 0.5 * size
    S = np.vstack([p + [-h, -h], p + [-h, h]])
    E = np.vstack([p + [h, h], p + [h, -h]])
    zc = np.full((len(S), 1), z)
    return np.hstack([S, zc]).T.copy(), np.hstack([E, zc]).T.copy()
