"""Fixed obstacles, non-rectangular rooms and ROS occupancy maps (issue 17): the task model
and its checks, the one description of what never moves (`relotamp.task.room`), the
planner and the verifier respecting it, and the map reader."""

from __future__ import annotations

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import DATA, EXAMPLES

from relotamp.errors import TaskFileError
from relotamp.plan.model import task_hash
from relotamp.plan.verifier import verify_plan
from relotamp.planner.planner import build_context, plan_task
from relotamp.task.loader import load_task, task_from_document
from relotamp.task.room import room_of
from relotamp.testing import scenes

L_ROOM = [[0, 0], [4, 0], [4, 2.4], [1.8, 2.4], [1.8, 5.2], [0, 5.2]]


def _doc(**extra):
    return {
        "objects": [{"name": "a", "pose": [1.0, 1.2, 0]}],
        "goals": [{"name": "a", "pose": [1.0, 4.0, 0]}],
        **extra,
    }


def _issues(doc) -> list[str]:
    with pytest.raises(TaskFileError) as err:
        task_from_document(doc, "t.yaml")
    return [f"{i.path}: {i.message}" for i in err.value.issues]


# --- old task files ------------------------------------------------------------------


@pytest.mark.parametrize(
    "path, digest",
    [
        (EXAMPLES / "tasks/three_blocks.yaml", "f50eaf31a10e3cec04e5a1b7a5c81f117330541ad476ec2d58630c5d88f049f8"),
        (DATA / "rooms/blocked_push.yaml", "2c4512f3213713fed874b25bf4176efcb4c5d4c84766fbd4bed9d96f36fc3c48"),
    ],
)
def test_old_task_files_load_unchanged(path, digest):
    """The hashes are those of the code before fixed geometry existed: same problem, same
    plans' task_hash; and the room of an old task has no fixed piece at all."""
    task = load_task(path)
    assert task_hash(task) == digest
    assert task.workspace.is_rectangle and task.obstacles == []
    assert task.workspace.bounds == (0.0, 0.0, task.workspace.width, task.workspace.height)
    room = room_of(task)
    assert not room.has_fixed and room.scene is None
    assert build_context(task).checker(build_context(task).start_state).fixed is None


# --- the task model and its checks -----------------------------------------------------


def test_boundary_sets_the_box_and_walls_off_the_rest():
    task = task_from_document(_doc(workspace={"boundary": L_ROOM}), "t.yaml")
    assert task.workspace.bounds == (0.0, 0.0, 4.0, 5.2)
    assert (task.workspace.width, task.workspace.height) == (4.0, 5.2)
    import shapely

    walls = room_of(task).pieces_of("wall")
    area = shapely.union_all([shapely.Polygon(w.vertices) for w in walls]).area
    assert area == pytest.approx(2.2 * 2.8)
    assert all(
        shapely.Polygon(w.vertices).convex_hull.area == pytest.approx(shapely.Polygon(w.vertices).area) for w in walls
    )


def test_boundary_and_obstacle_rules_name_the_field():
    bow_tie = _issues(_doc(workspace={"boundary": [[0, 0], [4, 5], [4, 0], [0, 5]]}))
    assert any("workspace.boundary" in m and "not a simple polygon" in m for m in bow_tie), bow_tie
    mismatch = _issues(_doc(workspace={"boundary": L_ROOM, "width": 5.0}))
    assert any("width 5 m does not match the boundary's extent 4 m" in m for m in mismatch), mismatch
    both = _issues(_doc(workspace={"boundary": L_ROOM, "map": "x.yaml"}))
    assert any("either a boundary or a map" in m for m in both), both
    outside = _issues({**_doc(workspace={"boundary": L_ROOM}), "goals": [{"name": "a", "pose": [3.0, 4.0, 0]}]})
    assert outside == [
        "goals[0].pose: goal 'a' (for object 'a') at (3.000, 4.000) puts the object outside the workspace"
    ]
    overlap = _issues(_doc(obstacles=[{"name": "pillar", "pose": [1.0, 1.3, 0], "shape": 0.3}]))
    assert overlap == ["objects[0].pose: object 'a' overlaps obstacle 'pillar'"]
    robot = _issues(_doc(obstacles=[{"name": "post", "pose": [0.5, 0.4, 0], "shape": 0.1}]))
    assert robot == ["robot.start: the robot footprint at its start pose overlaps obstacle 'post'"]
    beyond = _issues(_doc(obstacles=[{"name": "p", "pose": [3.95, 2.0, 0], "shape": 0.3}]))
    assert beyond == ["obstacles[0].pose: obstacle 'p' at (3.950, 2.000) is not inside the workspace"]
    twice = _issues(
        _doc(obstacles=[{"name": "p", "pose": [3, 2, 0], "shape": 0.2}, {"name": "p", "pose": [3, 3, 0], "shape": 0.2}])
    )
    assert twice == ["obstacles[1].name: name 'p' is used more than once (also obstacles[0])"]


