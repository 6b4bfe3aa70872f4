"""The Python API: ``docs/api.md``'s code blocks run as written, on a tiny scenario."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import fittsbench
from fittsbench.core.errors import ResultsError
from tests.conftest import small_scenario_dict

DOC = Path(__file__).resolve().parents[2] / "docs" / "api.md"


def tiny_scenario() -> dict:
    """Two rings, three participants, two autonomy levels: 12 short trials, enough to fit."""
    return small_scenario_dict(
        task={
            "rings": [
                {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
                {"radius_m": 0.12, "width_m": 0.02, "reference_duration_s": 1.3},
            ]
        },
        human={"participants": 3},
    )


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_the_documented_examples_run(tmp_path: Path) -> None:
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    assert len(blocks) >= 3
    namespace = {"SCENARIO": tiny_scenario(), "OUT": tmp_path}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)  # noqa: S102 - the doc's own code
    result = namespace["result"]
    assert isinstance(result, fittsbench.Result)
    assert not result.reaches.empty and (tmp_path / "rescored" / "coefficients.json").is_file()
    assert len(namespace["table"]) == 2


def test_load_names_a_missing_folder(tmp_path: Path) -> None:
    with pytest.raises(ResultsError):
        fittsbench.load(tmp_path / "nothing")


def test_public_names_are_documented() -> None:
    text = DOC.read_text(encoding="utf-8")
    for name in fittsbench.__all__:
        if name != "__version__":
            assert f"fittsbench.{name}" in text or f"`{name}`" in text, name
        assert getattr(fittsbench, name).__doc__ or name == "__version__"
