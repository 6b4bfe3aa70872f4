"""What is installed: the arbiters, human models and conditions a scenario can name, with their
parameters (``fittsbench arbiters``, ``fittsbench human-models``, ``fittsbench conditions``)."""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable
from typing import Any

from fittsbench.core.errors import PluginError


def _summary(cls: type) -> str:
    """The docstring's first sentence (its first paragraph up to the first full stop)."""
    doc = (inspect.getdoc(cls) or "").strip()
    first = " ".join(doc.split("\n\n", 1)[0].split())
    return _first_sentence(first)


def _first_sentence(text: str) -> str:
    end = re.search(r"\.(\s|$)", text)
    return text[: end.start() + 1] if end else text


_ENTRY = re.compile(r"^    ([a-z_][a-z0-9_]*(?:, [a-z_][a-z0-9_]*)*): (.*)$")


def parameter_help(cls: type) -> dict[str, str]:
    """What each parameter means, from the class docstring's ``Parameters:`` section (its
    first sentence, the default's aside and reStructuredText quotes left out), by name."""
    doc = inspect.getdoc(cls) or ""
    if "\nParameters:\n" not in doc:
        return {}
    section = doc.split("\nParameters:\n", 1)[1]
    entries: list[tuple[list[str], list[str]]] = []
    for line in section.splitlines():
        match = _ENTRY.match(line)
        if match:
            entries.append((match.group(1).split(", "), [match.group(2)]))
        elif line.startswith("        ") and entries:
            entries[-1][1].append(line.strip())
        elif line.strip():
            break  # the section ends at the first line that is neither an entry nor its text
    out: dict[str, str] = {}
    for names, text in entries:
        words = " ".join(" ".join(text).replace("``", "").split())
        words = re.sub(r" \(default[^)]*\)", "", words)
        for name in names:
            out[name] = _first_sentence(words)
    return out


def _origin(registry: Any, name: str, cls: type) -> str:
    built_in = name in getattr(registry, "_classes", {})
    where = f"{cls.__module__}:{cls.__qualname__}"
    return f"built-in, {where}" if built_in else f"plug-in (entry point), {where}"


def _value(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else repr(value)


def _registry_lines(registry: Any, block: Callable[[str, type], list[str]]) -> list[str]:
    """One block per name of ``registry`` (``block(name, cls)``, then an empty line); a name
    whose class cannot be loaded says why instead."""
    lines: list[str] = []
    for name in registry.names():
        try:
            cls = registry.get(name)
        except PluginError as err:
            lines += [f"{name}  (cannot be loaded: {err})", ""]
            continue
        lines += [*block(name, cls), ""]
    return lines


def _head(registry: Any, name: str, cls: type, what: str = "") -> list[str]:
    """A block's first lines: the name, where it comes from (and ``what``), its summary."""
    lines = [f"{name}  ({_origin(registry, name, cls)}{what})"]
    if _summary(cls):
        lines.append(f"  {_summary(cls)}")
    return lines


def arbiter_lines() -> list[str]:
    """One block per registered arbiter: name, origin, summary, parameters with defaults."""
    from fittsbench_arbiters import ARBITERS

    def block(name: str, cls: type) -> list[str]:
        lines = _head(ARBITERS, name, cls, f"; output: {cls.output}")  # type: ignore[attr-defined]
        defaults = getattr(cls, "defaults", {}) or {}
        meaning = parameter_help(cls)
        if not defaults:
            return [*lines, "  (no parameters)"]
        width = max(len(f"{k} = {_value(v)}") for k, v in defaults.items())
        for key, value in defaults.items():
            shown = f"{key} = {_value(value)}"
            lines.append(f"  {shown:<{width}}  {meaning.get(key, '')}".rstrip())
        return lines

    return _registry_lines(ARBITERS, block)


def human_model_lines() -> list[str]:
    """One block per registered human model: name, origin, summary, population parameters
    (mean, SD, bounds) and the two that calibration fits."""
    from fittsbench_human_models import HUMAN_MODELS

    def block(name: str, cls: type) -> list[str]:
        lines = _head(HUMAN_MODELS, name, cls)
        population = getattr(cls, "population_defaults", {}) or {}
        for key, (mean, sd, low, high) in population.items():
            lines.append(
                f"  {key}: mean {_value(float(mean))}, SD {_value(float(sd))}, "
                f"bounds {_value(float(low))} to {_value(float(high))}"
            )
        if not population:
            lines.append("  (no population parameters)")
        calibrated = getattr(cls, "calibration_parameters", None)
        if calibrated:
            lines.append(f"  calibrated by `fittsbench calibrate`: {', '.join(calibrated)}")
        return lines

    return _registry_lines(HUMAN_MODELS, block)


def _hooks(cls: type) -> str:
    observe, command = cls.hooks()  # type: ignore[attr-defined]
    acts = [what for what, on in (("the view", observe), ("the command", command)) if on]
    return "acts on " + (" and ".join(acts) if acts else "nothing (no hook)")


def condition_lines() -> list[str]:
    """One block per registered condition plug-in: name, origin, what it acts on, summary, and
    its parameters with their defaults, ranges and meaning (from its pydantic ``Params``)."""
    from fittsbench.conditions import CONDITIONS

    def block(name: str, cls: type) -> list[str]:
        lines = _head(CONDITIONS, name, cls, f"; {_hooks(cls)}")
        lines[1:] = [line.replace("``", "") for line in lines[1:]]  # its summary, plain
        fields = cls.Params.model_fields  # type: ignore[attr-defined]
        for key, field in fields.items():
            bounds = [
                f"{op} {_value(getattr(m, attr))}"
                for m in field.metadata
                for attr, op in (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<"))
                if getattr(m, attr, None) is not None
            ]
            shown = f"{key} = {_value(field.default)}" + (
                f" ({', '.join(bounds)})" if bounds else ""
            )
            lines.append(f"  {shown}  {field.description or ''}".rstrip())
        return lines if fields else [*lines, "  (no parameters)"]

    return _registry_lines(CONDITIONS, block)