def test_touching_an_obstacle_is_allowed():
    # the object's face at y = 1.275 touches the obstacle's face exactly
    task = task_from_document(_doc(obstacles=[{"name": "p", "pose": [1.0, 1.425, 0], "shape": 0.3}]), "t.yaml")
    assert len(task.obstacles) == 1


def test_validate_reports_the_line(tmp_path):
    f = tmp_path / "t.yaml"
    f.write_text(
        "objects:\n  - {name: a, pose: [1.0, 1.2, 0]}\ngoals:\n  - {name: a, pose: [1.0, 4.0, 0]}\n"
        "obstacles:\n  - {name: pillar, pose: [1.0, 4.1, 0], shape: 0.3}\n"
    )
    result = run_cli("validate", f)
    assert result.exit_code == 2
    assert "t.yaml:4: goals[0].pose: goal 'a' (for object 'a') overlaps obstacle 'pillar'" in result.output


# --- the planner and the verifier ---------------------------------------------------


def test_the_planner_routes_around_a_pillar():
    task = scenes.pillar_room()
    ctx = build_context(task)
    # the direct push (face 3, straight up) would cross the pillar: the room is a real test
    from relotamp.geometry.segments import PathPiece

    start = ctx.pushing_poses(0, ctx.start_state.poses[0])[3]
    ok, why = ctx.pieces_free(start, [PathPiece(0.0, 1, 2.5)], ctx.start_state, 0, 3)
    assert not ok and why == "hits fixed obstacle pillar"
    result = plan_task(task, method="relopush-b", budget=30)
    assert result.success, result.message
    assert verify_plan(task, result.plan).ok


def _obstacle_on(task_doc: dict, xy: np.ndarray, side: float = 0.1) -> dict:
    return {**task_doc, "obstacles": [{"name": "crate", "pose": [float(xy[0]), float(xy[1]), 0], "shape": side}]}


