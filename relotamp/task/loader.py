"""Reading task files (YAML, JSON, or any format a task-loader plugin knows) into a `Task`.

Errors name the file, the line, the field path and the rule broken, without pydantic's
documentation links.  `FILE.txt#N` selects entry N (0-based) of a multi-task file.
"""

from __future__ import annotations

import io
import json
import re
import warnings
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.composer import Composer, MaxDepthExceededError
from ruamel.yaml.error import MarkedYAMLError
from ruamel.yaml.nodes import MappingNode, SequenceNode

from relotamp import limits
from relotamp.errors import InputError, Issue, TaskFileError
from relotamp.inputs import path_exists, read_text_input
from relotamp.task.angle_warnings import unusual_angles
from relotamp.task.checks import task_issues
from relotamp.task.model import Task
from relotamp.task.yaml_fast import Decline, LineDict, LineList
from relotamp.task.yaml_fast import load as load_fast
from relotamp.validation_messages import field_loc, issue_from_error

NATIVE_SUFFIXES = (".yaml", ".yml", ".json")


def _line_of(doc: Any, loc: tuple[Any, ...]) -> int | None:
    """1-based line of the deepest node of `loc` found in a document read with lines
    (ruamel's, or `yaml_fast`'s: both answer `lc.key(k)` and `lc.item(i)`)."""
    line = None
    node = doc
    for part in loc:
        try:
            if isinstance(node, CommentedMap | LineDict) and part in node:
                line = node.lc.key(part)[0] + 1
                node = node[part]
            elif isinstance(node, CommentedSeq | LineList) and isinstance(part, int) and 0 <= part < len(node):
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
            Issue(i.path, i.message, _line_of(doc, _parse_path(i.path)) if doc is not None else base_line, i.count)
            for i in issues
        ]
        raise TaskFileError(source, located)
    for message in unusual_angles(task):
        warnings.warn(f"{source}: {message}", UserWarning, stacklevel=2)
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


class _LimitExceeded(Exception):
    """A document over a limit while composing (reported with its line)."""

    def __init__(self, message: str, mark: Any):
        super().__init__(message)
        self.line = mark.line + 1 if mark is not None else None


def _counting_composer(lim: limits.Limits) -> type[Composer]:
    """A ruamel `Composer` that refuses, while composing and before anything is expanded,
    more than `yaml_max_aliases` alias uses, more than `max_nodes` nodes counting each
    alias as the nodes it stands for (an "alias bomb" is a few lines), and an alias inside
    its own anchor (a recursive structure)."""

    class CountingComposer(Composer):
        def compose_node(self, parent: Any, index: Any) -> Any:
            self._relotamp_count(1, None)
            return super().compose_node(parent, index)

        def _relotamp_count(self, n: int, mark: Any) -> None:
            total = getattr(self, "_relotamp_nodes", 0) + n
            self._relotamp_nodes = total
            if total > lim.max_nodes:
                raise _LimitExceeded(
                    limits.limit_error(
                        "the document's size (aliases expanded)",
                        f"over {total} nodes",
                        "max_nodes",
                        lim.max_nodes,
                    ),
                    mark,
                )

        def return_alias(self, a: Any) -> Any:
            uses = getattr(self, "_relotamp_aliases", 0) + 1
            self._relotamp_aliases = uses
            mark = self.parser.last_event.start_mark if getattr(self.parser, "last_event", None) else a.start_mark
            if uses > lim.yaml_max_aliases:
                raise _LimitExceeded(
                    limits.limit_error(
                        "the number of alias uses (*name)", uses, "yaml_max_aliases", lim.yaml_max_aliases
                    ),
                    mark,
                )
            memo: dict[int, int] = getattr(self, "_relotamp_memo", None) or {}
            self._relotamp_memo = memo
            self._relotamp_count(_expanded_size(a, memo, lim.max_nodes, mark) - 1, mark)
            return a

    return CountingComposer


def _expanded_size(node: Any, memo: dict[int, int], cap: int, mark: Any) -> int:
    """Nodes under `node` with every alias expanded (memoised, so linear in the composed
    size; stops counting past `cap`)."""
    if id(node) in memo:
        return memo[id(node)]
    order: list[Any] = []
    stack = [node]
    while stack:  # post-order without recursion
        n = stack.pop()
        if id(n) in memo:
            continue
        if getattr(n, "end_mark", None) is None:
            raise _LimitExceeded("an alias refers to a node that contains it (a recursive structure)", mark)
        order.append(n)
        if isinstance(n, MappingNode):
            stack.extend(x for kv in n.value for x in kv)
        elif isinstance(n, SequenceNode):
            stack.extend(n.value)
    for n in reversed(order):
        if isinstance(n, MappingNode):
            children = [x for kv in n.value for x in kv]
        elif isinstance(n, SequenceNode):
            children = n.value
        else:
            children = []
        memo[id(n)] = min(cap + 1, 1 + sum(memo[id(c)] for c in children))
    return memo[id(node)]


