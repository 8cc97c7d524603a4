"""The fast YAML reader (libyaml events, `relotamp.task.yaml_fast`) against ruamel, the
reference: whatever it accepts, ruamel reads to the same data (types included) with the
same line for every key and item; whatever ruamel refuses, it declines (so ruamel words
the error).  Checked on the fuzz suite's mutations, the malformed corpus and tricky
scalars; and the reason it exists: a 2000-object YAML task validates in under 2 s CPU,
with line numbers in its errors."""

from __future__ import annotations

import json
import math
import time

import pytest
from conftest import DATA, EXAMPLES
from hypothesis import given
from test_fuzz import FUZZ, HOSTILE_TOKENS, SEED_TEXTS, _paths, text_mutations
from test_hostile import _grid_task

from relotamp import limits
from relotamp.errors import TaskFileError
from relotamp.task import yaml_fast
from relotamp.task.loader import _line_of, load_task, parse_document, parse_document_ruamel


def _canon(node):
    """Data with each scalar's kind made explicit (True == 1 and 1.0 == 1 in Python;
    NaN != NaN)."""
    if isinstance(node, dict):
        return {json.dumps(_canon(k)): _canon(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_canon(v) for v in node]
    if isinstance(node, bool) or node is None:
        return ("bool-or-null", node)
    if isinstance(node, int):
        return ("int", int(node))
    if isinstance(node, float):
        return ("float", "nan" if math.isnan(node) else float(node))
    if isinstance(node, str):
        return ("str", str(node))
    return ("other", repr(node))


def _agrees(text: str) -> str:
    """'declined', 'refused by both' or 'same'; fails if the readers disagree."""
    try:
        fast = yaml_fast.load(text)
    except yaml_fast.Decline:
        return "declined"
    try:
        ref = parse_document_ruamel(text, "t.yaml")
    except TaskFileError as exc:
        pytest.fail(f"the fast reader accepted what ruamel refuses ({exc}):\n{text[:500]}")
    assert _canon(fast) == _canon(ref), text[:500]
    for path in _paths(ref):
        assert _line_of(fast, path) == _line_of(ref, path), (path, text[:500])
    return "same"


@given(text=text_mutations(SEED_TEXTS))
@FUZZ
def test_fast_reader_agrees_with_ruamel_on_mutated_task_files(text):
    try:
        text = text.decode("utf-8")
    except UnicodeDecodeError:
        return  # the loader refuses non-UTF-8 before any YAML reader sees it
    _agrees(text)


def test_fast_reader_agrees_with_ruamel_on_the_corpus_and_the_seeds():
    files = sorted((DATA / "malformed").rglob("*.yaml")) + sorted((DATA / "malformed").rglob("*.json"))
    files += sorted((DATA / "rooms").glob("*.yaml")) + sorted((EXAMPLES / "tasks").glob("*.yaml"))
    outcomes = {}
    for path in files:
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        outcomes[path.name] = _agrees(text)
    assert len(outcomes) > 100
    assert sum(o == "same" for o in outcomes.values()) > len(outcomes) / 2  # the fast path is the common one
    assert all(outcomes[p.name] == "same" for p in sorted((EXAMPLES / "tasks").glob("*.yaml")))


SCALARS = [
    *HOSTILE_TOKENS, "yes", "no", "on", "off", "y", "n", "Yes", "TRUE", "True", "false", "Null", "NULL",
    "1e3", "1E3", "1e+3", "-1e-3", "1.", ".5", "+.5", "0.", "-.inf", ".Inf", ".NaN", "0b101", "0o17", "017",
    "0x1f", "0xFF", "1_000", "1__0", "+1", "-0", "1:20", "1:20:30.5", "2001-12-14", "2001-12-14t21:59:43.10-05:00",
    "=", "<<", "'yes'", '"1"', "'1.0'", "'", "@x", "`x", "%x", "a: b", "a #c", "[1, 2]", "{a: 1}", "*x", "&x y",
    "!!str 1", "!!int '1'", "!x 1", "? a", "- a", "'a''b'", '"a\\tb"', "é", "日本", "\u00a0x", "x\u00a0",
]  # fmt: skip


@pytest.mark.parametrize("token", SCALARS)
def test_fast_reader_agrees_with_ruamel_on_tricky_scalars(token):
    for text in (f"k: {token}\n", f"- {token}\n- 2\n", f"{{k: {token}, j: 2}}\n", f"[{token}]\n", f"{token}: 1\n"):
        _agrees(text)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("%YAML 1.1\n---\nk: yes\n", "a directive changes the scalar rules"),
        ("a: 1\n---\nb: 2\n", "several documents (ruamel refuses them)"),
        ("k: !!float 1\n", "an explicit tag"),
        ("base: &b {x: 1}\nk:\n  <<: *b\n", "a merge key"),
        ("k: 2001-12-14\n", "a timestamp"),
        ("? [a, b]\n: 1\n", "a key that is not a scalar"),
        ("a: 1\na: 2\n", "a duplicate key (ruamel refuses it)"),
        ("a: &x [1, *x]\n", "an alias inside its own anchor"),
        ("a: *nothing\n", "an undefined alias"),
        ("k: 'a\n  b'\n", "a multi-line scalar"),
        ('k: "a\\x41"\n', "a backslash"),
        ("k: [1,\n", "a syntax error (ruamel words it)"),
    ],
)
def test_fast_reader_declines(text, why):
    with pytest.raises(yaml_fast.Decline):
        yaml_fast.load(text)
    _agrees(text)  # and so ruamel decides


