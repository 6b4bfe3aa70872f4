"""The defaults the docs state, read from the docs and checked against the code: each shipped
arbiter's parameter table in docs/arbiters.md, and the command line's stated defaults in the
README and the guides."""

from __future__ import annotations

import inspect
import re
from pathlib import Path
from typing import Any

import pytest

from fittsbench import cli
from fittsbench.runner.executor import ExecutorOptions, default_jobs
from fittsbench_arbiters import ARBITERS

REPO = Path(__file__).resolve().parents[2]
ARBITERS_DOC = REPO / "docs" / "arbiters.md"


def _sections(text: str) -> dict[str, str]:
    """``## `name` `` heading -> the text up to the next ``## `` heading."""
    parts = re.split(r"^## `([a-z_]+)`\s*$", text, flags=re.M)
    return {parts[i]: parts[i + 1].split("\n## ", 1)[0] for i in range(1, len(parts), 2)}


def _value(cell: str) -> Any:
    cell = cell.strip().strip("`")
    if cell in ("true", "false"):
        return cell == "true"
    try:
        return float(cell)
    except ValueError:
        return cell


def _documented_defaults(section: str, sections: dict[str, str]) -> dict[str, Any]:
    """The section's ``| parameter | default | valid |`` rows: parameter -> default; a row
    ``as `other` `` takes the other arbiter's documented defaults."""
    out: dict[str, Any] = {}
    table = section.split("| parameter | default | valid |", 1)
    if len(table) < 2:
        return out
    for line in table[1].splitlines()[2:]:
        if not line.startswith("|"):
            break
        name_cell, default_cell = (c.strip() for c in line.strip("|").split("|")[:2])
        names = re.findall(r"`([a-z_]+)`", name_cell)
        same_as = re.fullmatch(r"as `([a-z_]+)`", default_cell)
        for name in names:
            if same_as:
                out[name] = _documented_defaults(sections[same_as.group(1)], sections)[name]
            else:
                out[name] = _value(default_cell)
    return out


SECTIONS = _sections(ARBITERS_DOC.read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", [n for n in ARBITERS.names() if ARBITERS.get(n).defaults])
def test_every_shipped_arbiters_parameter_table_states_its_defaults(name: str) -> None:
    assert name in SECTIONS, f"docs/arbiters.md has no section ## `{name}`"
    documented = _documented_defaults(SECTIONS[name], SECTIONS)
    code = ARBITERS.get(name).defaults
    assert set(documented) == set(code), f"{name}: documented {sorted(documented)}"
    for key, value in code.items():
        shown = documented[key]
        if isinstance(value, bool) or isinstance(shown, bool):
            assert shown is value, (name, key, shown, value)
        elif isinstance(value, int | float):
            assert shown == pytest.approx(float(value)), (name, key, shown, value)
        else:
            assert shown == value, (name, key, shown, value)


def test_the_reader_sees_a_wrong_default() -> None:
    """The table reader would catch a changed default (the check above can fail)."""
    text = SECTIONS["policy_blend"].replace("| `rationality` | 12 |", "| `rationality` | 13 |")
    assert _documented_defaults(text, SECTIONS)["rationality"] == 13.0
    assert _documented_defaults(SECTIONS["qp_arbitration"], SECTIONS)["rationality"] == 12.0


def _default(command: Any, option: str) -> Any:
    return inspect.signature(command).parameters[option].default


def test_the_command_lines_stated_defaults() -> None:
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    architecture = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    scoring = (REPO / "docs" / "scoring.md").read_text(encoding="utf-8")
    batch = _default(cli.run, "batch_size")
    assert batch == ExecutorOptions().batch_size
    assert f"`--batch-size B` (default {batch};" in readme
    assert f"`--batch-size {batch}` by default" in readme
    assert f"(`ExecutorOptions.batch_size`; default {batch};" in architecture
    # --jobs: all cores by default
    assert _default(cli.run, "jobs") is None and default_jobs() >= 1
    assert "`--jobs N` runs trials in N local processes (default: all cores)" in readme
    rule = _default(cli.score, "first_movement")
    assert f"`--first-movement {rule}` (the default)" in scoring
    assert _default(cli.run, "executor") == "local"
    assert "(default: the study replica `pan2025`)" in readme
    assert "pan2025" in inspect.getsource(cli.run)
