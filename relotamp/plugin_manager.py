"""Loading plugins from entry points into a `Registry`, robustly.

Environment switches (read at load time):

* `RELOTAMP_DISABLE_PLUGIN_AUTOLOAD=1` — load no entry points at all (only plugins passed in
  code, e.g. by tests).
* `RELOTAMP_PLUGINS=name1,name2` — load only these entry points (by entry-point name).
* `RELOTAMP_STRICT_PLUGINS=1` — a plugin that fails to import or register is an error
  instead of a warning.
* `RELOTAMP_EXTRA_PLUGINS=pkg.module,other.module` — also register these modules as
  plugins (loaded even with autoload disabled).  Environment variables reach child
  processes, so this is how a plugin that is not installed (a test's, a notebook's) gets
  into every `relotamp bench` worker.
"""

from __future__ import annotations

import importlib
import os
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import metadata
from types import ModuleType
from typing import Any

import pluggy

from relotamp import hookspecs
from relotamp.errors import DuplicateComponentError, PluginError
from relotamp.registry import KindRegistry, Registry

ENTRY_POINT_GROUP = "relotamp"
ENV_DISABLE = "RELOTAMP_DISABLE_PLUGIN_AUTOLOAD"
ENV_ONLY = "RELOTAMP_PLUGINS"
ENV_STRICT = "RELOTAMP_STRICT_PLUGINS"
ENV_EXTRA = "RELOTAMP_EXTRA_PLUGINS"


#: what a plugin's import may raise and still be a plugin failure, not the host's: a module
#: that calls sys.exit() or raises KeyboardInterrupt at import is reported and skipped
_IMPORT_FAILURES = (Exception, SystemExit, KeyboardInterrupt)


class PluginLoadWarning(UserWarning):
    """A plugin failed to load and was skipped."""


@dataclass
class LoadedPlugins:
    """The registry plus what happened while building it (for `relotamp plugins`)."""

    registry: Registry
    plugins: dict[str, tuple[str, str]] = field(default_factory=dict)  # name -> (dist, version)
    failures: list[str] = field(default_factory=list)


def _flag(name: str) -> bool:
    return os.environ.get(name, "").strip().lower() in {"1", "true", "yes", "on"}


def _fail(message: str, strict: bool, failures: list[str], cause: BaseException | None = None) -> None:
    failures.append(message)
    if strict:
        raise PluginError(message + f" (strict mode: {ENV_STRICT} is set)") from cause
    warnings.warn(message, PluginLoadWarning, stacklevel=3)


def _entry_points() -> list[metadata.EntryPoint]:
    return sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name)


def load_plugins(
    extra: Iterable[tuple[str, ModuleType | Any]] = (),
    autoload: bool | None = None,
    strict: bool | None = None,
) -> LoadedPlugins:
    """Build a registry from entry points (unless disabled) and `extra` (name, module) pairs."""
    strict = _flag(ENV_STRICT) if strict is None else strict
    autoload = (not _flag(ENV_DISABLE)) if autoload is None else autoload
    only = {s.strip() for s in os.environ.get(ENV_ONLY, "").split(",") if s.strip()}

    pm = pluggy.PluginManager(hookspecs.PROJECT_NAME)
    pm.add_hookspecs(hookspecs)
    result = LoadedPlugins(registry=Registry())

    candidates: list[tuple[str, str, str, Any]] = []
    if autoload:
        seen: set[str] = set()
        for ep in _entry_points():
            if only and ep.name not in only:
                continue
            if ep.name in seen:  # the same distribution visible twice on sys.path
                continue
            seen.add(ep.name)
            dist = ep.dist.name if ep.dist else "unknown"
            version = ep.dist.version if ep.dist else "unknown"
            try:
                module = ep.load()
            except _IMPORT_FAILURES as exc:  # any import failure must not take the host down
                _fail(
                    f"relotamp plugin '{ep.name}' ({dist} {version}, {ep.value}) failed to load: "
                    f"{type(exc).__name__}: {exc}",
                    strict,
                    result.failures,
                    exc,
                )
                continue
            candidates.append((ep.name, dist, version, module))
        missing = only - seen
        for name in sorted(missing):
            _fail(f"{ENV_ONLY} names plugin '{name}', which is not installed", strict, result.failures)
    for name in [s.strip() for s in os.environ.get(ENV_EXTRA, "").split(",") if s.strip()]:
        try:
            candidates.append((name, ENV_EXTRA, "-", importlib.import_module(name)))
        except _IMPORT_FAILURES as exc:  # as for entry points
            _fail(
                f"{ENV_EXTRA} plugin '{name}' failed to load: {type(exc).__name__}: {exc}", strict, result.failures, exc
            )
    for name, module in extra:
        candidates.append((name, "in-process", "-", module))

    for name, dist, version, module in candidates:
        try:
            pm.register(module, name=name)
        except Exception as exc:  # noqa: BLE001
            _fail(f"relotamp plugin '{name}' ({dist}) could not be registered: {exc}", strict, result.failures, exc)
            continue
        result.plugins[name] = (dist, version)
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        # a hookimpl whose name matches no hook spec, usually a typo
        name = pm.get_name(exc.plugin) if getattr(exc, "plugin", None) is not None else "?"
        raise PluginError(
            f"relotamp plugin '{name}' "
            f"implements an unknown hook: {exc}. Known hooks: {', '.join(hookspecs.KIND_HOOKS.values())}"
        ) from None

    for kind, hook_name in hookspecs.KIND_HOOKS.items():
        caller = getattr(pm.hook, hook_name)
        for impl in caller.get_hookimpls():
            dist, version = result.plugins.get(impl.plugin_name, ("unknown", "unknown"))
            kind_registry = KindRegistry(result.registry, kind, impl.plugin_name, dist, version)
            try:
                impl.function(registry=kind_registry)
            except DuplicateComponentError:
                raise
            except _IMPORT_FAILURES as exc:
                _fail(
                    f"relotamp plugin '{impl.plugin_name}' failed in {hook_name}: {type(exc).__name__}: {exc}",
                    strict,
                    result.failures,
                    exc,
                )
    return result


_CACHED: LoadedPlugins | None = None


def default_plugins() -> LoadedPlugins:
    """The process-wide plugin set, loaded once on first use."""
    global _CACHED
    if _CACHED is None:
        _CACHED = load_plugins()
    return _CACHED


def default_registry() -> Registry:
    return default_plugins().registry


def reset_default_plugins() -> None:
    """Forget the cached plugin set (tests, or after installing a plugin at run time)."""
    global _CACHED
    _CACHED = None