def test_the_verifier_rejects_a_push_or_transit_across_a_fixed_obstacle():
    """Plan the room without obstacles, then put one on the plan's way: first on a push,
    then on a transit; the verifier names the rule, the action and the obstacle."""
    from relotamp.plan.trajectory import sample_plan

    doc = {
        "robot": {"start": [0.6, 0.4, 0]},
        "objects": [{"name": "a", "pose": [2.0, 1.5, 0]}],
        "goals": [{"name": "a", "pose": [2.0, 3.5, 0]}],
    }
    free = task_from_document(doc, "t")
    plan = plan_task(free, method="relopush", budget=30).plan
    samples = sample_plan(plan, 0.01, merge_joins=False)
    kinds = [a.kind for a in plan.actions]
    for kind in ("push", "transit"):
        ai = kinds.index(kind)
        rows = samples.pose[samples.action_slice(ai)]
        # the rear axle halfway along the action: inside the footprint, away from the object
        spot = rows[len(rows) // 2, :2]
        task = task_from_document(_obstacle_on(doc, spot, 0.05), "t")
        found = [v for v in verify_plan(task, plan).violations if v.rule == "obstacle" and v.action == ai]
        assert found and "fixed obstacle crate" in found[0].message, (kind, found)


def test_the_verifier_rejects_leaving_a_non_rectangular_room():
    doc = {
        "robot": {"start": [0.5, 0.4, 0]},
        "objects": [{"name": "a", "pose": [1.0, 1.2, 0]}],
        "goals": [{"name": "a", "pose": [3.0, 1.2, 0]}],
    }
    plan = plan_task(task_from_document(doc, "t"), method="relopush", budget=30).plan
    # the same plan in a room whose boundary cuts through the plan's way
    boundary = [[0, 0], [4, 0], [4, 0.9], [2.2, 0.9], [2.2, 5.2], [0, 5.2]]
    walled = task_from_document(
        {**doc, "workspace": {"boundary": boundary}, "goals": [{"name": "a", "pose": [1.0, 4.0, 0]}]}, "t"
    )
    rules = {v.rule for v in verify_plan(walled, plan).violations}
    assert "workspace" in rules


def test_the_checker_with_fixed_pieces_equals_the_exact_test():
    """The clearance grid only skips poses far from every piece: `poses_free` is the exact
    separating-axis test against walls, objects and fixed pieces, pose for pose."""
    from relotamp.geometry import SweepChecker, polygons_inside_rect, polygons_overlap
    from relotamp.geometry.se2 import transform_points

    task = load_task(DATA / "rooms/boss_m8_fixed20.yaml")
    ctx = build_context(task)
    checker = ctx.checker(ctx.start_state)
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(0, 4, 4000), rng.uniform(0, 5.2, 4000), rng.uniform(-np.pi, np.pi, 4000)])
    got = checker.poses_free(X)
    V = np.stack([transform_points(x, ctx.robot_vertices) for x in X])
    expected = polygons_inside_rect(V, ctx.bounds)
    expected &= ~polygons_overlap(V, ctx.obstacle_vertices(ctx.start_state)).any(axis=1)
    expected &= ~polygons_overlap(V, ctx.fixed_vertices).any(axis=1)
    assert (got == expected).all()
    assert (~expected).sum() > 500 and expected.sum() > 500  # both sides are exercised
    plain = SweepChecker(ctx.bounds, ctx.footprint, ctx.obstacle_vertices(ctx.start_state))
    assert (plain.poses_free(X) != got).sum() > 50  # the fixed pieces change answers


# --- occupancy maps ---------------------------------------------------------------


def _map(tmp_path, pixels: np.ndarray, **fields) -> str:
    from PIL import Image

    Image.fromarray(pixels.astype(np.uint8), "L").save(tmp_path / "m.pgm")
    settings = {"image": "m.pgm", "resolution": 0.1, "origin": "[0.0, 0.0, 0.0]", "occupied_thresh": 0.65,
                "free_thresh": 0.196, "negate": 0, **fields}  # fmt: skip
    (tmp_path / "m.yaml").write_text("".join(f"{k}: {v}\n" for k, v in settings.items()))
    return str(tmp_path / "m.yaml")


def test_a_single_occupied_cell_blocks_exactly_its_square(tmp_path):
    pixels = np.full((40, 30), 254)
    pixels[40 - 1 - 12, 7] = 0  # image row 0 is the top: cell (column 7, row 12 from the bottom)
    doc = {
        "workspace": {"map": "m.yaml"},
        "objects": [{"name": "a", "pose": [1.5, 3.0, 0]}],
        "goals": [{"name": "a", "pose": [2.0, 3.0, 0]}],
    }
    _map(tmp_path, pixels)
    task = task_from_document(doc, "t", base_dir=tmp_path)
    assert task.workspace.bounds == (0.0, 0.0, pytest.approx(3.0), pytest.approx(4.0))
    (piece,) = room_of(task).pieces
    lo, hi = piece.vertices.min(axis=0), piece.vertices.max(axis=0)
    assert lo == pytest.approx([0.7, 1.2], abs=1e-8) and hi == pytest.approx([0.8, 1.3], abs=1e-8)
    assert (lo <= [0.7, 1.2]).all() and (hi >= [0.8, 1.3]).all()  # conservative: never under
    ctx = build_context(task)
    tiny = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * 1e-4
    inside = [tiny + p for p in ([0.7 + 2e-4, 1.2 + 2e-4], [0.8 - 2e-4, 1.3 - 2e-4], [0.75, 1.25])]
    outside = [tiny + p for p in ([0.7 - 2e-4, 1.25], [0.8 + 2e-4, 1.25], [0.75, 1.3 + 2e-4], [0.75, 1.2 - 2e-4])]
    assert not ctx.fits_room(np.array(inside)).any()
    assert ctx.fits_room(np.array(outside)).all()


