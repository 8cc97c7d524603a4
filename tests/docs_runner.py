"""Running the shell commands of README.md and docs/*.md, as a user would type them
(the convention is documented in docs/cli.md, "Commands in the docs are tested").

* Every ```console and ```bash block is runnable, unless the line before its fence (blank
  lines allowed) is `<!-- not run: REASON -->`.
* In a console block, `$ COMMAND` lines are commands (a trailing `\\` continues one); the
  lines after a command, up to the next `$`, are its documented output: each non-blank one
  must appear in what the command prints (stdout and stderr), in that order, whitespace
  runs counting as one space and `...` matching any text (a table's ruling lines, which
  follow the terminal's width, are not compared).  A command without documented
  output is checked only for its exit code.
* A command must exit 0, unless the next command is `echo $?`, whose output then shows
  (and checks) the exit code.
* In a bash block every line that is not a comment is a command, checked for exit 0.
* A block of any kind after `<!-- file: NAME -->` is written to NAME in the working
  directory when the commands reach it (a task file the next commands read).

The blocks of one file run in order in one fresh working directory that holds copies of
`examples/`, `schemas/` and `tests/data/` and a link `../shared` to the shared reference
data, so a command may use what an earlier one wrote and never writes into the checkout.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

NOT_RUN = re.compile(r"^<!--\s*not run:\s*(?P<reason>.+?)\s*-->\s*$")
FILE = re.compile(r"^<!--\s*file:\s*(?P<name>[^\s/][^\s]*)\s*-->\s*$")
FENCE = re.compile(r"^```(?P<info>[A-Za-z0-9_-]*)\s*$")
RUNNABLE = {"console", "bash"}
#: a table's ruling line (its width follows the terminal's), not checked
BOX_RULE = re.compile(r"[\u2500-\u257f ]+")


@dataclass
class Command:
    text: str
    line: int  # 1-based line of the command in the file
    expected: list[str] = field(default_factory=list)
    check_exit: bool = True


@dataclass
class Block:
    path: Path
    line: int  # the fence's line
    info: str
    body: list[str]
    skip_reason: str | None
    file: str | None = None  # write the body to this file instead of running it

    def commands(self) -> list[Command]:
        if self.file is not None:
            return []
        return _console_commands(self) if self.info == "console" else _bash_commands(self)


def blocks(path: Path) -> list[Block]:
    """Every fenced block of a Markdown file that is run (console, bash) or written (after
    a file marker), in order."""
    lines = path.read_text(encoding="utf-8").splitlines()
    found: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m or not m.group("info"):
            i += 1
            continue
        start, info = i, m.group("info")
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        before = lines[k] if k >= 0 else ""
        skip, file = NOT_RUN.match(before), FILE.match(before)
        body = lines[start + 1 : j]
        if file:
            found.append(Block(path, start + 1, info, body, None, file.group("name")))
        elif info in RUNNABLE:
            found.append(Block(path, start + 1, info, body, skip.group("reason") if skip else None))
        i = j + 1
    return found


def _joined(body: list[str], first: int) -> list[tuple[int, str]]:
    """Lines with `\\` continuations joined: (1-based line, text)."""
    out: list[tuple[int, str]] = []
    pending: tuple[int, str] | None = None
    for n, line in enumerate(body, start=first):
        pending = (n, line) if pending is None else (pending[0], pending[1] + " " + line.strip())
        if pending[1].rstrip().endswith("\\"):
            pending = (pending[0], pending[1].rstrip()[:-1].rstrip())
            continue
        out.append(pending)
        pending = None
    if pending is not None:
        out.append(pending)
    return out


def _console_commands(block: Block) -> list[Command]:
    commands: list[Command] = []
    for n, text in _joined(block.body, block.line + 1):
        if text.startswith("$ "):
            commands.append(Command(text[2:].strip(), n))
        elif commands:
            commands[-1].expected.append(text)
    for a, b in zip(commands, commands[1:], strict=False):
        if b.text == "echo $?":
            a.check_exit = False
    return commands


def _bash_commands(block: Block) -> list[Command]:
    return [
        Command(text.strip(), n)
        for n, text in _joined(block.body, block.line + 1)
        if text.strip() and not text.strip().startswith("#")
    ]


def _normal(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


def missing_lines(expected: list[str], output: str) -> list[str]:
    """The documented lines that do not appear, in order, in `output`."""
    got = [_normal(line) for line in output.splitlines()]
    missing, at = [], 0
    for want in (_normal(e) for e in expected):
        if not want or want == "..." or BOX_RULE.fullmatch(want):
            continue
        pattern = re.compile(".*".join(re.escape(part) for part in want.split("...")))
        for k in range(at, len(got)):
            if pattern.search(got[k]):
                at = k + 1
                break
        else:
            missing.append(want)
    return missing


def workdir(repo: Path, root: Path) -> Path:
    """A fresh working directory for one file's commands (see the module docstring)."""
    work = root / "work"
    work.mkdir(parents=True)
    for name in ("examples", "schemas"):
        shutil.copytree(repo / name, work / name)
    shutil.copytree(repo / "tests" / "data", work / "tests" / "data")
    shared = repo.parent / "shared"
    if shared.is_dir():
        (root / "shared").symlink_to(shared)
    return work


def environment() -> dict[str, str]:
    """The user's shell: `relotamp` and `python` of this interpreter's environment first."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.pop("RELOTAMP_DEBUG", None)
    env.setdefault("COLUMNS", "160")
    return env


class Session:
    """One file's commands, run in order: each in its own `bash -c` in the shared working
    directory; `echo $?` prints the previous command's exit code, as in a shell."""

    def __init__(self, cwd: Path, env: dict[str, str], timeout: float):
        self.cwd, self.env, self.timeout = cwd, env, timeout
        self.last = 0

    def write(self, block: Block) -> None:
        (self.cwd / block.file).write_text("\n".join(block.body) + "\n", encoding="utf-8")

    def run(self, command: Command) -> tuple[int, str]:
        if command.text == "echo $?":
            return 0, f"{self.last}\n"
        self.last, output = run(command, self.cwd, self.env, self.timeout)
        return self.last, output


def run(command: Command, cwd: Path, env: dict[str, str], timeout: float) -> tuple[int, str]:
    proc = subprocess.run(
        ["bash", "-c", command.text],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=timeout,
    )
    return proc.returncode, proc.stdout
