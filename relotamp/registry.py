"""Named components by kind: what plugins registered, and who provided each."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from relotamp.errors import DuplicateComponentError, UnknownComponentError


@dataclass(frozen=True)
class ComponentEntry:
    """One registered component and its provenance."""

    kind: str
    name: str
    factory: Callable[..., Any]
    description: str
    plugin: str
    distribution: str
    version: str

    def create(self, **options: Any) -> Any:
        """Instantiate the component with keyword options."""
        return self.factory(**options)


class Registry:
    """All components, looked up explicitly by (kind, name); never by registration order."""

    def __init__(self) -> None:
        self._entries: dict[tuple[str, str], ComponentEntry] = {}

    def add(self, entry: ComponentEntry) -> None:
        key = (entry.kind, entry.name)
        if key in self._entries:
            first = self._entries[key]
            raise DuplicateComponentError(
                f"{entry.kind} '{entry.name}' is registered twice: by plugin '{first.plugin}' "
                f"({first.distribution} {first.version}) and by plugin '{entry.plugin}' "
                f"({entry.distribution} {entry.version}); uninstall or disable one of them"
            )
        self._entries[key] = entry

    def get(self, kind: str, name: str) -> ComponentEntry:
        try:
            return self._entries[(kind, name)]
        except KeyError:
            available = ", ".join(self.names(kind)) or "none installed"
            raise UnknownComponentError(f"no {kind.replace('_', ' ')} named '{name}'; available: {available}") from None

    def create(self, kind: str, name: str, **options: Any) -> Any:
        return self.get(kind, name).create(**options)

    def names(self, kind: str) -> list[str]:
        return sorted(n for k, n in self._entries if k == kind)

    def __iter__(self) -> Iterator[ComponentEntry]:
        return iter(sorted(self._entries.values(), key=lambda e: (e.kind, e.name)))

    def __len__(self) -> int:
        return len(self._entries)


class KindRegistry:
    """The object a registration hook receives: adds components of one kind for one plugin."""

    def __init__(self, registry: Registry, kind: str, plugin: str, distribution: str, version: str):
        self._registry = registry
        self.kind = kind
        self._plugin = plugin
        self._distribution = distribution
        self._version = version

    def add(self, name: str, factory: Callable[..., Any], description: str = "") -> None:
        """Register `factory` under `name`; `factory(**options)` builds the component."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"plugin '{self._plugin}' registered a {self.kind} with no name")
        if not callable(factory):
            raise TypeError(f"plugin '{self._plugin}' registered {self.kind} '{name}' with a non-callable")
        self._registry.add(
            ComponentEntry(
                kind=self.kind,
                name=name,
                factory=factory,
                description=description,
                plugin=self._plugin,
                distribution=self._distribution,
                version=self._version,
            )
        )
