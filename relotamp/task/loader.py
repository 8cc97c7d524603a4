"""Reading task files (YAML, JSON, or any format a task-loader plugin knows) into a `Task`.

Errors name the file, the line, the field path and the rule broken, without pydantic's
documentation links.  `FILE.txt#N` selects entry N (0-based) of a multi-task file.
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.error import MarkedYAMLError

from relotamp.errors import InputError, Issue, TaskFileError
from relotamp.task.checks import task_issues
from relotamp.task.model import Task
from relotamp.validation_messages import field_loc, issue_from_error

NATIVE_SUFFIXES = (".yaml", ".yml", ".json")


def _line_of(doc: Any, loc: tuple[Any, ...]) -> int | None:
    """1-based line of the deepest node of `loc` found in a ruamel document."""
    line = None
    node = doc
    for part in loc:
        try:
            if isinstance(node, CommentedMap) and part in node:
                line = node.lc.key(part)[0] + 1
                node = node[part]
            elif isinstance(node, CommentedSeq) and isinstance(part, int) and 0 <= part < len(node):
                line = node.lc.item(part)[0] + 1
                node = node[part]
            else:
                break
        except (AttributeError, KeyError, IndexError, TypeError):
            break
    return line


_MESSAGES = {
    "extra_forbidden": "unknown field (not part of task schema version 1; check the spelling)",
    "missing": "required field is missing",
}


def _pydantic_issue(err: dict[str, Any], doc: Any, base_line: int | None) -> Issue:
    line = _line_of(doc, field_loc(err["loc"])) if doc is not None else None
    return issue_from_error(err, _MESSAGES, line if line is not None else base_line)


def task_from_document(data: Any, source: str, doc: Any = None, base_line: int | None = None) -> Task:
    """Validate a parsed document (dict) into a checked `Task`, or raise `TaskFileError`."""
    if not isinstance(data, dict):
        raise TaskFileError(
            source, [Issue("", f"a task file must be a mapping at the top level, got {type(data).__name__}", base_line)]
        )
    try:
        task = Task.model_validate(_plain(data))
    except ValidationError as exc:
        raise TaskFileError(source, [_pydantic_issue(e, doc, base_line) for e in exc.errors()]) from None
    except ValueError as exc:  # raised by geometry inside a validator
        raise TaskFileError(source, [Issue("", str(exc), base_line)]) from None
    issues = task_issues(task)
    if issues:
        located = [
            Issue(i.path, i.message, _line_of(doc, _parse_path(i.path)) if doc is not None else base_line)
            for i in issues
        ]
        raise TaskFileError(source, located)
    return task


def _parse_path(path: str) -> tuple[Any, ...]:
    parts: list[Any] = []
    for chunk in path.replace("]", "").split("."):
        for j, piece in enumerate(chunk.split("[")):
            if piece == "":
                continue
            parts.append(int(piece) if j > 0 and piece.isdigit() else piece)
    return tuple(parts)


def _plain(node: Any) -> Any:
    """ruamel containers -> plain dict/list (pydantic strict mode wants builtins)."""
    if isinstance(node, dict):
        return {str(k) if not isinstance(k, str) else k: _plain(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_plain(v) for v in node]
    return node


def parse_document(text: str, source: str) -> Any:
    """Parse YAML or JSON text (JSON is read as YAML 1.2, which keeps line numbers)."""
    yaml = YAML(typ="rt")
    try:
        return yaml.load(io.StringIO(text))
    except MarkedYAMLError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        raise TaskFileError(source, [Issue("", f"not valid YAML/JSON: {exc.problem}", line)]) from None
    except Exception as exc:  # noqa: BLE001 - any parser failure is an input error
        raise TaskFileError(source, [Issue("", f"cannot parse: {exc}")]) from None


def split_source(source: str) -> tuple[Path, int | None]:
    """'file.txt#3' -> (Path('file.txt'), 3); 'task.yaml' -> (Path('task.yaml'), None)."""
    if "#" in source:
        path, _, index = source.rpartition("#")
        if not index.isdigit():
            raise InputError(f"{source}: the part after '#' must be a 0-based entry index, got {index!r}")
        return Path(path), int(index)
    return Path(source), None


def load_task(source: str | Path, registry=None) -> Task:
    """Load and check one task from a path or `path#index`."""
    path, index = split_source(str(source))
    scheme = source_scheme(str(path))
    if scheme is not None and not path.exists():
        return _load_from_scheme(scheme, str(path)[len(scheme) + 1 :], index, registry)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a directory, expected a task file")
    if path.suffix.lower() in NATIVE_SUFFIXES:
        if index is not None:
            raise InputError(f"{source}: '#N' selects an entry of a multi-task file; {path.suffix} files hold one task")
        text = path.read_text(encoding="utf-8")
        doc = parse_document(text, str(path))
        return task_from_document(doc, str(path), doc)
    return _load_entry(find_task_loader(path, registry), path, str(path), index)


def _load_entry(loader, where: Path, label: str, index: int | None) -> Task:
    """Entry `index` of a multi-task source (the only one when `index` is None)."""
    count = loader.count(where)
    if index is None:
        if count != 1:
            raise InputError(f"{label}: holds {count} tasks; select one with {label}#N (N from 0 to {count - 1})")
        index = 0
    if not 0 <= index < count:
        raise InputError(
            f"{label}#{index}: entry {index} does not exist; {label} holds {count} tasks (0 to {count - 1})"
        )
    data, line = loader.load(where, index)
    return task_from_document(data, f"{label}#{index}", None, base_line=line)


_SCHEME_RE = re.compile(r"^([a-z][a-z0-9_-]+):(?!//)")


def source_scheme(text: str) -> str | None:
    """'scenario:boss-m10-v1' -> 'scenario'; None for a plain path (one-letter drives excluded)."""
    match = _SCHEME_RE.match(text)
    return match.group(1) if match else None


def _load_from_scheme(scheme: str, name: str, index: int | None, registry) -> Task:
    """A task from a loader that claims `scheme:` sources (e.g. `scenario:NAME#N`)."""
    if registry is None:
        from relotamp.plugin_manager import default_registry

        registry = default_registry()
    loaders = [registry.create("task_loader", n) for n in registry.names("task_loader")]
    claimants = [ld for ld in loaders if scheme in getattr(ld, "schemes", ())]
    if not claimants:
        known = sorted({s for ld in loaders for s in getattr(ld, "schemes", ())})
        raise InputError(
            f"{scheme}:{name}: no such file, and no task loader claims the prefix '{scheme}:'"
            f" (known prefixes: {', '.join(known) or 'none'})"
        )
    if len(claimants) > 1:
        raise InputError(f"{scheme}:{name}: several task loaders claim the prefix '{scheme}:'; disable one")
    return _load_entry(claimants[0], Path(name), f"{scheme}:{name}", index)


def find_task_loader(path: Path, registry=None):
    """The task-loader plugin that claims this file's suffix (two claimants are an error)."""
    if registry is None:
        from relotamp.plugin_manager import default_registry

        registry = default_registry()
    claims = {}
    for name in registry.names("task_loader"):
        loader = registry.create("task_loader", name)
        for suffix in loader.suffixes:
            claims.setdefault(suffix, []).append((name, loader))
    found = claims.get(path.suffix.lower(), [])
    if len(found) > 1:
        raise InputError(
            f"{path}: task loaders {', '.join(n for n, _ in found)} all claim '{path.suffix}'; disable one"
        )
    if not found:
        known = list(NATIVE_SUFFIXES) + sorted(claims)
        raise InputError(f"{path}: unknown task file type '{path.suffix}'; known: {', '.join(known)}")
    return found[0][1]
