"""`relotamp.figures` and `relotamp draw`: the 2-D figure shows the scene where it is.

The PNG is checked through the figure's own data-to-pixel transform (`ax.transData` at the
figure's dpi; PNG rows count down from the top): the colours of objects, goals, robot, the
push paths and the prerelocation pose must be found at the pixels where those things are.
"""

from __future__ import annotations

import numpy as np
import pytest
from cli_helpers import run_cli
from conftest import EXAMPLES

from relotamp.figures import GRAPH_COLOURS, PALETTE, PATH_COLOURS, build_scene, draw, figure, hex_to_rgb

TASK = EXAMPLES / "tasks" / "three_blocks.yaml"


@pytest.fixture(scope="module")
def task_and_plan(tmp_path_factory):
    from relotamp.plan.io import load_plan
    from relotamp.task.loader import load_task

    out = tmp_path_factory.mktemp("figures") / "plan.json"
    result = run_cli("plan", TASK, "-o", out)
    assert result.exit_code == 0, result.output
    return load_task(TASK), load_plan(out)


def _png(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(float)


def _to_px(ax, img, xy):
    """World (N, 2) -> (col, row) pixels of the saved PNG."""
    disp = ax.transData.transform(np.asarray(xy, float))
    return np.column_stack([disp[:, 0], img.shape[0] - disp[:, 1]])


def _inside(img, P, shrink):
    c = P.mean(axis=0)
    P = c + (1 - shrink) * (P - c)
    rows, cols = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    inside = np.ones(img.shape[:2], dtype=bool)
    area = np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])
    for k in range(len(P)):
        a, b = P[k], P[(k + 1) % len(P)]
        inside &= np.sign(area) * ((b[0] - a[0]) * (rows - a[1]) - (b[1] - a[1]) * (cols - a[0])) >= 0
    return inside


def _near(img, colour: str, tol: float) -> np.ndarray:
    ref = np.array(hex_to_rgb(colour)) * 255
    return np.linalg.norm(img - ref, axis=-1) <= tol


