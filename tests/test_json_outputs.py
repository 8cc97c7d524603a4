"""`--json`: one JSON document on stdout, valid against its committed schema under
schemas/, the human text on stderr; `relotamp schema` prints one document per call."""

from __future__ import annotations

import json

import jsonschema
import pytest
from cli_helpers import run_cli
from conftest import EXAMPLES, REPO

TASK = EXAMPLES / "tasks" / "three_blocks.yaml"
SCHEMAS = REPO / "schemas"


def _schema(name: str) -> dict:
    return json.loads((SCHEMAS / f"{name}.schema.json").read_text())


def _doc(result, schema: str) -> dict:
    """stdout is exactly one JSON document, and it matches the schema."""
    doc = json.loads(result.stdout)  # raises on a second document ("Extra data")
    jsonschema.validate(doc, _schema(schema))
    return doc


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    d = tmp_path_factory.mktemp("json")
    result = run_cli("plan", TASK, "--budget", "10", "-o", d / "plan.json", "--json")
    return d, result


def test_plan_json_is_one_valid_document_and_the_tables_go_to_stderr(planned):
    d, result = planned
    assert result.exit_code == 0, result.output
    doc = _doc(result, "plan-summary")
    assert doc["status"] == "verified" and doc["method"] == "relopush-b-v1" and doc["seed"] == 0
    assert doc["outputs"] == {"plan": str(d / "plan.json")} and doc["verification"]["ok"] is True
    plan = json.loads((d / "plan.json").read_text())
    assert doc["metrics"]["path_length"] == pytest.approx(plan["metrics"]["path_length"])
    assert doc["search"]["graph_builds"] == plan["metrics"]["search"]["graph_builds"]
    assert "verified plan" in result.stderr and "where the time goes" in result.stderr


def test_plan_json_when_no_plan_is_found(tmp_path):
    result = run_cli("plan", EXAMPLES / "tasks" / "three_blocks.yaml", "--budget", "0.05", "--no-output", "--json")
    assert result.exit_code == 1
    doc = _doc(result, "plan-summary")
    assert doc["status"] == "no_plan" and doc["metrics"] is None and doc["message"]


def test_verify_json_lists_the_violations(planned, tmp_path):
    d, _ = planned
    ok = run_cli("verify", TASK, d / "plan.json", "--json")
    assert ok.exit_code == 0
    doc = _doc(ok, "verify-result")
    assert doc["ok"] and doc["violations"] == [] and doc["summary"].startswith("OK:")
    plan = json.loads((d / "plan.json").read_text())
    plan["metrics"]["pushing_length"] += 1.0
    bad = tmp_path / "edited.json"
    bad.write_text(json.dumps(plan))
    rejected = run_cli("verify", TASK, bad, "--json")
    assert rejected.exit_code == 1
    doc = _doc(rejected, "verify-result")
    assert not doc["ok"] and doc["violations"][0]["rule"] == "metrics" and "metrics" in rejected.stderr


def test_validate_json(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("version: 1\nobjects: 3\n")
    result = run_cli("validate", TASK, broken, "--json")
    assert result.exit_code == 2
    doc = _doc(result, "validate-result")
    assert (doc["valid"], doc["invalid"]) == (1, 1)
    first, second = doc["tasks"]
    assert first["valid"] and first["n_objects"] == 3 and first["name"] == "three-blocks"
    assert not second["valid"] and "broken.yaml" in second["error"]


@pytest.mark.parametrize(
    "args, schema, key",
    [
        (["methods"], "methods", "methods"),
        (["plugins"], "plugins", "components"),
        (["scenarios"], "scenarios", "scenarios"),
    ],
)
def test_listings_as_json(args, schema, key):
    result = run_cli(*args, "--json")
    assert result.exit_code == 0, result.output
    doc = _doc(result, schema)
    assert doc[key]


def test_methods_json_matches_the_table():
    doc = json.loads(run_cli("methods", "--json").stdout)
    latest = {m["name"]: m for m in doc["methods"] if m["latest"]}
    assert latest["relopush-b"]["optimizer"] == "sampled-best" and latest["relopush-boss"]["id"].startswith(
        "relopush-boss-v"
    )
    assert all(m["name"] in run_cli("methods").output for m in latest.values())


def test_plugins_json_with_kind():
    doc = json.loads(run_cli("plugins", "--kind", "sequencer", "--json").stdout)
    assert {c["name"] for c in doc["components"]} >= {"greedy", "dfs", "plrs"}
    assert {c["kind"] for c in doc["components"]} == {"sequencer"}


def test_schema_prints_one_document_or_a_named_one():
    every = run_cli("schema")
    assert every.exit_code == 0
    doc = json.loads(every.stdout)
    assert {"task", "plan", "plan-summary", "verify-result", "validate-result"} <= set(doc)
    one = json.loads(run_cli("schema", "task").stdout)
    assert one == json.loads((SCHEMAS / "task.schema.json").read_text())
    unknown = run_cli("schema", "nosuch")
    assert unknown.exit_code == 2 and "unknown schema 'nosuch'" in unknown.stderr
