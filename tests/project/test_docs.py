"""The documentation: the scenario reference is generated and cannot drift; links resolve."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from fittsbench.config.scenario import Scenario
from fittsbench.report import docgen

DOCS = Path(__file__).resolve().parents[2] / "docs"
#: Written by other parts of the project; a link to them is fine while they are being written.
OTHER_OWNERS = {"arbiters.md"}


def test_the_generator_writes_the_committed_reference(monkeypatch) -> None:
    """The source tree's docgen (whichever copy is installed) writes docs/scenario.md."""
    import importlib.util

    source = DOCS.parent / "fittsbench_cli" / "fittsbench" / "report" / "docgen.py"
    spec = importlib.util.spec_from_file_location("fittsbench_docgen_of_the_tree", source)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # dataclasses look their module up there
    spec.loader.exec_module(module)
    assert module.DOC_PATH == DOCS / "scenario.md"


def test_scenario_reference_is_up_to_date() -> None:
    committed = (DOCS / "scenario.md").read_text(encoding="utf-8")
    assert committed == docgen.render_markdown(), (
        "docs/scenario.md is stale: run python -m fittsbench.report.docgen"
    )


def test_every_scenario_key_is_documented() -> None:
    sections = docgen.collect(Scenario)
    documented = {k.path for _, _, keys in sections for k in keys}
    for path, model, _ in sections:
        prefix = f"{path}." if path else ""
        for name, field in model.model_fields.items():
            if not field.exclude:
                assert f"{prefix}{name}" in documented


def test_validator_rules_name_real_keys() -> None:
    documented = {k.path for _, _, keys in docgen.collect(Scenario) for k in keys}
    assert set(docgen.VALIDATOR_RULES) <= documented


def test_ranges_come_from_the_schema() -> None:
    keys = {k.path: k for _, _, ks in docgen.collect(Scenario) for k in ks}
    assert keys["robot.timestep_s"].valid == "[1e-05, 0.01]"
    assert keys["robot.timestep_s"].unit == "s"
    assert keys["task.n_targets"].valid == "[3, 99]"
    assert keys["task.rings"].default == "required"


def test_check_mode_flags_a_stale_file(tmp_path: Path) -> None:
    stale = tmp_path / "scenario.md"
    stale.write_text("old\n", encoding="utf-8")
    assert docgen.main(["--check", "--out", str(stale)]) == 1
    assert docgen.main(["--out", str(stale)]) == 0
    assert docgen.main(["--check", "--out", str(stale)]) == 0


@pytest.mark.parametrize("page", sorted(p.name for p in DOCS.glob("*.md")))
def test_relative_links_resolve(page: str) -> None:
    text = (DOCS / page).read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"^[a-z]+:", target):
            continue
        if Path(target).name in OTHER_OWNERS:
            continue
        assert (DOCS / target).exists(), f"{page} links to missing {target}"


def test_the_comparison_page_states_the_code_s_defaults() -> None:
    """docs/comparing.md's stated defaults of the verdict and of `fittsbench power`."""
    import inspect

    from fittsbench import cli
    from fittsbench.analysis.verdicts import VerdictOptions

    page = (DOCS / "comparing.md").read_text(encoding="utf-8")
    options = VerdictOptions()
    assert f"`{options.random_effects}` (default)" in page
    assert f"({options.bootstrap} resamples" in page
    compare_defaults = inspect.signature(cli.compare).parameters
    assert compare_defaults["random_effects"].default == options.random_effects
    power = inspect.signature(cli.power).parameters
    assert power["random_effects"].default == options.random_effects
    assert "(40 by default" in page and power["draws"].default == 40
    assert "twice the largest candidate" in page
    assert "size_pool = pool or 2 * max(grid)" in inspect.getsource(cli.power)
