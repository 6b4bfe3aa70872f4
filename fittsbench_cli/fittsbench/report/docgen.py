"""Generate ``docs/scenario.md``, the scenario reference, from the pydantic models.

Every key of a scenario file is listed with its type, unit, default, valid range and
description, all read from ``fittsbench_cli/fittsbench/config/scenario.py``; a test compares the committed file
with the generated one, so the reference cannot drift from the schema.

Regenerate with ``python -m fittsbench.report.docgen`` (``--check`` exits 1 when the committed file
is stale).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import annotated_types
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from fittsbench.config.scenario import Scenario

#: The repository's docs/scenario.md (this file is fittsbench_cli/fittsbench/report/docgen.py).
DOC_PATH = Path(__file__).resolve().parents[3] / "docs" / "scenario.md"

#: Rules enforced by model validators (not visible in the field metadata), by key path.
VALIDATOR_RULES: dict[str, str] = {
    "task.step": "coprime with `n_targets`",
    "task.order": "distinct indices, starts with 0, each in [0, `n_targets`)",
    "task.rings[].radius_m": "exactly one of `radius_m`, `id_bits`",
    "task.rings[].id_bits": "exactly one of `radius_m`, `id_bits`",
    "autonomy.levels": "each in [0, 1], no repeats",
    "rates.log_hz": "≤ `control_hz`",
    "arbiters": "labels (or names) distinct",
    "conditions": "registered names or `package.module:Class`, each with its own parameters",
}

_UNITS = (
    ("_mps", "m/s"),
    ("_m", "m"),
    ("_s", "s"),
    ("_hz", "Hz"),
    ("_bits", "bits"),
    ("_rad", "rad"),
    ("_deg", "deg"),
)


@dataclass(frozen=True)
class KeyDoc:
    """One documented key of the scenario file."""

    path: str
    type: str
    unit: str
    default: str
    valid: str
    description: str


def _type_name(annotation: Any) -> str:
    origin = get_origin(annotation)
    args = get_args(annotation)
    if annotation is type(None):
        return "null"
    if origin is Literal:
        return "one of " + ", ".join(f"`{a}`" for a in args)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in args)
    if origin in (list, tuple):
        if origin is tuple and args and Ellipsis not in args:
            return f"[{', '.join(_type_name(a) for a in args)}]"
        return f"list of {_type_name(args[0])}" if args else "list"
    if origin is dict:
        return "mapping"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "mapping"
    if annotation is Any:
        return "any"
    return {int: "integer", float: "number", str: "string", bool: "boolean"}.get(
        annotation, getattr(annotation, "__name__", str(annotation))
    )


def _unit(name: str, description: str) -> str:
    # A trailing "[unit]" in the description (not a range such as "[0, 1]").
    m = re.search(r"\[([A-Za-z/°][^\]]*)\]\.?\s*$", description or "")
    if m:
        return m.group(1)
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def _valid(metadata: list[Any], annotation: Any) -> str:
    lo: Any = None
    hi: Any = None
    lo_open = hi_open = False
    parts = []
    for m in metadata:
        if isinstance(m, annotated_types.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, annotated_types.Ge):
            lo = m.ge
        elif isinstance(m, annotated_types.Lt):
            hi, hi_open = m.lt, True
        elif isinstance(m, annotated_types.Le):
            hi = m.le
        elif isinstance(m, annotated_types.MinLen):
            if annotation is str or str in get_args(annotation):
                parts.append("non-empty")
            else:
                parts.append(f"at least {m.min_length} item{'s' if m.min_length != 1 else ''}")
        elif isinstance(m, annotated_types.MaxLen):
            parts.append(f"at most {m.max_length} items")
    if lo is not None and hi is not None:
        parts.insert(0, f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}")
    elif lo is not None:
        parts.insert(0, f"{'>' if lo_open else '≥'} {lo:g}")
    elif hi is not None:
        parts.insert(0, f"{'<' if hi_open else '≤'} {hi:g}")
    return "; ".join(parts)


def _default(field: Any) -> str:
    if field.is_required():
        return "required"
    if field.default_factory is not None:
        value = field.default_factory()
    else:
        value = field.default
    if value is PydanticUndefined:
        return "required"
    if isinstance(value, BaseModel):
        return "see below"
    if isinstance(value, list) and value and isinstance(value[0], BaseModel):
        return "`" + json.dumps([v.model_dump(exclude_defaults=True) for v in value]) + "`"
    if value is None:
        return "none"
    if value == "":
        return '`""`'
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, (list, tuple)):
        return "`[" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value) + "]`"
    if isinstance(value, dict):
        return "`{}`" if not value else f"`{json.dumps(value)}`"
    if isinstance(value, float):
        return f"`{value:g}`"
    return f"`{value}`"


def _nested_model(annotation: Any) -> tuple[type[BaseModel] | None, bool]:
    """The model a field holds (and whether as a list), or (None, False)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation, False
    if get_origin(annotation) is list:
        args = get_args(annotation)
        if args and isinstance(args[0], type) and issubclass(args[0], BaseModel):
            return args[0], True
    return None, False