def test_png_shows_objects_goals_robot_and_paths_where_they_are(task_and_plan, tmp_path):
    """Asserted: >= 90 % of the pixels inside each object's start square (shrunk by 25 %)
    are the start yellow, inside each goal the goal teal, >= 80 % inside the robot its grey;
    at the middle of every push-transfer path away from the objects a pixel within 2 px has
    the push colour; the prerelocation pose's dashed outline has its purple within 3 px."""
    task, plan = task_and_plan
    png = draw(task, plan, tmp_path / "fig.png", dpi=150)
    fig, ax = figure(task, plan)
    img = _png(png)
    assert img.shape[:2] == (round(fig.get_figheight() * 150), round(fig.get_figwidth() * 150))
    scene = build_scene(task, plan)
    yellow, teal = _near(img, PALETTE["object_start"], 8), _near(img, PALETTE["object_goal"], 8)
    for o in scene.objects:
        region = _inside(img, _to_px(ax, img, o.start_xy), 0.25)
        assert region.sum() > 40
        assert yellow[region].mean() >= 0.9, o.name
        region = _inside(img, _to_px(ax, img, o.goal_xy), 0.25)
        assert teal[region].mean() >= 0.9, o.goal_name
    region = _inside(img, _to_px(ax, img, scene.robot_start_xy), 0.3)
    assert _near(img, PALETTE["robot"], 8)[region].mean() >= 0.8

    push = _near(img, PATH_COLOURS["push"], 60)
    centres = np.array([o.start[:2] for o in scene.objects] + [o.goal[:2] for o in scene.objects])
    pushes = [t for t in scene.paths if t.kind == "push"]
    assert len(pushes) == sum(a.kind == "push" for a in plan.actions)
    for t in pushes:
        far = np.min(np.linalg.norm(t.xy[:, None, :] - centres[None], axis=-1), axis=1) > 0.2
        pts = t.xy[far]
        pts = pts[len(pts) // 3 : 2 * len(pts) // 3 + 1]
        assert len(pts), "push path without points away from objects"
        for c, r in _to_px(ax, img, pts[:: max(1, len(pts) // 5)]).round().astype(int):
            assert push[r - 2 : r + 3, c - 2 : c + 3].any(), f"no push colour near pixel {(c, r)}"

    assert scene.prerelocations, "this task's plan has a prerelocation"
    purple = _near(img, PALETTE["prerelocation_pose"], 70)
    for m in scene.prerelocations:
        P = _to_px(ax, img, m.xy)
        hits = 0
        for a, b in zip(P, np.roll(P, -1, axis=0), strict=True):
            for t in np.linspace(0, 1, 9):
                c, r = np.round(a + t * (b - a)).astype(int)
                hits += purple[r - 3 : r + 4, c - 3 : c + 4].any()
        assert hits >= 12, f"prerelocation outline of {m.object}: {hits} of 36 points purple"


def test_graph_figure_and_scene_edges(task_and_plan, tmp_path):
    task, plan = task_and_plan
    scene = build_scene(task, plan, graph=True, infeasible=True)
    kinds = {e.kind for e in scene.graph_edges}
    assert {"direct", "through_blocking", "via_prerelocation", "infeasible"} <= kinds
    by_name = {i: v for i, v in enumerate(scene.graph_vertices)}
    for e in scene.graph_edges:
        if e.kind == "direct":
            assert by_name[e.src].object == by_name[e.dst].object and by_name[e.dst].at_goal
        elif e.kind == "through_blocking":
            assert by_name[e.src].object != by_name[e.dst].object
        elif e.kind == "infeasible":
            assert e.reason
    assert len(scene.graph_vertices) == 2 * 4 * len(task.objects)
    png = draw(task, plan, tmp_path / "graph.png", graph=True, dpi=150)
    img = _png(png)
    _, ax = figure(task, plan, graph=True)
    # graph edges are drawn at alpha 0.7 over the floor: look for that blend inside the room
    blend = 0.7 * np.array(hex_to_rgb(GRAPH_COLOURS["direct"])) + 0.3 * np.array(hex_to_rgb(PALETTE["floor"]))
    x0, y0, x1, y1 = task.workspace.bounds
    room = _inside(img, _to_px(ax, img, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]), 0.0)
    green = np.linalg.norm(img - blend * 255, axis=-1) <= 30
    assert (green & room).sum() > 100


def test_draw_cli(tmp_path, task_and_plan):
    out = tmp_path / "task.png"
    result = run_cli("draw", TASK, "-o", out, "--dpi", "60")
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 1000
    result = run_cli("draw", TASK, "-o", out)
    assert result.exit_code == 2 and "exists; pass --force" in result.output
    assert run_cli("draw", TASK, "-o", out, "--force", "--dpi", "60", "--no-legend").exit_code == 0
    result = run_cli("draw", TASK, "-o", tmp_path / "x.nosuchformat")
    assert result.exit_code == 2 and "x.nosuchformat" in result.output
    result = run_cli("draw", TASK, tmp_path / "missing.json", "-o", tmp_path / "y.png")
    assert result.exit_code == 2 and "no such file" in result.output
    result = run_cli("draw", TASK, "-o", tmp_path / "z.png", "--infeasible")
    assert result.exit_code == 2 and "--graph" in result.output


def test_draw_refuses_to_overwrite(tmp_path, task_and_plan):
    from relotamp.errors import InputError

    task, _ = task_and_plan
    target = tmp_path / "f.png"
    target.write_bytes(b"old")
    with pytest.raises(InputError, match="exists"):
        draw(task, None, target)
    assert target.read_bytes() == b"old"


def test_cost_landscape_matches_the_plans_prerelocation(task_and_plan):
    from relotamp.errors import InputError
    from relotamp.figures import cost_landscape

    task, plan = task_and_plan
    pre = [i for i, a in enumerate(plan.actions) if a.kind == "prerelocation"]
    land = cost_landscape(task, plan, plan.actions[pre[0]].object, resolution=0.1)
    assert land.action == pre[0] and land.cost.shape == (len(land.ys), len(land.xs))
    # at o_pre, L(P1) + L(P2) is the plan's own P1 and P2 lengths (both shortest Dubins)
    assert land.cost_at_o_pre == pytest.approx(land.plan_cost, abs=1e-6)
    finite = land.cost[np.isfinite(land.cost)]
    assert finite.size > 0.8 * land.cost.size and finite.min() > 0
    assert cost_landscape(task, plan, str(pre[0]), resolution=0.2).action == pre[0]
    with pytest.raises(InputError, match="no prerelocation of 'nobody'"):
        cost_landscape(task, plan, "nobody")
    with pytest.raises(InputError, match="is not a prerelocation"):
        cost_landscape(task, plan, 0)
    # seeds are marked when the optimiser's records give their poses
    records = [{"object": land.object, "runs": [{"seed": "SC+S", "seed_pose": [1.0, 2.0, 0.0]}, {"seed": "x"}]}]
    with_seeds = plan.model_copy(update={"meta": plan.meta.model_copy(update={"optimizer_records": records})})
    seeds = cost_landscape(task, with_seeds, resolution=0.2).seeds
    assert [(k, p.tolist()) for k, p in seeds] == [("SC+S", [1.0, 2.0, 0.0])]


def test_cost_landscape_leaves_out_fixed_obstacles(task_and_plan):
    """Where the object would overlap a fixed obstacle the landscape has no cost; elsewhere
    it is the same as in the room without the obstacle."""
    from relotamp.figures import cost_landscape
    from relotamp.task.model import Task

    task, plan = task_and_plan
    bare = cost_landscape(task, plan, resolution=0.1)
    X, Y = np.meshgrid(bare.xs, bare.ys)
    taken = [o.pose for o in task.objects] + [g.pose for g in task.goals] + [task.robot.start]
    far = np.min([np.hypot(X - p.x, Y - p.y) for p in taken], axis=0)
    far[~np.isfinite(bare.cost)] = 0.0
    iy, ix = np.unravel_index(np.argmax(far), far.shape)
    assert far[iy, ix] > 0.6  # room for a 0.2 m post away from everything
    doc = task.model_dump()
    doc["obstacles"] = [{"name": "post", "pose": [float(X[iy, ix]), float(Y[iy, ix]), 0.0], "shape": 0.2}]
    with_post = cost_landscape(Task.model_validate(doc), plan, resolution=0.1)
    lost = np.isfinite(bare.cost) & ~np.isfinite(with_post.cost)
    assert lost[iy, ix] and lost.sum() >= 4  # the cells where object and post overlap
    assert (
        np.hypot(X[lost] - X[iy, ix], Y[lost] - Y[iy, ix]) < 0.1 + task.objects[0].shape.polygon().circumradius + 0.1
    ).all()
    same = ~lost
    assert np.array_equal(np.isfinite(bare.cost[same]), np.isfinite(with_post.cost[same]))
    assert np.allclose(bare.cost[same & np.isfinite(bare.cost)], with_post.cost[same & np.isfinite(bare.cost)])


def test_figure_has_axes_in_metres_and_an_optional_grid(task_and_plan, tmp_path):
    """Ticks every 0.5 m across the 4 x 5.2 m room, labelled x (m) and y (m); --grid draws
    the metre grid; --no-axes leaves the bare picture; --grid needs the axes."""
    task, plan = task_and_plan
    fig, ax = figure(task, plan)
    assert ax.axison and ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    ticks = [t for t in ax.get_xticks() if 0 <= t <= 4.0]
    assert ticks == [0.5 * k for k in range(9)]
    assert not any(line.get_visible() for line in ax.get_xgridlines())
    _, gridded = figure(task, plan, grid=True)
    assert all(line.get_visible() for line in gridded.get_xgridlines())
    _, bare = figure(task, plan, axes=False)
    assert not bare.axison
    task_file = EXAMPLES / "tasks" / "three_blocks.yaml"
    ok = run_cli("draw", task_file, "-o", tmp_path / "g.png", "--grid")
    assert ok.exit_code == 0 and (tmp_path / "g.png").is_file()
    refused = run_cli("draw", task_file, "-o", tmp_path / "h.png", "--grid", "--no-axes")
    assert refused.exit_code == 2 and "--grid needs the axes" in refused.stderr
