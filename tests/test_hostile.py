"""Issue 18: hostile input, faults and limits.  One regression test per item the issue lists
(each fails on the code before the fix): a clear error naming the field or file, exit code
2 for bad input (1 for a failing plugin), no traceback, bounded time and memory, no output
lost or half-written."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from cli_helpers import run_cli
from conftest import DATA, EXAMPLES

from relotamp import clock, limits
from relotamp.plugin_manager import reset_default_plugins

ROOM = DATA / "rooms" / "needs_prerelocation.yaml"
SIMPLE = "objects: [{name: a, pose: [1, 1]}]\ngoals: [{name: a, pose: [2, 2]}]\n"
RELOPUSH = (
    "mo:b1,1.0,2.6,0.0,4;b2,2.8,2.6,0.0,4!robot:0.5,0.4,0.0!goal:g1,1.0,4.0,0.0,4;g2,2.8,4.0,0.0,4!assign:b1,g1;b2,g2"
)


def _bad(result, *words: str, code: int = 2) -> str:
    text = result.output
    assert result.exit_code == code, text
    assert "Traceback" not in text, text
    for w in words:
        assert w in text, (w, text)
    return text


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- task files
@pytest.mark.parametrize(
    "data",
    [
        "name: café\n".encode("latin-1") + SIMPLE.encode(),
        ("name: x\n" + SIMPLE).encode("utf-16"),
        bytes(range(256)) * 4,
    ],
    ids=["latin-1", "utf-16", "binary"],
)
@pytest.mark.parametrize("suffix", [".yaml", ".json", ".txt"])
def test_non_utf8_task_file_is_an_input_error(tmp_path, data, suffix):
    path = _write(tmp_path, "t" + suffix, data)
    _bad(run_cli("validate", path), str(path), "not UTF-8")


NUMBERS = [
    ("workspace: {width: .inf}", "workspace.width"),
    ("workspace: {width: 1e308}", "workspace.width"),
    ("workspace: {width: 2000}", "max_room_size"),
    ("workspace: {resolution: 1e-300}", "min_resolution"),
    ("workspace: {resolution: .inf}", "workspace.resolution"),
    ("robot: {width: .inf}", "robot.width"),
    ("robot: {wheelbase: .inf}", "robot.wheelbase"),
    ("robot: {wheelbase: 1e-300}", "robot.wheelbase"),
    ("robot: {push_turning_radius: .inf}", "robot.push_turning_radius"),
    ("robot: {transit_turning_radius: 1e-9}", "robot.transit_turning_radius"),
    ("robot: {max_steer_push: 89.9999999 deg}", "push turning radius"),
    ("robot: {start: [.nan, 1]}", "robot.start"),
    ("planner: {budget: .inf}", "planner.budget"),
    ("planner: {budget: 1e300}", "planner.budget"),
]
OBJECT_NUMBERS = [
    ("shape: .inf", "objects[0].shape"),
    ("shape: 1e-300", "min_object_size"),
    ("shape: .nan", "objects[0].shape"),
    ("shape: {vertices: [[0.1, 0], [0, .inf], [-0.1, -0.1]]}", "objects[0].shape"),
    ("mass: .inf", "objects[0].mass"),
    ("mass: 1e300", "objects[0].mass"),
    ("friction: .nan", "objects[0].friction"),
    ("friction: .inf", "objects[0].friction"),
]


@pytest.mark.parametrize("top, field", NUMBERS, ids=[n[0] for n in NUMBERS])
def test_non_finite_or_absurd_numbers_are_refused(tmp_path, top, field):
    path = _write(tmp_path, "t.yaml", top + "\n" + SIMPLE)
    _bad(run_cli("validate", path), field)


@pytest.mark.parametrize("spec, field", OBJECT_NUMBERS, ids=[n[0] for n in OBJECT_NUMBERS])
def test_non_finite_or_absurd_object_numbers_are_refused(tmp_path, spec, field):
    path = _write(
        tmp_path, "t.yaml", f"objects: [{{name: a, pose: [1, 1], {spec}}}]\ngoals: [{{name: a, pose: [2, 2]}}]\n"
    )
    _bad(run_cli("validate", path), field)


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", "1e300"])
def test_orientations_must_be_finite(tmp_path, value):
    path = _write(
        tmp_path,
        "t.yaml",
        f"objects: [{{name: a, pose: [1, 1]}}]\ngoals: [{{name: a, pose: [2, 2], orientations: [0, {value}]}}]\n",
    )
    _bad(run_cli("validate", path), "goals[0].orientations")
    assert "orientations[1]" in run_cli("validate", path).output


def test_json_non_finite_constants_are_refused(tmp_path):
    path = _write(
        tmp_path, "t.json", '{"objects": [{"name": "a", "pose": [1, NaN]}], "goals": [{"name": "a", "pose": [2, 2]}]}'
    )
    _bad(run_cli("validate", path), "NaN is not allowed")


@pytest.mark.parametrize("name", ["[/nope]", "[/]", "[bold red]x[/bold", "[link=x]y"])
def test_rich_markup_in_names_is_printed_literally(tmp_path, name):
    q = json.dumps(name)
    path = _write(
        tmp_path, "t.yaml", f"name: {q}\nobjects: [{{name: {q}, pose: [1, 1]}}]\ngoals: [{{name: {q}, pose: [2, 2]}}]\n"
    )
    result = run_cli("validate", path)
    assert result.exit_code == 0, result.output
    assert result.output.count(name) >= 3  # title, object and goal column


def test_rich_markup_in_names_survives_plan(tmp_path):
    path = _write(
        tmp_path,
        "t.yaml",
        "name: '[/nope]'\nobjects: [{name: '[/]', pose: [1, 1]}]\ngoals: [{name: '[/]', pose: [2, 2]}]\n"
        "planner: {method: relopush-b, budget: 20}\n",
    )
    result = run_cli("plan", path)
    assert result.exit_code == 0 and "Traceback" not in result.output, result.output


def test_rich_markup_in_relopush_names(tmp_path):
    path = _write(tmp_path, "r.txt", RELOPUSH.replace("b1", "[/b1]"))
    result = run_cli("validate", f"{path}#0")
    assert result.exit_code == 0 and "[/b1]" in result.output, result.output


def test_file_name_over_255_bytes(tmp_path):
    long = tmp_path / ("x" * 300 + ".yaml")
    _bad(run_cli("validate", long), "file name too long")
    _bad(run_cli("verify", EXAMPLES / "tasks" / "three_blocks.yaml", tmp_path / ("p" * 300 + ".json")), "too long")


@pytest.mark.parametrize("index", ["²", "٣", "３", "1_0", "-1", "+1", " 1"])
def test_only_ascii_digits_select_an_entry(tmp_path, index):
    path = _write(tmp_path, "r.txt", "\n".join([RELOPUSH] * 4))
    _bad(run_cli("validate", f"{path}#{index}"), "0-based entry index")


def test_empty_relopush_file_says_it_is_empty(tmp_path):
    path = _write(tmp_path, "empty.txt", "\n\n")
    text = _bad(run_cli("validate", path), "is empty")
    assert "to -1" not in text  # the old message said "N from 0 to -1"
    _bad(run_cli("import-relopush", path, "--all", "-o", tmp_path / "out"), "is empty")


def test_relopush_numbers_are_decimal(tmp_path):
    path = _write(tmp_path, "r.txt", RELOPUSH.replace("1.0,2.6", "1_0,2.6"))
    _bad(run_cli("validate", path), "mo[0]", "'1_0'")
    for bad in ("inf", "nan", "0x10", "1e999"):
        path = _write(tmp_path, "r.txt", RELOPUSH.replace("2.8,2.6", f"{bad},2.6"))
        _bad(run_cli("validate", path), "mo[1]")


def test_relopush_byte_order_mark_is_accepted(tmp_path):
    path = _write(tmp_path, "bom.txt", "\ufeff" + RELOPUSH + "\n")
    result = run_cli("validate", path)
    assert result.exit_code == 0, result.output


def test_relopush_huge_n_side_is_a_limit(tmp_path):
    path = _write(tmp_path, "r.txt", RELOPUSH.replace("0.0,4;b2", "0.0,3e7;b2"))
    t0 = time.monotonic()
    _bad(run_cli("validate", path), "mo[0].n_side", "max_polygon_vertices")
    assert time.monotonic() - t0 < 5


def test_polygon_with_200000_vertices_is_a_limit(tmp_path):
    import math

    n = 200_000
    verts = ", ".join(
        f"[{0.1 * math.cos(2 * math.pi * k / n):.6f}, {0.1 * math.sin(2 * math.pi * k / n):.6f}]" for k in range(n)
    )
    path = _write(tmp_path, "t.json", "")
    path.write_text(
        json.dumps(
            {
                "objects": [{"name": "a", "pose": [1, 1], "shape": {"vertices": json.loads(f"[{verts}]")}}],
                "goals": [{"name": "a", "pose": [2, 2]}],
            }
        )
    )
    t0 = time.monotonic()
    text = _bad(run_cli("validate", path))
    assert "max_nodes" in text or "max_polygon_vertices" in text, text
    assert time.monotonic() - t0 < 10
    with limits.override(max_nodes=10**7):  # then the vertex limit, with the field
        _bad(run_cli("validate", path), "objects[0].shape", "max_polygon_vertices")
    assert time.monotonic() - t0 < 20


@pytest.mark.parametrize(
    "text",
    [
        '{"objects": [{"name": "a", "pose": [1, 1]},], "goals": [{"name": "a", "pose": [2, 2]}]}',
        "{'objects': [{'name': 'a', 'pose': [1, 1]}], 'goals': [{'name': 'a', 'pose': [2, 2]}]}",
        "objects: [{name: a, pose: [1, 1]}]\ngoals: [{name: a, pose: [2, 2]}]\n",
        '{"objects": [{"name": "a", "pose": [1, 1]}], "goals": [{"name": "a", "pose": [2, 2]}]} # c',
    ],
    ids=["trailing-comma", "single-quotes", "yaml", "comment"],
)
def test_json_file_must_be_strict_json(tmp_path, text):
    path = _write(tmp_path, "t.json", text)
    _bad(run_cli("validate", path), str(path), "not valid JSON")


def test_json_duplicate_keys_are_refused(tmp_path):
    path = _write(
        tmp_path,
        "t.json",
        '{"objects": [{"name": "a", "name": "b", "pose": [1, 1]}], "goals": [{"name": "a", "pose": [2, 2]}]}',
    )
    _bad(run_cli("validate", path), "duplicate key 'name'")


def test_json_errors_keep_their_line_numbers(tmp_path):
    path = _write(
        tmp_path,
        "t.json",
        '{"objects": [\n  {"name": "a", "pose": [1, 1], "mass": -1}\n], "goals": [{"name": "a", "pose": [2, 2]}]}',
    )
    _bad(run_cli("validate", path), f"{path}:2: objects[0].mass")


def test_strict_json_still_loads(tmp_path):
    path = _write(
        tmp_path,
        "t.json",
        '\ufeff{"objects": [{"name": "a", "pose": [1, 1]}], "goals": [{"name": "a", "pose": [2, 2]}]}',
    )
    assert run_cli("validate", path).exit_code == 0


@pytest.mark.parametrize("version", ["1.0", "true", "'1'"])
def test_version_must_be_the_integer_1(tmp_path, version):
    path = _write(tmp_path, "t.yaml", f"version: {version}\n" + SIMPLE)
    _bad(run_cli("validate", path), "version")


def _alias_bomb(levels: int = 9, width: int = 9) -> str:
    lines = [f"a0: &a0 [{', '.join(['x'] * width)}]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("where", ["objects", "unknown"])
def test_yaml_alias_bomb_is_refused_quickly(tmp_path, where):
    bomb = _alias_bomb()
    under_objects = bomb + "objects: *a9\n"
    text = under_objects if where == "objects" else SIMPLE + "unknown:\n" + textwrap.indent(bomb, "  ")
    path = _write(tmp_path, "bomb.yaml", text)
    t0 = time.monotonic()
    _bad(run_cli("validate", path), "max_nodes")
    assert time.monotonic() - t0 < 5


def test_many_aliases_are_a_limit(tmp_path):
    text = "x: &x 1\nl: [" + ", ".join(["*x"] * 500) + "]\n" + SIMPLE
    path = _write(tmp_path, "a.yaml", text)
    _bad(run_cli("validate", path), "yaml_max_aliases")


def test_recursive_alias_is_refused(tmp_path):
    path = _write(tmp_path, "r.yaml", "a: &a [1, *a]\n" + SIMPLE)
    _bad(run_cli("validate", path), "recursive")


def test_a_few_aliases_still_work(tmp_path):
    text = "shape: &s 0.2\nobjects: [{name: a, pose: [1, 1], shape: *s}, {name: b, pose: [3, 3], shape: *s}]\ngoals: [{name: a, pose: [2, 2]}, {name: b, pose: [1, 4]}]\n"
    path = _write(tmp_path, "ok.yaml", text.replace("shape: &s 0.2\n", "x-shape: &s 0.2\n"))
    result = run_cli("validate", path)
    assert result.exit_code == 2 and "x-shape" in result.output  # unknown field, named
    path = _write(
        tmp_path,
        "ok.yaml",
        "objects: [{name: a, pose: [1, 1], shape: &s 0.2}, {name: b, pose: [3, 3], shape: *s}]\ngoals: [{name: a, pose: [2, 2]}, {name: b, pose: [1, 4]}]\n",
    )
    assert run_cli("validate", path).exit_code == 0


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_deep_nesting_is_a_limit(tmp_path, suffix):
    prefix = '{"objects": ' if suffix == ".json" else "objects: "
    path = _write(tmp_path, "d" + suffix, prefix + "[" * 100_000 + "]" * 100_000 + ("}" if suffix == ".json" else ""))
    _bad(run_cli("validate", path), "max_depth")


def test_too_many_objects_is_a_limit(tmp_path):
    with limits.override(max_objects=10):
        objects = ", ".join(
            f"{{name: o{i}, pose: [{0.3 + 0.3 * (i % 10)}, {0.3 + 0.3 * (i // 10)}]}}" for i in range(11)
        )
        path = _write(tmp_path, "m.yaml", f"objects: [{objects}]\ngoals: [{objects}]\n")
        _bad(run_cli("validate", path), "objects", "max_objects")


def test_file_size_is_a_limit(tmp_path):
    path = _write(tmp_path, "big.yaml", SIMPLE + "#" * 5000 + "\n")
    with limits.override(max_file_bytes=1000):
        _bad(run_cli("validate", path), "max_file_bytes")


def test_fifo_is_not_read(tmp_path):
    fifo = tmp_path / "x.yaml"
    os.mkfifo(fifo)
    # in a subprocess: a regression would block forever
    done = subprocess.run(
        [str(Path(sys.executable).with_name("relotamp")), "validate", str(fifo)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "FIFO" in done.stderr + done.stdout and "Traceback" not in done.stderr
    _bad(run_cli("verify", EXAMPLES / "tasks" / "three_blocks.yaml", fifo), "FIFO")


def test_directory_is_not_read(tmp_path):
    (tmp_path / "d.yaml").mkdir()
    _bad(run_cli("validate", tmp_path / "d.yaml"), "directory")


def test_limits_can_be_raised_by_environment(tmp_path, monkeypatch):
    path = _write(tmp_path, "t.yaml", "workspace: {width: 2000, height: 5}\n" + SIMPLE)
    _bad(run_cli("validate", path), "max_room_size")
    monkeypatch.setenv("RELOTAMP_LIMITS", "max_room_size=5000")
    assert run_cli("validate", path).exit_code == 0
    monkeypatch.setenv("RELOTAMP_LIMITS", "max_rooom_size=5000")
    _bad(run_cli("validate", path), "RELOTAMP_LIMITS", "max_rooom_size")


def test_parse_limits():
    lim = limits.parse_limits("max_objects=7, max_room_size=12.5")
    assert lim.max_objects == 7 and isinstance(lim.max_objects, int) and lim.max_room_size == 12.5
    for bad in ("max_objects=1.5", "max_objects=-1", "max_objects=inf", "nope=1", "max_objects"):
        with pytest.raises(Exception, match="RELOTAMP_LIMITS"):
            limits.parse_limits(bad)


# ------------------------------------------------------------------------------- plans
@pytest.fixture(scope="module")
def plan_doc(tmp_path_factory):
    from relotamp.plan.io import plan_json
    from relotamp.planner.planner import plan_task
    from relotamp.task.loader import load_task

    task = load_task(EXAMPLES / "tasks" / "three_blocks.yaml")
    result = plan_task(task, method="relopush-b", budget=60)
    assert result.success
    return json.loads(plan_json(result.plan))


TASK = EXAMPLES / "tasks" / "three_blocks.yaml"


def test_verify_a_plan_with_a_1e7_m_piece(tmp_path, plan_doc):
    doc = copy.deepcopy(plan_doc)
    doc["actions"][0]["segments"][0]["pieces"][0]["length"] = 1e7
    path = _write(tmp_path, "p.json", json.dumps(doc))
    t0 = time.monotonic()
    _bad(run_cli("verify", TASK, path), "max_plan_samples")
    _bad(run_cli("export", path, "--trajectory", tmp_path / "t.csv"), "max_plan_samples")
    assert time.monotonic() - t0 < 10 and not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("length", [1e308, 1.7e308, 5e307])
def test_verify_a_plan_with_a_piece_too_long_to_count(tmp_path, plan_doc, length):
    """Found by the long fuzz run: length / spacing overflows to inf (OverflowError)."""
    doc = copy.deepcopy(plan_doc)
    doc["actions"][0]["segments"][0]["pieces"][0]["length"] = length
    path = _write(tmp_path, "p.json", json.dumps(doc))
    _bad(run_cli("verify", TASK, path), "max_plan_samples")
    _bad(run_cli("export", path, "--trajectory", tmp_path / "t.csv"), "max_plan_samples")


def test_verify_a_plan_with_a_5000_digit_integer(tmp_path, plan_doc):
    text = json.dumps(plan_doc).replace('"seed": 0', '"seed": ' + "9" * 5000, 1)
    path = _write(tmp_path, "p.json", text)
    _bad(run_cli("verify", TASK, path), "5000 digits")


def test_verify_a_plan_nested_100000_deep(tmp_path):
    path = _write(tmp_path, "p.json", '{"version": 1, "x": ' + "[" * 100_000 + "]" * 100_000 + "}")
    _bad(run_cli("verify", TASK, path), "max_depth")
    _bad(run_cli("export", path, "--trajectory", tmp_path / "t.csv"), "max_depth")


def test_plan_version_true_is_refused(tmp_path, plan_doc):
    doc = dict(plan_doc, version=True)
    path = _write(tmp_path, "p.json", json.dumps(doc))
    _bad(run_cli("verify", TASK, path), "version")


def test_plan_with_200000_pieces_is_a_limit(tmp_path, plan_doc):
    doc = copy.deepcopy(plan_doc)
    doc["actions"][0]["segments"][0]["pieces"] = [{"curvature": 0.0, "gear": 1, "length": 1e-6}] * 200_000
    path = _write(tmp_path, "p.json", json.dumps(doc))
    t0 = time.monotonic()
    _bad(run_cli("verify", TASK, path), "max_plan_pieces")
    assert time.monotonic() - t0 < 10


# ----------------------------------------------------------------------------- outputs
def _not_a_folder(tmp_path: Path) -> Path:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    return blocker / "sub"


def test_plan_output_into_an_unwritable_place_fails_before_planning(tmp_path):
    bad = _not_a_folder(tmp_path)
    for flag in ("-o", "--trajectory", "--html", "--records", "--profile"):
        t0 = time.monotonic()
        _bad(run_cli("plan", ROOM, flag, bad / "x.out"), flag, "cannot write")
        assert time.monotonic() - t0 < 5  # no planning happened


def test_plan_output_that_is_a_directory(tmp_path):
    _bad(run_cli("plan", ROOM, "-o", tmp_path, "--force"), "is a directory")


def test_plan_with_one_bad_output_writes_none(tmp_path):
    good = tmp_path / "plan.json"
    _bad(run_cli("plan", ROOM, "-o", good, "--trajectory", _not_a_folder(tmp_path) / "t.csv"), "--trajectory")
    assert not good.exists()


def test_plan_outputs_are_written_atomically(tmp_path):
    plan_file, traj = tmp_path / "plan.json", tmp_path / "t.csv"
    plan_file.write_text("old")
    result = run_cli("plan", ROOM, "-m", "relopush-b", "-o", plan_file, "--trajectory", traj)
    _bad(result, "exists; pass --force")
    assert plan_file.read_text() == "old" and not traj.exists()
    result = run_cli("plan", ROOM, "-m", "relopush-b", "-o", plan_file, "--trajectory", traj, "--force")
    assert result.exit_code == 0, result.output
    assert json.loads(plan_file.read_text())["version"] == 1 and traj.read_text().startswith("s,x,y")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json", "t.csv"]  # no temporary files left
    # ordinary new files (0666 less the umask), not the temporary file's private 0600
    umask = os.umask(0o022)
    os.umask(umask)
    assert {p.stat().st_mode & 0o777 for p in (plan_file, traj)} == {0o666 & ~umask}


def test_same_file_for_two_outputs_is_refused(tmp_path):
    _bad(run_cli("plan", ROOM, "-o", tmp_path / "a", "--trajectory", tmp_path / "a"), "same file")


def test_export_import_and_bench_outputs_are_checked_first(tmp_path, plan_doc):
    plan_path = _write(tmp_path, "p.json", json.dumps(plan_doc))
    _bad(run_cli("export", plan_path, "--trajectory", tmp_path, "--force"), "is a directory")
    _bad(run_cli("export", plan_path, "--trajectory", _not_a_folder(tmp_path) / "t.csv"), "cannot write")
    txt = _write(tmp_path, "r.txt", RELOPUSH)
    _bad(run_cli("import-relopush", txt, "--all", "-o", tmp_path / "file"), "not a directory")
    _bad(run_cli("bench", "--quick", "--out", tmp_path / "file" / "b"), "--out", "cannot write")
    _bad(run_cli("bench-plan", str(txt), "--out", _not_a_folder(tmp_path) / "b.jsonl"), "--out", "cannot write")


def test_import_relopush_writes_all_or_none(tmp_path):
    txt = _write(tmp_path, "r.txt", "\n".join([RELOPUSH] * 3))
    out = tmp_path / "out"
    out.mkdir()
    (out / "r_001.yaml").write_text("mine")
    _bad(run_cli("import-relopush", txt, "--all", "-o", out), "exist")
    assert sorted(p.name for p in out.iterdir()) == ["r_001.yaml"] and (out / "r_001.yaml").read_text() == "mine"
    assert run_cli("import-relopush", txt, "--all", "-o", out, "--force").exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == ["r_000.yaml", "r_001.yaml", "r_002.yaml"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        _bad(run_cli("plan", ROOM, "-o", ro / "p.json"), "cannot write")
    finally:
        ro.chmod(0o700)


# ----------------------------------------------------------------------------- plugins
FAULTY = """
import numpy as np
from relotamp.hookspecs import hookimpl
from relotamp.interfaces import PrerelocationOptimizer, PrerelocationResult
from relotamp.interfaces.transit_planner import TransitPlanner, TransitResult
from relotamp.geometry.segments import PathPiece