def collect(
    model: type[BaseModel] = Scenario, prefix: str = ""
) -> list[tuple[str, type[BaseModel], list[KeyDoc]]]:
    """Sections (key prefix, model, keys) of ``model`` and every model nested in it."""
    keys: list[KeyDoc] = []
    nested: list[tuple[str, type[BaseModel]]] = []
    for name, field in model.model_fields.items():
        if field.exclude:  # loader-only fields are not written in scenario files
            continue
        path = f"{prefix}{name}"
        sub, is_list = _nested_model(field.annotation)
        description = " ".join((field.description or (sub.__doc__ or "" if sub else "")).split())
        valid = _valid(list(field.metadata), field.annotation)
        if path in VALIDATOR_RULES:
            valid = "; ".join(p for p in (valid, VALIDATOR_RULES[path]) if p)
        type_name = _type_name(field.annotation)
        if sub is not None:
            type_name = "list of mappings" if is_list else "mapping"
            description = f"{description} See [`{path}{'[]' if is_list else ''}`](#{_anchor(path + ('[]' if is_list else ''))})."
        keys.append(
            KeyDoc(path, type_name, _unit(name, description), _default(field), valid, description)
        )
        if sub is not None:
            nested.append((f"{path}[]" if is_list else path, sub))
    sections = [(prefix.rstrip("."), model, keys)]
    for path, sub in nested:
        sections += collect(sub, f"{path}.")
    return sections


def _anchor(path: str) -> str:
    return re.sub(r"[^a-z0-9_-]", "", path.lower().replace(".", "").replace(" ", "-"))


def _cell(text: str) -> str:
    return text.replace("|", "\\|") if text else ""


def render_markdown() -> str:
    """The text of ``docs/scenario.md``."""
    lines = [
        "# Scenario reference",
        "",
        "<!-- Generated by `python -m fittsbench.report.docgen` from fittsbench_cli/fittsbench/config/scenario.py; "
        "do not edit by hand. -->",
        "",
        "A scenario is a YAML file (see `scenarios/pan2025.yaml`, the study replica, and "
        "`scenarios/quick.yaml`). It is checked once, when it is loaded: an unknown key, a wrong "
        "type or a value outside its range stops `fittsbench run` with exit code 2 and a message "
        "naming the key, the bad value and what is valid. Lengths are in metres, times in "
        "seconds, rates in hertz. Keys written `a.b` are nested mappings; `a[].b` is key `b` of "
        "each item of the list `a`.",
        "",
        "Ranges: `[a, b]` includes both ends, `(a, b]` excludes `a`; `> a` and `≥ a` are open "
        "above. Every number must be finite (`.inf` and `.nan` are refused, `params` included), "
        "and the ranges keep every trial finite in time and memory; `fittsbench run` also "
        "checks the scenario's cost (conditions, trials, control and physics steps per trial, "
        "memory) against stated limits before it allocates anything, and that the rings are "
        "distinct conditions whose consecutive targets do not overlap. Arbiter and human-model "
        "names and their `params` are described in [arbiters.md](arbiters.md) and "
        "[human_models.md](human_models.md). A scenario that names a plug-in "
        "(`module:Class` or an installed entry point) runs that plug-in's code.",
        "",
    ]
    for path, model, keys in collect():
        title = f"`{path}`" if path else "Top level"
        anchor_name = path if path else "top-level"
        lines += [f'<a id="{_anchor(anchor_name)}"></a>', "", f"## {title}", ""]
        doc = " ".join((model.__doc__ or "").split())
        if doc:
            lines += [doc, ""]
        lines += [
            "| key | type | unit | default | valid | description |",
            "|---|---|---|---|---|---|",
        ]
        for k in keys:
            short = k.path[len(path) + 1 :] if path else k.path
            lines.append(
                f"| `{short}` | {_cell(k.type)} | {_cell(k.unit)} | {_cell(k.default)} | "
                f"{_cell(k.valid)} | {_cell(k.description)} |"
            )
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` compare) ``docs/scenario.md``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the file is stale")
    parser.add_argument("--out", type=Path, default=DOC_PATH)
    args = parser.parse_args(argv)
    text = render_markdown()
    if args.check:
        current = args.out.read_text(encoding="utf-8") if args.out.is_file() else ""
        if current != text:
            print(f"{args.out} is stale: run python -m fittsbench.report.docgen", file=sys.stderr)
            return 1
        return 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