def test_unknown_cells_count_as_occupied_and_negate(tmp_path):
    from relotamp.task.maps import read_map

    pixels = np.full((4, 5), 254)
    pixels[0, 0], pixels[1, 1] = 205, 0  # unknown, occupied
    occ = read_map(_map(tmp_path, pixels))
    assert occ.occupied.sum() == 2
    negated = read_map(_map(tmp_path, 255 - pixels, negate=1))
    assert (negated.occupied == occ.occupied).all()


def test_merge_cells_covers_exactly():
    from relotamp.task.maps import merge_cells

    grid = np.random.default_rng(5).random((30, 40)) < 0.3
    covered = np.zeros_like(grid, dtype=int)
    for c0, r0, c1, r1 in merge_cells(grid).tolist():
        covered[r0:r1, c0:c1] += 1
    assert (covered == grid).all()  # every occupied cell once, nothing else


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"image": "nope.pgm"}, "m.yaml:1: image: "),
        ({"occupied_thresh": 1.5}, "m.yaml:4: occupied_thresh: must be in [0, 1], got 1.5"),
        ({"free_thresh": 0.9}, "m.yaml:5: free_thresh: 0.9 is above occupied_thresh 0.65"),
        ({"mode": "fuzzy"}, "mode: unknown mode 'fuzzy'; known: trinary, scale, raw"),
        ({"resolution": -0.1}, "m.yaml:2: resolution: must be positive, got -0.1"),
        ({"origin": "[0.0, 0.0, 0.5]"}, "origin: yaw must be 0"),
        ({"colour": "red"}, "colour: unknown field"),
    ],
)
def test_malformed_maps_are_input_errors(tmp_path, fields, message):
    _map(tmp_path, np.full((10, 10), 254), **fields)
    task = tmp_path / "t.yaml"
    task.write_text(
        "workspace: {map: m.yaml}\nobjects: [{name: a, pose: [0.5, 0.5, 0]}]\ngoals: [{name: a, pose: [0.5, 0.5, 0]}]\n"
    )
    result = run_cli("validate", task)
    assert result.exit_code == 2, result.output
    assert "t.yaml:1: workspace.map:" in result.output and message in result.output, result.output
    assert "Traceback" not in result.output


def test_an_image_that_is_not_an_image(tmp_path):
    _map(tmp_path, np.full((10, 10), 254))
    (tmp_path / "m.pgm").write_text("not an image")
    result = run_cli("import-map", tmp_path / "m.yaml")
    assert result.exit_code == 2 and "not a readable PGM/PNG image" in result.output, result.output


def test_import_map_shows_and_writes_the_geometry(tmp_path):
    out = tmp_path / "fields.yaml"
    result = run_cli("import-map", EXAMPLES / "maps/lab.yaml", "-o", out)
    assert result.exit_code == 0, result.output
    assert "80 x 104 cells at 0.05 m" in result.output and "4 merged rectangle(s)" in result.output
    from ruamel.yaml import YAML

    fields = YAML(typ="safe").load(out.read_text())
    mapped = load_task(EXAMPLES / "tasks/lab_map.yaml")
    doc = {**fields, "objects": [o.model_dump(mode="json") for o in mapped.objects]}
    doc["goals"] = [g.model_dump(mode="json") for g in mapped.goals]
    doc["robot"] = {"start": mapped.robot.start.model_dump(mode="json")}
    explicit = task_from_document(doc, "fields")
    import shapely

    a, b = (shapely.union_all(shapely.polygons(room_of(t).fixed_vertices)) for t in (explicit, mapped))
    assert a.area == pytest.approx(632 * 0.05**2, rel=1e-6)  # the 632 occupied or unknown cells
    assert a.symmetric_difference(b).area < 1e-6


# --- examples and scenario families ------------------------------------------------------


