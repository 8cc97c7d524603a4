"""The committed JSON Schemas are current and describe the files users write."""

from __future__ import annotations

import json

import jsonschema
import pytest
from cli_helpers import run_cli
from conftest import DATA, EXAMPLES, REPO
from ruamel.yaml import YAML

SCHEMAS = REPO / "schemas"


def test_committed_schemas_are_current():
    result = run_cli("schema", "--check", "--dir", SCHEMAS)
    assert result.exit_code == 0, result.output


def test_stale_schema_is_detected(tmp_path):
    assert run_cli("schema", "--write", "--dir", tmp_path).exit_code == 0
    (tmp_path / "task.schema.json").write_text("{}")
    result = run_cli("schema", "--check", "--dir", tmp_path)
    assert result.exit_code == 1 and "stale" in result.output


def _task_schema():
    return json.loads((SCHEMAS / "task.schema.json").read_text())


@pytest.mark.parametrize("path", sorted((EXAMPLES / "tasks").glob("*.yaml")) + sorted((DATA / "rooms").glob("*.yaml")))
def test_example_tasks_match_the_schema(path):
    jsonschema.validate(YAML(typ="safe").load(path.read_text()), _task_schema())


def test_schema_rejects_unknown_fields():
    doc = YAML(typ="safe").load((DATA / "malformed" / "unknown_field.yaml").read_text())
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, _task_schema())
