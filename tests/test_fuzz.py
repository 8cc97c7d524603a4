"""Fuzzing the readers (issue 18): task files (YAML, JSON, ReloPush lines) and plan files,
made by mutating valid ones, must meet the input contract through the real CLI:

* `validate` exits 0 or 2 (`verify` 0, 1 or 2), never with a traceback or an "internal
  error";
* an exit 2 names the file (and a field or line where one applies);
* every example is answered in bounded time.

Profiles: by default a few hundred examples in all (part of the normal suite, well under a
minute); `RELOTAMP_FUZZ=long` runs FUZZ_LONG_EXAMPLES per test (5000, 20 000 in all), e.g.

    RELOTAMP_FUZZ=long .venv/bin/pytest -q tests/test_fuzz.py

`RELOTAMP_FUZZ_EXAMPLES=N` sets the examples per test directly.  The malformed variants in
tests/data/malformed/corpus are replayed on every run (`test_corpus`); `RELOTAMP_FUZZ_SAVE=DIR`
saves every example that exits 2 there (how the corpus was made).
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import time
from pathlib import Path

import pytest
from cli_helpers import run_cli
from conftest import DATA, EXAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ruamel.yaml import YAML

FUZZ_LONG_EXAMPLES = 5000
PROFILE = os.environ.get("RELOTAMP_FUZZ", "default")
EXAMPLES_PER_TEST = int(os.environ.get("RELOTAMP_FUZZ_EXAMPLES", FUZZ_LONG_EXAMPLES if PROFILE == "long" else 60))
#: seconds one example may take (the slowest legitimate one, a 2000-object check, is < 2 s)
TIME_LIMIT = 10.0
CORPUS = DATA / "malformed" / "corpus"
SAVE = os.environ.get("RELOTAMP_FUZZ_SAVE")

FUZZ = settings(
    max_examples=EXAMPLES_PER_TEST,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
    database=None,
    derandomize=PROFILE != "long",
)

SEED_TASKS = sorted((DATA / "rooms").glob("*.yaml")) + sorted((EXAMPLES / "tasks").glob("*.yaml"))
SEED_TEXTS = [p.read_text(encoding="utf-8") for p in SEED_TASKS] + [
    p.read_text(encoding="utf-8") for p in sorted((DATA / "malformed").glob("*.yaml"))
]
SEED_DOCS = [YAML(typ="safe").load(p.read_text(encoding="utf-8")) for p in SEED_TASKS]
RELOPUSH_LINES = (
    (
        Path(__file__).resolve().parents[1]
        / "relotamp/bench/scenario_data/reference/boss_instances/ReloPush-BOSS_8_objects.txt"
    )
    .read_text(encoding="utf-8")
    .splitlines()[:5]
)
PLAN_TASK = DATA / "rooms" / "needs_prerelocation.yaml"
PLAN_DOC = json.loads((DATA / "plans" / "old_needs_prerelocation.json").read_text(encoding="utf-8"))

#: values a hostile user types where a number, a name or a section goes
HOSTILE_TOKENS = [
    ".inf", "-.inf", ".nan", "1e308", "-1e308", "1e-300", "0", "-0.0", "-1", "1_0", "0x10", "0o7",
    "99999999999999999999999999999999", "9" * 5000, "true", "null", "~", "''", '""', "[]", "{}",
    "[/]", "[bold]x[/bold", "'[/nope]'", "*undefined", "&a 1", "!!python/object:os.system", "1e6",
    "\t", "\u00b2", "\u0663", "90 deg", "1e400 deg", "nan deg", "-", ":", "#", "\ufeff",
]  # fmt: skip
HOSTILE_VALUES = [
    float("inf"), float("-inf"), float("nan"), 1e308, 1e-300, -1, 0, 10**30, True, None, "", "[/]",
    "x" * 300, [], {}, [[[[[]]]]], "1e999 deg", [1.0, float("nan")], {"square": float("inf")},
]  # fmt: skip


def _allowed(kind: str) -> set[int]:
    return {0, 1, 2} if kind == "plan" else {0, 2}


def _check_contract(result, path: Path, kind: str, elapsed: tuple[float, float]) -> None:
    """`elapsed`: (CPU, wall) seconds of the example (CPU is what is bounded; wall only
    loosely, the machine may be busy)."""
    text = result.output
    assert result.exit_code in _allowed(kind), f"exit {result.exit_code} for {path}:\n{text[-2000:]}"
    assert "Traceback" not in text and "internal error" not in text, text[-2000:]
    cpu, wall = elapsed
    assert cpu < TIME_LIMIT and wall < 6 * TIME_LIMIT, f"{path} took {cpu:.1f} s CPU, {wall:.1f} s wall"
    if result.exit_code == 2:
        assert path.name in text or "RELOTAMP_LIMITS" in text, text[-2000:]


def _save(data: bytes, suffix: str) -> None:
    if SAVE and len(data) <= 65536:  # the corpus keeps small files
        folder = Path(SAVE)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{hashlib.sha1(data).hexdigest()[:12]}{suffix}").write_bytes(data)


def _run(tmp_path: Path, data: bytes, suffix: str, kind: str = "task") -> None:
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(data)
    t0, c0 = time.monotonic(), time.process_time()
    if kind == "plan":
        result = run_cli("verify", PLAN_TASK, path)
    else:
        result = run_cli("validate", path if suffix != ".txt" else f"{path}#0")
    _check_contract(result, path, kind, (time.process_time() - c0, time.monotonic() - t0))
    if result.exit_code == 2:
        _save(data, suffix if kind != "plan" else ".plan.json")


# ------------------------------------------------------------------------- strategies
@st.composite
def text_mutations(draw, seeds: list[str]) -> bytes:
    """A seed text with a few edits: a token replaced by a hostile one, bytes inserted,
    deleted or flipped, lines duplicated or dropped, the end cut off."""
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["token", "insert", "delete", "line", "truncate", "bytes"]))
        n = max(len(text), 1)
        i = draw(st.integers(0, n - 1))
        if op == "token":
            j = min(n, i + draw(st.integers(1, 12)))
            text = text[:i] + draw(st.sampled_from(HOSTILE_TOKENS)) + text[j:]
        elif op == "insert":
            text = text[:i] + draw(st.text(min_size=1, max_size=8)) + text[i:]
        elif op == "delete":
            text = text[:i] + text[i + draw(st.integers(1, 20)) :]
        elif op == "line":
            lines = text.splitlines(keepends=True) or [""]
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(k, lines[k]) if draw(st.booleans()) else lines.pop(k)
            text = "".join(lines)
        elif op == "truncate":
            text = text[:i]
        else:
            raw = bytearray(text.encode("utf-8", "surrogatepass"))
            if raw:
                raw[min(i, len(raw) - 1)] = draw(st.integers(0, 255))
            return bytes(raw)
    return text.encode("utf-8", "surrogatepass")


def _paths(node, prefix=()):
    """Every path into a document (iterative; the mutations nest values into values)."""
    stack = [(node, prefix)]
    while stack:
        node, prefix = stack.pop()
        yield prefix
        if isinstance(node, dict):
            stack.extend((v, (*prefix, k)) for k, v in reversed(list(node.items())))
        elif isinstance(node, list):
            stack.extend((v, (*prefix, i)) for i, v in reversed(list(enumerate(node))))


def _hostile(draw, extra=()) -> object:
    """A fresh copy of a hostile value (the shared ones must never be mutated in place)."""
    return copy.deepcopy(draw(st.sampled_from(HOSTILE_VALUES + list(extra))))


@st.composite
def doc_mutations(draw) -> dict:
    """A valid seed document with fields replaced by hostile values, deleted, added or
    multiplied (structure-aware: reaches the model's checks, not only the parser)."""
    doc = json.loads(json.dumps(draw(st.sampled_from(SEED_DOCS))))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for part in path[:-1]:
            parent = parent[part]
        op = draw(st.sampled_from(["set", "set", "delete", "add", "grow"]))
        key = path[-1]
        if op == "set":
            parent[key] = _hostile(draw, [draw(st.floats(allow_nan=True)), draw(st.text(max_size=5))])
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "version", "shape", "mass", "orientations", "name"]))] = _hostile(
                draw
            )
        elif op == "grow" and isinstance(parent.get(key) if isinstance(parent, dict) else None, list):
            parent[key] = parent[key] * draw(st.integers(2, 50))
    return doc


