"""Registries of pluggable parts: shipped names, `package.module:Class` paths, entry points.

A scenario that names a plug-in runs that plug-in's code. So a ``package.module:Class`` is
imported only from an installed distribution (site-packages, an editable install, ``PYTHONPATH``)
or from a folder the user names with ``--plugin-path`` (:func:`set_plugin_paths`), never from
the current folder implicitly, and never from Python's standard library or a ``__main__``
module. An import that raises, or calls ``sys.exit``, is a :class:`PluginError` with its message.
"""

from __future__ import annotations

import contextlib
import difflib
import importlib
import importlib.machinery
import os
import re
import sys
from collections.abc import Iterator, Sequence
from importlib.metadata import entry_points
from pathlib import Path
from typing import Generic, TypeVar

from fittsbench.core.errors import PluginError, shorten

#: The environment variable that carries ``--plugin-path`` to worker processes.
PLUGIN_PATH_ENV = "FITTSBENCH_PLUGIN_PATH"
_NAME = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


def set_plugin_paths(paths: Sequence[Path | str]) -> None:
    """The folders ``package.module:Class`` plug-ins may also be imported from (the command
    line's ``--plugin-path``); kept in the environment, so worker processes see them too."""
    folders = [str(Path(p).resolve()) for p in paths]
    for folder in folders:
        if not Path(folder).is_dir():
            raise PluginError(f"--plugin-path: {shorten(folder, 300)} is not a folder")
    if folders:
        os.environ[PLUGIN_PATH_ENV] = os.pathsep.join(folders)
    else:
        os.environ.pop(PLUGIN_PATH_ENV, None)


def plugin_paths() -> list[str]:
    """The folders named with ``--plugin-path``."""
    return [p for p in os.environ.get(PLUGIN_PATH_ENV, "").split(os.pathsep) if p]


def _same(a: str, b: str) -> bool:
    try:
        return Path(a or ".").resolve() == Path(b).resolve()
    except OSError:
        return False


def _safe_sys_path() -> list[str]:
    """``sys.path`` without the current folder (which Python adds for ``python -m`` and
    ``python script.py``), unless ``PYTHONPATH`` names it explicitly."""
    cwd = os.getcwd()
    explicit = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    out = []
    for entry in sys.path:
        if (entry in ("", ".") or _same(entry, cwd)) and not any(_same(entry, e) for e in explicit):
            continue
        out.append(entry)
    return out


def _findable(top: str) -> str | None:
    """Where the top-level package ``top`` may come from: ``"plugin-path"``, ``"installed"``,
    or ``None`` (not installed: absent, or only in the current folder)."""
    extra = plugin_paths()
    if extra and importlib.machinery.PathFinder.find_spec(top, extra) is not None:
        return "plugin-path"
    if importlib.machinery.PathFinder.find_spec(top, _safe_sys_path()) is not None:
        return "installed"
    for finder in sys.meta_path:  # e.g. the finder of an editable install
        if finder is importlib.machinery.PathFinder or not hasattr(finder, "find_spec"):
            continue
        try:
            if finder.find_spec(top, None) is not None:
                return "installed"
        except Exception:  # noqa: BLE001 - a broken finder is not ours to fix
            continue
    return None


@contextlib.contextmanager
def _import_path() -> Iterator[None]:
    saved = list(sys.path)
    sys.path[:] = [*plugin_paths(), *_safe_sys_path()]
    try:
        yield
    finally:
        sys.path[:] = saved


def _guarded_call(kind: str, what: str, fn):  # type: ignore[no-untyped-def]
    """Call ``fn`` (an import); its failures, ``sys.exit`` included, become PluginError."""
    try:
        return fn()
    except KeyboardInterrupt:
        raise
    except PluginError:
        raise
    except SystemExit as err:
        raise PluginError(
            f"{kind} {what}: importing it called sys.exit({shorten(err.code, 80)})"
        ) from None
    except BaseException as err:  # noqa: BLE001 - a plug-in's import may raise anything
        raise PluginError(
            f"{kind} {what}: importing it raised {type(err).__name__}: {shorten(err, 300)}"
        ) from None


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
            cls = _guarded_call(
                self.kind,
                f"{name!r} (entry point)",
                eps[name].load,  # type: ignore[attr-defined]
            )
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise PluginError(f"{self.kind} {name!r} is not a subclass of {self.base.__name__}")
        return cls

    def _import_path(self, path: str) -> type[T]:
        module_name, _, attr = path.partition(":")
        shown = shorten(repr(path), 200)
        if not _NAME.match(module_name) or not _NAME.match(attr) or "." in attr:
            raise PluginError(
                f"{self.kind} {shown}: not 'package.module:Class' (Python names separated by dots, "
                "one colon, a class name)"
            )
        top = module_name.split(".")[0]
        if top in getattr(sys, "stdlib_module_names", ()) or "__main__" in module_name.split("."):
            raise PluginError(
                f"{self.kind} {shown}: {module_name!r} is part of Python or a program's entry "
                "point, not a plug-in"
            )
        if _findable(top) is None:
            here = importlib.machinery.PathFinder.find_spec(top, [os.getcwd()]) is not None
            where = (
                "it is in the current folder, which fittsbench never imports plug-ins from "
                "implicitly"
                if here
                else "it is not installed"
            )
            raise PluginError(
                f"{self.kind} {shown}: cannot import module {module_name!r}: {where}; install "
                "its package, or name its folder with --plugin-path DIR (a scenario that names a "
                "plug-in runs that plug-in's code)"
            )

        def load():  # type: ignore[no-untyped-def]
            with _import_path():
                try:
                    return importlib.import_module(module_name)
                except ImportError as err:
                    raise PluginError(
                        f"{self.kind} {shown}: cannot import module {module_name!r}: "
                        f"{shorten(err, 300)}"
                    ) from None

        module = _guarded_call(self.kind, shown, load)
        try:
            return getattr(module, attr)
        except AttributeError:
            raise PluginError(
                f"{self.kind} {path!r}: module {module_name!r} has no {attr!r}"
            ) from None
