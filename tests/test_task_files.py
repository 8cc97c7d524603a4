"""Task files: defaults, angles, loading, and a malformed-file suite with exact messages."""

from __future__ import annotations

import math

import pytest
from cli_helpers import run_cli
from conftest import DATA, EXAMPLES
from pydantic import ValidationError

from relotamp.errors import InputError, TaskFileError
from relotamp.task.loader import load_task
from relotamp.task.model import Task

MALFORMED = DATA / "malformed"


def test_minimal_task_takes_paper_defaults():
    task = Task.model_validate({"objects": [{"name": "b1", "pose": [1, 2]}], "goals": [{"name": "b1", "pose": [1, 3]}]})
    assert (task.workspace.width, task.workspace.height, task.workspace.resolution) == (4.0, 5.2, 0.1)
    assert task.robot.rho_push == pytest.approx(1.43)
    assert task.robot.rho_transit == pytest.approx(1.09)
    assert (task.robot.rear, task.robot.front, task.robot.width, task.robot.wheelbase) == (0.12, 0.375, 0.285, 0.29)
    assert task.objects[0].shape.square == 0.15 and task.objects[0].mass == 0.44
    assert task.resolved_assignment() == {"b1": "b1"}


def test_steering_limits_derive_turning_radii():
    task = Task.model_validate(
        {
            "robot": {"max_steer_push": 0.2, "max_steer_transit": "16.04 deg"},
            "objects": [{"name": "b1", "pose": [1, 2]}],
            "goals": [{"name": "g", "pose": [1, 3]}],
        }
    )
    assert task.robot.rho_push == pytest.approx(0.29 / math.tan(0.2))
    assert task.robot.rho_transit == pytest.approx(0.29 / math.tan(math.radians(16.04)))
    assert task.resolved_assignment() == {"b1": "g"}  # by order: no goal named b1


@pytest.mark.parametrize(
    "text,expected", [("90 deg", math.pi / 2), ("-45deg", -math.pi / 4), ("1.5 rad", 1.5), ("0.25", 0.25)]
)
def test_angle_strings(text, expected):
    task = Task.model_validate(
        {"objects": [{"name": "b1", "pose": [1, 2, text]}], "goals": [{"name": "b1", "pose": [1, 3]}]}
    )
    assert task.objects[0].pose.theta == pytest.approx(expected)


def test_task_is_frozen():
    task = load_task(EXAMPLES / "tasks" / "three_blocks.yaml")
    with pytest.raises(ValidationError, match="frozen"):
        task.name = "x"  # type: ignore[misc]


def test_example_task_loads():
    task = load_task(EXAMPLES / "tasks" / "three_blocks.yaml")
    assert [o.name for o in task.objects] == ["b1", "b2", "b3"]
    assert task.goal("g2").pose.theta == pytest.approx(math.pi / 2)


def test_json_and_yaml_give_the_same_task(tmp_path):
    import json

    task = load_task(EXAMPLES / "tasks" / "three_blocks.yaml")
    path = tmp_path / "t.json"
    path.write_text(json.dumps(task.model_dump(mode="json")))
    assert load_task(path) == task


# (file, field path expected in the message, words expected in the message, line or None)
CASES = [
    ("wrong_type.yaml", "objects[0].pose.y", "valid number", 2),
    ("unknown_field.yaml", "objects[0].colour", "unknown field", 2),
    ("non_bijective.yaml", "assignment", "not a bijection", 7),
    ("overlapping_objects.yaml", "objects[1].pose", "objects overlap at their start poses: 'b1' and 'b2'", 3),
    ("object_outside.yaml", "objects[0].pose", "not inside the 4.0 x 5.2 m workspace", 2),
    ("bad_angle.yaml", "objects[0].pose.theta", "cannot read angle 'ninety deg'", 2),
    ("negative_radius.yaml", "robot.push_turning_radius", "greater than 0", 2),
    ("duplicate_names.yaml", "objects[1].name", "name 'b1' is used more than once", 3),
    ("overlapping_goals.yaml", "goals[1].pose", "goals overlap: 'b1' and 'b2'", 6),
    ("bad_yaml.yaml", "", "not valid YAML/JSON", None),
    ("missing_goals.yaml", "goals", "required field is missing", None),
    ("nonconvex.yaml", "objects[0].shape", "not convex", 3),
    ("zero_width.json", "workspace.width", "greater than 0", 1),
    ("truncated.txt", "", "truncated line: missing section(s) assign", 1),
    ("truncated_fields.txt", "mo[1]", "expected 5 comma-separated fields, got 4", 1),
]


@pytest.mark.parametrize("name,path,words,line", CASES, ids=[c[0] for c in CASES])
def test_malformed_file_gives_specific_error(name, path, words, line):
    source = MALFORMED / name
    with pytest.raises(TaskFileError) as info:
        load_task(source)
    text = str(info.value)
    assert words in text
    assert str(source) in text
    if path:
        assert f" {path}:" in text
    if line is not None:
        assert f":{line}:" in text
    assert "errors.pydantic.dev" not in text


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_validate_cli_exit_2_without_traceback(name):
    result = run_cli("validate", MALFORMED / name)
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "invalid" in result.output


def test_validate_cli_summary_and_exit_0():
    result = run_cli("validate", EXAMPLES / "tasks" / "three_blocks.yaml")
    assert result.exit_code == 0, result.output
    for word in ("b1", "g3", "ρ_push 1.430", "relopush-b"):
        assert word in result.output


def test_validate_reports_each_file_and_fails_if_any_is_bad():
    result = run_cli("validate", EXAMPLES / "tasks" / "three_blocks.yaml", MALFORMED / "bad_angle.yaml")
    assert result.exit_code == 2
    assert "1 valid, 1 invalid" in result.output


def test_missing_file_is_an_input_error():
    result = run_cli("validate", "does/not/exist.yaml")
    assert result.exit_code == 2
    assert "no such file" in result.output


def test_unknown_suffix_is_named():
    with pytest.raises(InputError) as info:
        load_task(MALFORMED.parent / "nothing.xyz")
    assert "no such file" in str(info.value) or "unknown task file type" in str(info.value)
