"""The docs cannot drift: every runnable shell command in README.md and docs/*.md runs, and
its documented output and exit code hold (the convention: tests/docs_runner.py and
docs/cli.md); the worked example of docs/python-api.md runs as a notebook would."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest
from conftest import REPO
from docs_runner import Session, blocks, environment, missing_lines, workdir

DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
#: the reference data the docs' ReloPush examples read (`../shared/reference/`); blocks that
#: use it are left out when a checkout has none beside it, as the data tests skip
SHARED = REPO.parent / "shared"
#: seconds one documented command may take (the docs use small budgets)
COMMAND_TIMEOUT = 180


def _label(path: Path) -> str:
    return str(path.relative_to(REPO))


#: files whose commands run at once (each file's in order, in its own folder)
PARALLEL_FILES = 2


def _run_file(doc: Path, root: Path) -> list[str]:
    """Run one file's blocks in order; the problems found (empty: as documented)."""
    runnable = [b for b in blocks(doc) if b.skip_reason is None]
    if not SHARED.is_dir():  # a clone without the shared reference data beside it
        runnable = [b for b in runnable if not any("../shared/" in c.text for c in b.commands())]
    session = Session(workdir(REPO, root), environment(), COMMAND_TIMEOUT)
    for block in runnable:
        if block.file is not None:
            session.write(block)
        for command in block.commands():
            where = f"{_label(doc)}:{command.line}: $ {command.text}"
            code, output = session.run(command)
            if command.check_exit and code != 0:
                return [f"{where}\nexited {code}:\n{output[-3000:]}"]
            missing = missing_lines(command.expected, output)
            if missing:
                return [f"{where}\ndocumented output not printed: {missing}\ngot:\n{output[-3000:]}"]
    return []


@pytest.fixture(scope="module")
def doc_results(tmp_path_factory) -> dict[Path, list[str]]:
    """Every file's commands, PARALLEL_FILES files at a time (the commands mostly wait for
    Python to start), so the docs test stays a few minutes on two cores."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(PARALLEL_FILES) as pool:
        futures = {doc: pool.submit(_run_file, doc, tmp_path_factory.mktemp(doc.stem)) for doc in DOCS}
        return {doc: f.result() for doc, f in futures.items()}


@pytest.mark.parametrize("doc", DOCS, ids=_label)
def test_documented_commands_run_as_documented(doc, doc_results):
    if not any(b.skip_reason is None for b in blocks(doc)):
        pytest.skip(f"{_label(doc)} has no runnable shell blocks")
    problems = doc_results[doc]
    assert not problems, problems[0]


def test_not_run_blocks_say_why():
    """A skipped block names its reason, and every file keeps at least one runnable block
    or says why none is."""
    for doc in DOCS:
        for block in blocks(doc):
            if block.skip_reason is not None:
                assert len(block.skip_reason) > 8, f"{_label(doc)}:{block.line}: give a reason to skip"


def test_the_runner_checks_output_in_order_with_ellipses():
    out = "alpha 1\nbeta   2  3\ngamma\n"
    assert missing_lines(["alpha ...", "beta 2 3"], out) == []
    assert missing_lines(["gamma", "alpha 1"], out) == ["alpha 1"]  # order matters
    assert missing_lines(["delta"], out) == ["delta"]


PYCON = re.compile(r"^```pycon\n(.*?)^```", re.S | re.M)


def test_python_api_notebook_example(tmp_path, monkeypatch):
    """docs/python-api.md's ```pycon blocks run in order in one namespace, like a notebook's
    cells, and print what the page shows (doctest, with ... for varying numbers)."""
    import shutil

    text = (REPO / "docs" / "python-api.md").read_text(encoding="utf-8")
    cells = PYCON.findall(text)
    assert len(cells) >= 3
    shutil.copytree(REPO / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    parser = doctest.DocTestParser()
    test = parser.get_doctest("\n".join(cells), {}, "python-api.md", str(REPO / "docs" / "python-api.md"), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
    assert (tmp_path / "three_blocks.png").is_file()


def test_readme_python_example_runs(tmp_path, monkeypatch):
    """README.md's ```python block (the five-line example) runs as written."""
    import shutil

    code = re.findall(r"^```python\n(.*?)^```", (REPO / "README.md").read_text(encoding="utf-8"), re.S | re.M)
    assert code, "README.md has no python example"
    shutil.copytree(REPO / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code[0], "README.md", "exec"), namespace)
    assert namespace["result"].success and (tmp_path / "three_blocks.png").is_file()