def _yaml_text(doc) -> str:
    import io

    buf = io.StringIO()
    y = YAML(typ="safe", pure=True)
    y.allow_unicode = True
    y.dump(doc, buf)
    return buf.getvalue()


@st.composite
def relopush_lines(draw) -> bytes:
    line = draw(st.sampled_from(RELOPUSH_LINES))
    fields = line.replace("!", "\x00!\x00").replace(";", "\x00;\x00").replace(",", "\x00,\x00").split("\x00")
    for _ in range(draw(st.integers(1, 4))):
        k = draw(st.integers(0, len(fields) - 1))
        op = draw(st.sampled_from(["token", "token", "drop", "dup", "text"]))
        if op == "token":
            fields[k] = draw(st.sampled_from(HOSTILE_TOKENS + ["3e7", "2", "4.5", "1e3", "mo", "goal:"]))
        elif op == "drop":
            fields.pop(k)
        elif op == "dup":
            fields.insert(k, fields[k])
        else:
            fields[k] = draw(st.text(max_size=6))
        if not fields:
            fields = [""]
    text = "".join(fields)
    prefix = draw(st.sampled_from(["", "\ufeff", "\n", "  "]))
    return (prefix + text + draw(st.sampled_from(["", "\n", "\r\n"]))).encode("utf-8", "surrogatepass")