@pytest.mark.parametrize("name", ["pillar_and_shelf.yaml", "lab_map.yaml"])
def test_example_tasks_with_fixed_geometry_validate(name):
    task = load_task(EXAMPLES / "tasks" / name)
    assert room_of(task).has_fixed


@pytest.mark.parametrize("family", ["aisle-m8-v1", "pillar-l-m8-v1"])
def test_fixed_obstacle_families(family):
    from relotamp.bench.scenarios import resolve_scenario

    scenario = resolve_scenario(family)
    assert (scenario.n_objects, scenario.n_instances) == (8, 100)
    for i in (0, 37, 99):
        task = load_task(f"scenario:{family}#{i}")
        assert task.obstacles and len(task.objects) == 8
    a, b = scenario.task(12), scenario.task(12)
    assert a.model_dump() == b.model_dump()  # reproducible


# --- views, simulator and executor -----------------------------------------------------


class _RecordingMeshcat:
    """The few Meshcat calls the scene drawing makes, recorded (path -> colour)."""

    def __init__(self):
        self.meshes: dict[str, object] = {}

    def SetTriangleMesh(self, path, V, F, rgba, *args, **kwargs):
        self.meshes[path] = rgba

    def __getattr__(self, name):  # SetTransform, SetLineSegments, Delete, ...
        return lambda *args, **kwargs: None


def test_the_meshcat_scene_draws_fixed_pieces_apart_from_objects():
    from relotamp_meshcat_viewer.scene import draw_scene

    from relotamp.scene import PALETTE, build_scene, hex_to_rgb

    meshcat = _RecordingMeshcat()
    draw_scene(meshcat, build_scene(load_task(EXAMPLES / "tasks/pillar_and_shelf.yaml")))
    fixed = {p: c for p, c in meshcat.meshes.items() if p.startswith("/relotamp/room/fixed/")}
    expected = ["obstacle/0000_pillar", "obstacle/0001_shelf", "wall/0002_wall_0_"]
    assert sorted(p.removeprefix("/relotamp/room/fixed/") for p in fixed) == expected
    pillar = next(c for p, c in fixed.items() if p.endswith("_pillar"))
    block = meshcat.meshes["/relotamp/objects/b1"]
    assert (pillar.r(), pillar.g(), pillar.b()) == pytest.approx(hex_to_rgb(PALETTE["fixed_obstacle"]))
    assert (pillar.r(), pillar.g(), pillar.b()) != (block.r(), block.g(), block.b())


def test_the_drake_plant_welds_the_fixed_pieces():
    pytest.importorskip("pydrake")
    from relotamp.physics.plant import WALL, PhysicsParams, build_model

    model = build_model(load_task(EXAMPLES / "tasks/pillar_and_shelf.yaml"), PhysicsParams())
    owners = set(model.owner.values())
    assert {"obstacle pillar", "obstacle shelf", WALL} <= owners
    room_bodies = {model.plant.GetBodyFromFrameId(model.scene_graph.model_inspector().GetFrameId(g)).name()
                   for g, o in model.owner.items() if o.startswith("obstacle")}  # fmt: skip
    assert room_bodies == {"room"}  # the body welded to the world


def test_the_executor_halts_a_car_inside_a_fixed_obstacle():
    from relotamp_mushr.safety import Halt, RoomBounds

    task = scenes.pillar_room()
    bounds = RoomBounds(task, margin=0.02)
    bounds.check(np.array([1.2, 0.4, np.pi / 2]), "stopped")  # the start: fine
    with pytest.raises(Halt, match="inside pillar"):
        bounds.check(np.array([1.2, 2.3, np.pi / 2]), "stopped")