def parse_json_document(text: str, source: str) -> Any:
    """A `.json` task file: strict JSON (no trailing commas, single quotes, comments, NaN,
    duplicate keys), within `max_depth` and `max_nodes`.  Fast (no line numbers)."""
    lim = limits.current()
    try:
        data = json.loads(text, parse_constant=_json_constant, parse_int=_json_int, object_pairs_hook=_json_object)
    except json.JSONDecodeError as exc:
        raise TaskFileError(
            source, [Issue("", f"not valid JSON: {exc.msg} (column {exc.colno})", exc.lineno)]
        ) from None
    except RecursionError:
        message = limits.limit_error("the nesting depth", "too deep to read", "max_depth", lim.max_depth)
        raise TaskFileError(source, [Issue("", message)]) from None
    except ValueError as exc:
        raise TaskFileError(source, [Issue("", f"not valid JSON: {exc}")]) from None
    depth, nodes = document_extent(data)
    if depth > lim.max_depth:
        message = limits.limit_error("the nesting depth", f"{depth} levels", "max_depth", lim.max_depth)
        raise TaskFileError(source, [Issue("", message)])
    if nodes > lim.max_nodes:
        message = limits.limit_error("the document's size", f"{nodes} nodes", "max_nodes", lim.max_nodes)
        raise TaskFileError(source, [Issue("", message)])
    return data


def document_extent(data: Any) -> tuple[int, int]:
    """(nesting depth, number of nodes) of a parsed JSON document (iterative: any depth)."""
    deepest, nodes, stack = 0, 0, [(data, 1)]
    while stack:
        node, d = stack.pop()
        nodes += 1
        if isinstance(node, dict):
            deepest = max(deepest, d)
            stack.extend((v, d + 1) for v in node.values())
            nodes += len(node)  # the keys
        elif isinstance(node, list):
            deepest = max(deepest, d)
            stack.extend((v, d + 1) for v in node)
    return deepest, nodes


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r} in an object")
        out[key] = value
    return out


#: a `.json` task file that fails validation is parsed again as YAML for line numbers
#: when it is at most this large (bytes)
JSON_LINES_MAX_BYTES = 1_000_000


def _json_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed; task numbers must be finite")


def _json_int(text: str) -> int:
    if len(text) > MAX_INT_DIGITS:
        raise ValueError(f"an integer of {len(text)} digits is too long (at most {MAX_INT_DIGITS})")
    return int(text)


#: longest integer literal read from a task or plan file (a 64-bit seed has 20 digits)
MAX_INT_DIGITS = 30


def parse_document(text: str, source: str) -> Any:
    """Parse YAML or JSON text (JSON is read as YAML 1.2, which keeps line numbers).
    Aliases, size with aliases expanded and nesting depth are limited (`relotamp.limits`).

    The common document is read by libyaml (`yaml_fast`, about 30 times faster); whatever
    it declines (errors, limits, rare YAML) is read by ruamel, which words the errors."""
    try:
        return load_fast(text)
    except Decline:
        pass
    return parse_document_ruamel(text, source)


def parse_document_ruamel(text: str, source: str) -> Any:
    """`parse_document` by ruamel.yaml alone (the reference reader)."""
    lim = limits.current()
    yaml = YAML(typ="rt")
    yaml.max_depth = lim.max_depth
    yaml.Composer = _counting_composer(lim)
    try:
        return yaml.load(io.StringIO(text))
    except _LimitExceeded as exc:
        raise TaskFileError(source, [Issue("", str(exc), exc.line)]) from None
    except MaxDepthExceededError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        message = limits.limit_error(
            "the nesting depth", f"more than {lim.max_depth} levels", "max_depth", lim.max_depth
        )
        raise TaskFileError(source, [Issue("", message, line)]) from None
    except MarkedYAMLError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        raise TaskFileError(source, [Issue("", f"not valid YAML/JSON: {exc.problem}", line)]) from None
    except RecursionError:
        message = limits.limit_error("the nesting depth", "too deep to read", "max_depth", lim.max_depth)
        raise TaskFileError(source, [Issue("", message)]) from None
    except Exception as exc:  # noqa: BLE001 - any parser failure is an input error
        raise TaskFileError(source, [Issue("", f"cannot parse: {exc}")]) from None


def split_source(source: str) -> tuple[Path, int | None]:
    """'file.txt#3' -> (Path('file.txt'), 3); 'task.yaml' -> (Path('task.yaml'), None)."""
    if "#" in source:
        path, _, index = source.rpartition("#")
        if not (index.isascii() and index.isdigit()):
            raise InputError(f"{source}: the part after '#' must be a 0-based entry index, got {index!r}")
        return Path(path), int(index)
    return Path(source), None


def load_task(source: str | Path, registry=None) -> Task:
    """Load and check one task from a path or `path#index`."""
    path, index = split_source(str(source))
    scheme = source_scheme(str(path))
    if scheme is not None and not path_exists(path):
        return _load_from_scheme(scheme, str(path)[len(scheme) + 1 :], index, registry)
    if path.suffix.lower() in NATIVE_SUFFIXES:
        if index is not None:
            raise InputError(f"{source}: '#N' selects an entry of a multi-task file; {path.suffix} files hold one task")
        text = read_text_input(path, "task file (YAML or JSON)")
        if path.suffix.lower() == ".json":
            data = parse_json_document(text, str(path))
            try:
                return task_from_document(data, str(path))
            except TaskFileError:
                if len(text) > JSON_LINES_MAX_BYTES:
                    raise
            doc = parse_document(text, str(path))  # the same document, with line numbers
        else:
            doc = parse_document(text, str(path))
        return task_from_document(doc, str(path), doc)
    from relotamp.inputs import check_input_file

    check_input_file(path, "task file")
    return _load_entry(find_task_loader(path, registry), path, str(path), index)


def _load_entry(loader, where: Path, label: str, index: int | None) -> Task:
    """Entry `index` of a multi-task source (the only one when `index` is None)."""
    count = loader.count(where)
    if count == 0:
        raise InputError(f"{label}: is empty; it holds no tasks")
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
