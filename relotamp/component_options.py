"""Checking a component's options against its factory's signature before anything is built.

A preset (or a task file's `planner.options`) names options per component; a misspelt name
or a string where a number belongs should fail when the method is resolved, naming the
method, the component and the option, not as a `TypeError` from deep in a constructor or
halfway through a plan.  The types come from the factory's own annotations (`inspect`,
`typing.get_type_hints`), so a plugin declares its options once, in its constructor.
Annotations this module does not understand are accepted unchecked: the component's own
validation still runs when it is built.
"""

from __future__ import annotations

import functools
import inspect
import math
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def _target(factory: Callable[..., Any]) -> Callable[..., Any]:
    """The function whose annotations describe `factory`'s keyword options."""
    while isinstance(factory, functools.partial):
        factory = factory.func
    return factory.__init__ if inspect.isclass(factory) else factory


def _hints(factory: Callable[..., Any]) -> dict[str, Any]:
    try:
        return typing.get_type_hints(_target(factory))
    except Exception:  # unresolvable annotations: no type checks, names still checked
        return {}


def _matches(value: Any, hint: Any) -> bool:
    """Does `value` (from YAML/JSON or Python) fit annotation `hint`?  Unknown forms: yes."""
    if hint is Any or hint is inspect.Parameter.empty:
        return True
    if hint is type(None):
        return value is None
    origin = typing.get_origin(hint)
    if origin is typing.Union or origin is types.UnionType:
        return any(_matches(value, h) for h in typing.get_args(hint))
    if origin is typing.Literal:
        return value in typing.get_args(hint)
    if hint is bool:
        return isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if hint is str:
        return isinstance(value, str)
    base = origin or hint
    if base in (dict, Mapping) or (inspect.isclass(base) and issubclass(base, Mapping)):
        return isinstance(value, Mapping)
    if base in (list, tuple, Sequence):
        return isinstance(value, list | tuple)
    return True


def _describe(hint: Any) -> str:
    name = getattr(hint, "__name__", None)
    return name if name and typing.get_origin(hint) is None else str(hint).replace("typing.", "")


def option_errors(factory: Callable[..., Any], options: Mapping[str, Any]) -> list[str]:
    """What is wrong with `options` for `factory(**options)`: unknown names (unless the
    factory takes `**kwargs`) and values of the wrong type; [] when nothing is."""
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):  # a builtin or C callable: nothing to read
        return []
    named = {n: p for n, p in params.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    open_ended = any(p.kind is p.VAR_KEYWORD for p in params.values())
    hints = _hints(factory)
    errors = []
    for name, value in options.items():
        if name not in named:
            if not open_ended:
                known = ", ".join(sorted(named)) or "none"
                errors.append(f"unknown option '{name}' (its options: {known})")
            continue
        hint = hints.get(name, named[name].annotation)
        if not _matches(value, hint):
            errors.append(f"option '{name}' must be {_describe(hint)}, got {value!r}")
    return errors
