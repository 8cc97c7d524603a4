"""A fast reader for the common YAML task file: libyaml's event parser (C, through PyYAML)
with ruamel's own YAML 1.2 scalar rules, keeping every key's and item's line.

Why: ruamel.yaml, the reference reader (YAML 1.2, line numbers, the alias budget), parses
in pure Python: a 2000-object task takes it 2-5 s.  libyaml turns the same text into
events in about 0.1 s; this module builds plain dicts and lists from them, resolving and
constructing each plain scalar with ruamel's resolver and constructor (so `yes` stays a
string and `1e3` is a float, as in YAML 1.2), and records lines as ruamel does, so that
error messages keep their line numbers.

It only answers when it is sure to agree with ruamel: anything else raises `Decline`, and
the caller reads the text with ruamel, which then also words any error.  Declined:
syntax errors, directives (`%YAML 1.1` would change the scalar rules), several documents,
explicit tags, merge keys, timestamps, keys that are not scalars, duplicate keys or
anchors, an alias inside its own anchor, backslashes, tabs, multi-line scalars, the line
breaks YAML 1.1 and 1.2 disagree on (NEL, LS, PS), and anything near a limit (nesting
depth, alias uses, nodes with aliases expanded).
"""

from __future__ import annotations

from typing import Any

from relotamp import limits

try:
    from yaml import events as _ev
    from yaml.cyaml import CParser
except ImportError:  # PyYAML without libyaml: every document goes to ruamel
    CParser = None