def test_limits_are_left_to_ruamel():
    """Near a limit the fast reader declines, so the limit's message is ruamel's."""
    many = "a: &a [1, 2]\nb: [" + ", ".join(["*a"] * 150) + "]\n"
    with pytest.raises(TaskFileError, match="yaml_max_aliases"):
        parse_document(many, "t.yaml")
    deep = "k: " + "[" * 70 + "]" * 70 + "\n"
    with pytest.raises(TaskFileError, match="max_depth"):
        parse_document(deep, "t.yaml")
    with limits.override(max_nodes=50), pytest.raises(TaskFileError, match="max_nodes"):
        parse_document("k: [" + ", ".join(["1"] * 60) + "]\n", "t.yaml")
    ok = "a: &a [1, 2]\nb: [" + ", ".join(["*a"] * 10) + "]\n"
    assert _agrees(ok) == "same"


def _yaml_2000(tmp_path, overlap_at: int | None = None):
    doc = _grid_task(2000)
    hexagon = [
        [round(0.08 * math.cos(math.pi / 3 * k), 6), round(0.08 * math.sin(math.pi / 3 * k), 6)] for k in range(6)
    ]
    for o in doc["objects"][1::2]:
        o["shape"] = {"vertices": hexagon}
    if overlap_at is not None:
        doc["objects"][overlap_at]["pose"] = list(doc["objects"][overlap_at - 1]["pose"])
    lines = ["version: 1", "workspace: {width: 100, height: 100}", "robot: {start: [0.5, 0.3, 0]}", "objects:"]
    lines += ["  - " + json.dumps(o).replace('"', "") for o in doc["objects"]]
    lines += ["goals:"] + ["  - " + json.dumps(g).replace('"', "") for g in doc["goals"]]
    path = tmp_path / "n2000.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_2000_objects_validate_from_yaml_in_under_2_s_cpu(tmp_path):
    path = _yaml_2000(tmp_path)
    c0 = time.process_time()
    task = load_task(path)
    assert len(task.objects) == 2000
    assert time.process_time() - c0 < 2.0  # CPU: the machine may be busy (ruamel alone: 2-5 s)


def test_2000_objects_with_an_error_keep_its_line(tmp_path):
    path = _yaml_2000(tmp_path, overlap_at=1500)
    c0 = time.process_time()
    with pytest.raises(TaskFileError) as err:
        load_task(path)
    assert time.process_time() - c0 < 2.0
    text = str(err.value)
    assert "objects overlap" in text and "o1499" in text and "o1500" in text
    assert f"n2000.yaml:{5 + 1500}:" in text or f"n2000.yaml:{5 + 1499}:" in text, text


def _outcome(path):
    try:
        return load_task(path).model_dump_json()
    except Exception as exc:  # noqa: BLE001 - the message is what is compared
        return f"{type(exc).__name__}: {exc}"


def test_messages_are_those_of_ruamel_on_the_corpus(monkeypatch):
    """Every task file of the corpus gives the same task or the same error message, line
    numbers included, as when ruamel reads it alone."""
    from relotamp.task import loader

    files = sorted((DATA / "malformed").rglob("*.yaml")) + sorted((DATA / "malformed").rglob("*.json"))
    files += sorted((DATA / "rooms").glob("*.yaml")) + sorted((EXAMPLES / "tasks").glob("*.yaml"))
    fast = {p: _outcome(p) for p in files}
    monkeypatch.setattr(loader, "parse_document", loader.parse_document_ruamel)
    for p in files:
        assert _outcome(p) == fast[p], p