class Boom(PrerelocationOptimizer):
    def solve(self, ctx, state, problem, deadline):
        raise RuntimeError("kaboom in solve")


class Outside(PrerelocationOptimizer):
    def solve(self, ctx, state, problem, deadline):
        return PrerelocationResult(True, o_pre=np.array([99.0, 1.0, 0.0]), departure_face=0,
                                   p1=(0, np.zeros(3)), p2=(0, np.zeros(3)), cost=1.0)


class NanTransit(TransitPlanner):
    def plan(self, query, deadline=None):
        return TransitResult(True, pieces=(PathPiece(float("nan"), 1, 1.0),), length=1.0)


from relotamp_dubins.primitive import DubinsPrimitive


class BadDubins(DubinsPrimitive):
    def shortest(self, *args, **kwargs):
        raise ValueError("no paths today")


@hookimpl
def relotamp_register_motion_primitives(registry):
    registry.add("bad-dubins", BadDubins)


@hookimpl
def relotamp_register_optimizers(registry):
    registry.add("boom", Boom)
    registry.add("outside", Outside)


@hookimpl
def relotamp_register_transit_planners(registry):
    registry.add("nan-transit", NanTransit)
"""


@pytest.fixture
def extra_plugin(tmp_path, monkeypatch):
    def install(name: str, code: str) -> None:
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(code))
        monkeypatch.syspath_prepend(str(tmp_path))
        monkeypatch.setenv("RELOTAMP_EXTRA_PLUGINS", name)
        monkeypatch.delenv("RELOTAMP_STRICT_PLUGINS", raising=False)
        sys.modules.pop(name, None)
        reset_default_plugins()

    yield install
    reset_default_plugins()
    for mod in [m for m in sys.modules if m.startswith("throwaway_")]:
        del sys.modules[mod]


def test_optimizer_raising_in_solve_is_named(extra_plugin, tmp_path):
    extra_plugin("throwaway_faulty", FAULTY)
    out = tmp_path / "p.json"
    result = run_cli("plan", ROOM, "-m", "relopush-b", "--optimizer", "boom", "-o", out)
    text = _bad(result, "optimizer 'boom'", "plugin 'throwaway_faulty'", "RuntimeError: kaboom in solve", code=1)
    assert "solve()" in text and not out.exists()
    debug = run_cli("--debug", "plan", ROOM, "-m", "relopush-b", "--optimizer", "boom")
    assert debug.exit_code == 1 and "Traceback" in debug.output and "kaboom" in debug.output


def test_primitive_raising_inside_the_sequencer_is_the_one_named(extra_plugin, tmp_path):
    extra_plugin("throwaway_faulty", FAULTY)
    task = tmp_path / "t.yaml"
    task.write_text(ROOM.read_text() + "\nplanner: {method: relopush-b, components: {primitive: bad-dubins}}\n")
    result = run_cli("plan", task)
    text = _bad(result, "motion primitive 'bad-dubins'", "throwaway_faulty", "ValueError: no paths today", code=1)
    assert "called from sequencer 'dfs'" in text


def test_optimizer_answer_outside_the_room_is_refused(extra_plugin):
    extra_plugin("throwaway_faulty", FAULTY)
    result = run_cli("plan", ROOM, "-m", "relopush-b", "--optimizer", "outside")
    _bad(result, "optimizer 'outside'", "invalid answer", "outside the room", code=1)


def test_transit_answer_with_nan_is_refused(extra_plugin):
    extra_plugin("throwaway_faulty", FAULTY)
    result = run_cli("plan", ROOM, "-m", "relopush-b", "--transit-planner", "nan-transit")
    _bad(result, "transit planner 'nan-transit'", "invalid answer", "finite", code=1)


@pytest.mark.parametrize("statement", ["import sys; sys.exit(3)", "raise KeyboardInterrupt", "raise SystemExit"])
def test_plugin_exiting_at_import_is_reported_and_skipped(extra_plugin, statement):
    extra_plugin("throwaway_exit", statement + "\n")
    result = run_cli("plugins")
    assert result.exit_code == 0, result.output
    assert "throwaway_exit" in result.output and "failed to load" in result.output
    assert "dubins" in result.output


def test_duplicate_plugin_name_exits_2(extra_plugin):
    code = """
    from relotamp.hookspecs import hookimpl

    class P:
        pass

    @hookimpl
    def relotamp_register_motion_primitives(registry):
        registry.add("dubins", P)
    """
    extra_plugin("throwaway_dup2", code)
    _bad(run_cli("plugins"), "registered twice")


def test_unexpected_error_is_a_message_not_a_traceback(monkeypatch):
    import relotamp.task.loader as loader

    def broken(*a, **k):
        raise ZeroDivisionError("sabotage")

    monkeypatch.setattr(loader, "load_task", broken)
    _bad(run_cli("verify", TASK, TASK), "internal error", "ZeroDivisionError", "--debug", code=1)


# ------------------------------------------------------------------------------ clocks
def test_cpu_budget_clock_gives_the_same_plan(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert run_cli("plan", ROOM, "-m", "relopush-b", "-o", a).exit_code == 0
    assert run_cli("plan", ROOM, "-m", "relopush-b", "--budget-clock", "cpu", "-o", b).exit_code == 0
    assert json.loads(a.read_text())["actions"] == json.loads(b.read_text())["actions"]
    _bad(run_cli("plan", ROOM, "--budget-clock", "sundial"), "--budget-clock")
    _bad(run_cli("plan", ROOM, "--budget", "inf"), "--budget")


def test_bench_plan_takes_the_budget_clock(tmp_path):
    out = tmp_path / "b.jsonl"
    result = run_cli("bench-plan", str(ROOM), "--methods", "relopush-b", "--budget-clock", "cpu", "--out", out)
    assert result.exit_code == 0, result.output
    (record,) = [json.loads(line) for line in out.read_text().splitlines()]
    assert record["budget_clock"] == "cpu" and record["status"] == "success"
    _bad(run_cli("bench-plan", str(ROOM), "--budget-clock", "sundial"), "--budget-clock")


def test_cpu_budget_clock_does_not_count_waiting():
    from relotamp.planner.planner import build_context
    from relotamp.task.loader import load_task

    task = load_task(ROOM)
    cpu = build_context(task, method="relopush-b", budget=0.2, budget_clock="cpu")
    wall = build_context(task, method="relopush-b", budget=0.2)
    time.sleep(0.4)  # wall time passes, hardly any CPU time
    assert wall.expired() and not cpu.expired() and cpu.time_left() > 0.1
    deadline = cpu.component_deadline()
    assert float(deadline) > time.monotonic() and not clock.passed(deadline)


def test_deadline_for_components():
    from relotamp import clock

    assert clock.for_components(clock.WALL, 123.0) == 123.0 and type(clock.for_components(clock.WALL, 1.0)) is float
    target = time.process_time() + 5.0
    d = clock.for_components(clock.CPU, target)
    assert isinstance(d, float) and abs(float(d) - (time.monotonic() + 5.0)) < 0.5
    assert 4.0 < clock.time_left(d) <= 5.0 and not clock.passed(d)
    assert clock.passed(clock.for_components(clock.CPU, time.process_time() - 1))
    assert clock.passed(time.monotonic() - 1) and not clock.passed(None)


# ------------------------------------------------------------------------------ scaling
def test_overlapping_pairs_match_the_pairwise_test():
    import numpy as np

    from relotamp.geometry import ConvexPolygon, polygons_overlap
    from relotamp.task.checks import _padded, overlapping_pairs

    rng = np.random.default_rng(7)
    shapes = [
        ConvexPolygon.square(0.15),
        ConvexPolygon.from_vertices([(0.1, 0), (0, 0.1), (-0.1, 0), (0, -0.12), (0.05, -0.08)]),
    ]
    for _ in range(5):
        n = 150
        verts = [shapes[k % 2].at(np.array([*rng.uniform(0, 3, 2), rng.uniform(-3, 3)])) for k in range(n)]
        verts.append(verts[3].copy())  # an exact duplicate
        verts.append(verts[4] + np.array([0.15, 0.0]))  # touching, not overlapping
        full = np.array([[bool(polygons_overlap(p[None], q[None])[0, 0]) for q in verts] for p in verts])
        expected = [(i, j) for i in range(len(verts)) for j in range(i + 1, len(verts)) if full[i, j]]
        assert overlapping_pairs(verts) == expected
        assert len(_padded(verts)) == len(verts)


def _grid_task(n: int, overlap: bool = False) -> dict:
    side = int(n**0.5) + 1
    pitch = 0.05 if overlap else 2.0
    objects = [{"name": f"o{i}", "pose": [1 + (i % side) * pitch, 1 + (i // side) * pitch, 0]} for i in range(n)]
    goals = [{"name": f"o{i}", "pose": [1.8 + (i % side) * 2.0, 1.8 + (i // side) * 2.0, 0]} for i in range(n)]
    return {
        "workspace": {"width": 100, "height": 100},
        "robot": {"start": [0.5, 0.3, 0]},
        "objects": objects,
        "goals": goals,
    }


def test_2000_objects_validate_in_under_2_s_cpu(tmp_path):
    import math

    from relotamp.task.loader import load_task

    doc = _grid_task(2000)
    hexagon = [[0.08 * math.cos(math.pi / 3 * k), 0.08 * math.sin(math.pi / 3 * k)] for k in range(6)]
    for o in doc["objects"][1::2]:  # mixed vertex counts: the case that was checked pair by pair
        o["shape"] = {"vertices": hexagon}
    path = _write(tmp_path, "n2000.json", json.dumps(doc))
    c0 = time.process_time()
    task = load_task(path)
    assert len(task.objects) == 2000
    assert time.process_time() - c0 < 2.0  # CPU: the machine may be busy


def test_overlap_errors_are_capped(tmp_path):
    path = _write(tmp_path, "o.json", json.dumps(_grid_task(400, overlap=True)))
    t0 = time.process_time()
    text = _bad(run_cli("validate", path), "objects overlap", "more overlapping pairs")
    assert time.process_time() - t0 < 5
    assert text.count("objects overlap") <= limits.current().max_reported_issues
    assert len(text.splitlines()) < 60
