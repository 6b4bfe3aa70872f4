"""Registries of pluggable parts: shipped names, `package.module:Class` paths, entry points."""

from __future__ import annotations

import difflib
import importlib
from importlib.metadata import entry_points
from typing import Generic, TypeVar

from fittsbench.core.errors import PluginError

T = TypeVar("T")


class Registry(Generic[T]):
    """Name -> class, filled explicitly by the package that ships the classes.

    Look-ups also accept ``package.module:Class`` (a user's own class) and names published by
    installed packages under the entry-point group ``group``.
    """

    def __init__(self, kind: str, group: str, base: type[T]) -> None:
        self.kind = kind
        self.group = group
        self.base = base
        self._classes: dict[str, type[T]] = {}

    def register(self, name: str, cls: type[T]) -> None:
        """Add a class under ``name``."""
        if name in self._classes and self._classes[name] is not cls:
            raise PluginError(f"{self.kind} {name!r} is registered twice")
        self._classes[name] = cls

    def _entry_points(self) -> dict[str, object]:
        return {ep.name: ep for ep in entry_points(group=self.group)}

    def names(self) -> list[str]:
        """Every name a scenario can use (shipped and installed plugins)."""
        return sorted(set(self._classes) | set(self._entry_points()))

    def get(self, name: str) -> type[T]:
        """The class for ``name``.

        Raises:
            PluginError: for an unknown name (with the valid names and the nearest match), an
                unimportable path, or a class that does not derive from the base.
        """
        if ":" in name:
            cls = self._import_path(name)
        elif name in self._classes:
            cls = self._classes[name]
        else:
            eps = self._entry_points()
            if name not in eps:
                valid = self.names()
                close = difflib.get_close_matches(name, valid, n=1)
                hint = f" Did you mean {close[0]!r}?" if close else ""
                raise PluginError(
                    f"unknown {self.kind} {name!r}.{hint} Valid: {', '.join(valid)}, or "
                    "'package.module:Class'"
                )
            try:
                cls = eps[name].load()  # type: ignore[attr-defined]
            except Exception as err:
                raise PluginError(f"{self.kind} {name!r}: cannot load entry point: {err}") from None
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise PluginError(f"{self.kind} {name!r} is not a subclass of {self.base.__name__}")
        return cls

    def _import_path(self, path: str) -> type[T]:
        module_name, _, attr = path.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as err:
            raise PluginError(
                f"{self.kind} {path!r}: cannot import module {module_name!r}: {err}"
            ) from None
        try:
            return getattr(module, attr)
        except AttributeError:
            raise PluginError(
                f"{self.kind} {path!r}: module {module_name!r} has no {attr!r}"
            ) from None