#: tags a plain scalar may resolve to on the fast path (the rest go to ruamel)
_TAGS = {f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null")}
_STR = "tag:yaml.org,2002:str"
_DECLINED_CHARACTERS = ("\\", "\t", "\x85", "\u2028", "\u2029")


class Decline(Exception):
    """Not a document this reader answers for; read it with ruamel."""


class _Lines:
    """`lc.key(k)` / `lc.item(i)` -> (line, column), 0-based, as ruamel's `LineCol`."""

    __slots__ = ("keys", "items")

    def __init__(self) -> None:
        self.keys: dict[Any, tuple[int, int]] = {}
        self.items: list[tuple[int, int]] = []

    def key(self, k: Any) -> tuple[int, int]:
        return self.keys[k]

    def item(self, i: int) -> tuple[int, int]:
        return self.items[i]


class LineDict(dict):
    """A mapping that knows the line of each key (`lc.key(k)`)."""

    __slots__ = ("lc",)


class LineList(list):
    """A sequence that knows the line of each item (`lc.item(i)`)."""

    __slots__ = ("lc",)


class _Scalars:
    """Plain and quoted scalars built as ruamel builds them, cached by text and style."""

    def __init__(self) -> None:
        from ruamel.yaml import YAML

        yaml = YAML(typ="rt")
        self._resolver, self._constructor = yaml.resolver, yaml.constructor
        self._cache: dict[tuple[str, str | None], Any] = {}

    def build(self, value: str, style: str | None, plain: bool) -> Any:
        key = (value, style)
        try:
            return self._cache[key]
        except KeyError:
            pass
        from ruamel.yaml.nodes import ScalarNode

        tag = self._resolver.resolve(ScalarNode, value, (True, False)) if plain else _STR
        if str(tag) not in _TAGS:  # ruamel's resolver answers a `Tag`
            raise Decline(f"scalar {value!r} resolves to {tag}")
        obj = self._constructor.construct_object(ScalarNode(tag, value, style=style), deep=True)
        self._cache[key] = obj
        return obj


class _NoKey:
    def __repr__(self) -> str:
        return "<no key>"


_NO_KEY = _NoKey()


class _Open:
    """A mapping or sequence being read."""

    __slots__ = ("container", "key", "anchor", "before", "mapping", "mark")

    def __init__(self, container: Any, anchor: str | None, before: int, mapping: bool, mark: Any):
        self.container, self.anchor, self.before, self.mapping, self.mark = container, anchor, before, mapping, mark
        self.key: Any = _NO_KEY  # a mapping's key waiting for its value


class _Builder:
    """The state of one read: the open collections, the anchors, the counts that mirror
    ruamel's (`loader._counting_composer`: every node, an alias as the nodes it stands for)."""

    def __init__(self, lim: limits.Limits):
        self.lim = lim
        self.scalars = _Scalars()
        self.stack: list[_Open] = []
        self.anchors: dict[str, tuple[Any, int, Any]] = {}  # anchor -> (object, expanded size, mark)
        self.open_anchors: set[str] = set()
        self.nodes = 0
        self.aliases = 0
        self.root: Any = None
        self.done = False

    def _count(self, n: int) -> None:
        self.nodes += n
        if self.nodes > 0.9 * self.lim.max_nodes:  # near the limit: ruamel decides and words it
            raise Decline("near max_nodes")

    def _deeper(self) -> None:
        if len(self.stack) + 2 >= self.lim.max_depth:  # ruamel counts scalars as a level too
            raise Decline("near max_depth")

    def _anchor(self, anchor: str | None) -> None:
        if anchor is not None:
            if anchor in self.anchors or anchor in self.open_anchors:
                raise Decline("a duplicate anchor")
            self.open_anchors.add(anchor)

    def _attach(self, value: Any, mark: Any, scalar: bool) -> None:
        """Put a finished node into its parent (or make it the document)."""
        if not self.stack:
            if self.done:
                raise Decline("several documents")
            self.root, self.done = value, True
            return
        top = self.stack[-1]
        container = top.container
        if not top.mapping:
            container.append(value)
            container.lc.items.append((mark.line, mark.column))
        elif top.key is _NO_KEY:
            if not scalar:
                raise Decline("a key that is not a scalar")
            if value in container:
                raise Decline("a duplicate key")
            top.key = value
            container.lc.keys[value] = (mark.line, mark.column)
        else:
            container[top.key] = value
            top.key = _NO_KEY

    def open(self, event: Any, mapping: bool) -> None:
        if event.tag is not None:
            raise Decline("an explicit tag")
        self._deeper()
        self._count(1)
        container: Any = LineDict() if mapping else LineList()
        container.lc = _Lines()
        self._anchor(event.anchor)
        self.stack.append(_Open(container, event.anchor, self.nodes - 1, mapping, event.start_mark))

    def close(self) -> None:
        done = self.stack.pop()
        if done.anchor is not None:
            self.open_anchors.discard(done.anchor)
            self.anchors[done.anchor] = (done.container, self.nodes - done.before, done.mark)
        self._attach(done.container, done.mark, False)

    def scalar(self, event: Any) -> None:
        if event.tag is not None:
            raise Decline("an explicit tag")
        if event.start_mark.line != event.end_mark.line:
            raise Decline("a multi-line scalar")
        plain = bool(event.implicit[0]) and not event.style  # libyaml's plain style is ''
        if plain and event.value == "<<" and self.stack and self.stack[-1].mapping:
            raise Decline("a merge key")
        self._deeper()
        self._count(1)
        value = self.scalars.build(event.value, event.style or None, plain)
        if event.anchor is not None:
            self._anchor(event.anchor)
            self.open_anchors.discard(event.anchor)
            self.anchors[event.anchor] = (value, 1, event.start_mark)
        self._attach(value, event.start_mark, True)

    def alias(self, event: Any) -> None:
        self.aliases += 1
        if self.aliases >= self.lim.yaml_max_aliases:
            raise Decline("near yaml_max_aliases")
        if event.anchor not in self.anchors:  # undefined, or inside its own anchor
            raise Decline("an undefined or recursive alias")
        value, size, mark = self.anchors[event.anchor]
        self._count(size)
        # ruamel's line of an alias is its anchor's (the node is shared)
        self._attach(value, mark, not isinstance(value, LineDict | LineList))


def load(text: str) -> Any:
    """The document in `text` as plain data with lines (`LineDict`, `LineList`), or
    `Decline` when ruamel should read it."""
    if CParser is None:
        raise Decline("libyaml is not available")
    if any(ch in text for ch in _DECLINED_CHARACTERS):
        raise Decline("a character the fast path leaves to ruamel")
    builder = _Builder(limits.current())
    parser = CParser(text)
    try:
        _run(parser, builder)
    except Decline:
        raise
    except Exception as exc:  # noqa: BLE001 - libyaml's errors are worded by ruamel
        raise Decline(f"libyaml: {exc}") from None
    finally:
        parser.dispose()
    return builder.root


def _run(parser: Any, b: _Builder) -> None:
    scalar, alias = _ev.ScalarEvent, _ev.AliasEvent
    mstart, sstart = _ev.MappingStartEvent, _ev.SequenceStartEvent
    ends = (_ev.MappingEndEvent, _ev.SequenceEndEvent)
    documents = 0
    while True:
        event = parser.get_event()
        if event is None:
            return
        kind = type(event)
        if kind is scalar:
            b.scalar(event)
        elif kind is mstart or kind is sstart:
            b.open(event, kind is mstart)
        elif kind in ends:
            b.close()
        elif kind is alias:
            b.alias(event)
        elif kind is _ev.DocumentStartEvent:
            documents += 1
            if documents > 1 or event.version is not None or event.tags:
                raise Decline("several documents or a directive")
        elif kind is _ev.StreamEndEvent:
            return