def test_clearing_never_pushes_a_blocker_into_a_fixed_obstacle():
    """In the blocked-push room A is cleared 0.3 m to the west (x = 0.7); with a post
    standing there (and the robot unable to push A east past it) the plan clears B instead,
    onto free floor, and the verifier accepts it."""
    doc = scenes.blocked_push_room().model_dump(mode="json", exclude_defaults=True)

    def relocations(task):
        result = plan_task(task, method="relopush-b", budget=30)
        assert result.success and verify_plan(task, result.plan).ok, result.message
        return [a.object_after.as_tuple() for a in result.plan.actions if a.kind == "obstacle_relocation"]

    assert relocations(task_from_document(doc, "t")) == [(0.7, 1.4, 0.0)]
    post = {**doc, "obstacles": [{"name": "post", "pose": [0.68, 1.4, 0], "shape": 0.1}]}
    task = task_from_document(post, "t")
    moved = relocations(task)
    assert moved and moved[0] != (0.7, 1.4, 0.0)
    from relotamp.geometry import ConvexPolygon, polygons_overlap

    block = ConvexPolygon.square(0.15).at(np.array(moved[0]))
    assert not polygons_overlap(block[None], room_of(task).fixed_vertices).any()


@pytest.mark.parametrize(
    "source, first_object, robot",
    [
        (
            "scenario:aisle-m8-v1#0",
            (3.653547571975482, 1.629926585468613, 0.8426559012281439),
            (1.2518, 5.5688, -2.8453),
        ),
        (
            "scenario:pillar-l-m8-v1#0",
            (1.014464281095568, 1.2354820501569361, 0.0972979673775692),
            (2.5403, 1.401, 1.6815),
        ),
        (
            "scenario:aisle-m8-v1#57",
            (1.763685547342749, 1.2563613569626477, 0.07149109695508334),
            (4.4787, 4.3745, 1.0078),
        ),
    ],
)
def test_fixed_obstacle_families_are_pinned(source, first_object, robot):
    """The families' definition (templates, draws, seeds): a change needs new names."""
    task = load_task(source)
    assert task.objects[0].pose.as_tuple() == pytest.approx(first_object, abs=1e-12)
    assert task.robot.start.as_tuple() == pytest.approx(robot, abs=1e-12)


def test_the_figure_draws_obstacles_brown_and_the_outside_of_the_boundary_as_wall(tmp_path):
    from PIL import Image

    from relotamp.figures import figure
    from relotamp.scene import PALETTE, hex_to_rgb

    task = load_task(EXAMPLES / "tasks/pillar_and_shelf.yaml")
    fig, ax = figure(task, legend=False, labels=False, title="")
    fig.savefig(tmp_path / "f.png")
    img = np.asarray(Image.open(tmp_path / "f.png").convert("RGB")).astype(float)

    def colour_at(x: float, y: float) -> np.ndarray:
        col, row = ax.transData.transform([x, y])
        return img[int(round(img.shape[0] - row)), int(round(col))]

    def share_near(colour: str, centre, half: float) -> float:
        xs = np.linspace(centre[0] - half, centre[0] + half, 9)
        ys = np.linspace(centre[1] - half, centre[1] + half, 9)
        ref = np.array(hex_to_rgb(colour)) * 255
        return np.mean([np.linalg.norm(colour_at(x, y) - ref) < 40 for x in xs for y in ys])

    pillar = (1.2, 2.4)  # hatched: brown between dark hatch lines, never an object's yellow or the floor
    assert share_near(PALETTE["fixed_obstacle"], pillar, 0.15) > 0.3
    assert share_near(PALETTE["object_start"], pillar, 0.15) == 0 and share_near(PALETTE["floor"], pillar, 0.15) == 0
    assert share_near(PALETTE["wall"], (3.2, 4.0), 0.5) == 1.0  # the L's walled-off corner
    assert share_near(PALETTE["floor"], (0.4, 0.5), 0.15) == 1.0  # free floor (the south-west corner)


def test_transit_queries_carry_the_fixed_pieces_and_hybrid_astar_stays_in_the_l():
    task = scenes.l_shaped_room()
    ctx = build_context(task)
    state = ctx.start_state
    start, goal = np.array([3.2, 0.5, np.pi]), np.array([0.9, 4.0, np.pi / 2])
    query = ctx.transit_query(start, goal, state)
    assert len(query.obstacle_polygons) == len(ctx.names) + len(ctx.fixed_vertices)
    result = ctx.transit(start, goal, state)
    assert result.success, result.reason
    ok, why = ctx.pieces_free(start, list(result.pieces), state, None, None)
    assert ok, why