@st.composite
def plan_mutations(draw) -> bytes:
    doc = json.loads(json.dumps(PLAN_DOC))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent = doc
        for part in path[:-1]:
            parent = parent[part]
        key = path[-1]
        op = draw(st.sampled_from(["set", "set", "delete", "grow"]))
        if op == "set":
            parent[key] = _hostile(draw, [1e7, -1e7, 3.0e5, draw(st.floats(allow_nan=False, allow_infinity=False))])
        elif op == "delete":
            del parent[key]
        elif isinstance(parent[key], list):
            parent[key] = parent[key] * draw(st.integers(2, 200))
    text = json.dumps(doc, allow_nan=True)
    if draw(st.booleans()):
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from([",", "'", "]", "}", "NaN", "1e999", "9" * 5000, ""])) + text[i:]
    return text.encode()


# ------------------------------------------------------------------------------ tests
@FUZZ
@given(data=text_mutations(SEED_TEXTS))
def test_fuzz_yaml_text(tmp_path, data):
    _run(tmp_path, data, ".yaml")


@FUZZ
@given(doc=doc_mutations(), as_json=st.booleans())
def test_fuzz_task_documents(tmp_path, doc, as_json):
    if as_json:
        _run(tmp_path, json.dumps(doc, allow_nan=True).encode(), ".json")
    else:
        _run(tmp_path, _yaml_text(doc).encode("utf-8", "surrogatepass"), ".yaml")


@FUZZ
@given(data=relopush_lines())
def test_fuzz_relopush_lines(tmp_path, data):
    _run(tmp_path, data, ".txt")


@FUZZ
@given(data=plan_mutations())
def test_fuzz_plans(tmp_path, data):
    _run(tmp_path, data, ".json", kind="plan")


CORPUS_FILES = sorted(p for p in CORPUS.glob("*") if p.is_file()) if CORPUS.is_dir() else []


@pytest.mark.parametrize("path", CORPUS_FILES, ids=[p.name for p in CORPUS_FILES])
def test_corpus(tmp_path, path):
    """Every saved malformed variant still exits 2 (plans: 1 or 2), cleanly and quickly."""
    kind = "plan" if path.name.endswith(".plan.json") else "task"
    suffix = ".json" if kind == "plan" else path.suffix
    data = path.read_bytes()
    target = tmp_path / f"corpus{suffix}"
    target.write_bytes(data)
    t0, c0 = time.monotonic(), time.process_time()
    result = (
        run_cli("verify", PLAN_TASK, target)
        if kind == "plan"
        else run_cli("validate", target if suffix != ".txt" else f"{target}#0")
    )
    _check_contract(result, target, kind, (time.process_time() - c0, time.monotonic() - t0))
    assert result.exit_code in ({1, 2} if kind == "plan" else {2}), result.output
