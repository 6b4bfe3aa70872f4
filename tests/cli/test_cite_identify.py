"""Cite and identify: LICENSE, CITATION.cff, --version, the installed plug-ins listed, and
messages and help that keep their square brackets."""

from __future__ import annotations

import re

import yaml
from typer.testing import CliRunner

from fittsbench import __version__
from fittsbench.cli import app

from ..conftest import REPO

runner = CliRunner()


def _project() -> dict[str, str]:
    """``version`` and ``license`` of pyproject.toml's [project] table (Python 3.10 has no
    tomllib)."""
    text = (REPO / "pyproject.toml").read_text()
    return {
        key: re.search(rf'^{key} = "([^"]+)"', text, re.MULTILINE).group(1)
        for key in ("version", "license")
    }


def test_license_is_the_full_apache_2_text_pyproject_declares() -> None:
    declared = _project()["license"]
    assert declared == "Apache-2.0"
    text = (REPO / "LICENSE").read_text()
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "END OF TERMS AND CONDITIONS" in text
    assert text.count("\n") > 190  # the full text, not a pointer to it


def test_citation_file_names_fittsbench_and_the_study() -> None:
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    project = _project()
    assert cff["cff-version"] == "1.2.0"
    assert cff["version"] == project["version"] == __version__
    assert cff["license"] == project["license"]
    assert cff["authors"] and cff["title"].startswith("fittsbench")
    paper, data = cff["references"]
    assert paper["type"] == "conference-paper"
    assert paper["title"] == "Using Fitts' Law to Benchmark Assisted Human-Robot Performance"
    assert [a["family-names"] for a in paper["authors"]] == ["Pan", "Eden", "Oetomo", "Johal"]
    assert [a["given-names"] for a in paper["authors"]] == ["Jiahe", "Jonathan", "Denny", "Wafa"]
    assert paper["year"] == 2025
    assert "Human-Robot Interaction (HRI)" in paper["conference"]["name"]
    assert paper["url"] == "https://arxiv.org/abs/2412.05412"
    assert data["type"] == "data" and data["url"] == "https://github.com/mpan31415/AutonomyFitts"
    assert [a["family-names"] for a in data["authors"]] == ["Pan"]
    # no placeholder names anywhere in the references
    assert "authors of" not in yaml.safe_dump(cff["references"]).lower()


def test_version_option() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"fittsbench {__version__}"


def test_arbiters_and_human_models_are_listed_with_their_parameters() -> None:
    result = runner.invoke(app, ["arbiters"])
    assert result.exit_code == 0, result.output
    assert "linear_blend  (built-in" in result.output
    assert "policy_blend" in result.output and "rationality = 12" in result.output
    # Every parameter of every shipped arbiter with what it means, numbers with their unit.
    from fittsbench_arbiters import ARBITERS

    blocks = {b.split()[0]: b.splitlines() for b in result.output.strip().split("\n\n")}
    for name in ARBITERS.names():
        for key, value in ARBITERS.get(name).defaults.items():
            (line,) = [x for x in blocks[name] if x.startswith(f"  {key} = ")]
            meaning = line.split("  ", 2)[-1]
            assert len(meaning) > 10 and not meaning.startswith(f"{key} ="), (name, line)
            literature = name in ("dynamic_arbitration", "hindsight_optimization")
            if literature and isinstance(value, float):
                assert meaning.rstrip(".").endswith("]"), (name, line)  # its unit
    result = runner.invoke(app, ["human-models"])
    assert result.exit_code == 0, result.output
    assert "min_jerk  (built-in" in result.output
    assert "fitts_b_s: mean" in result.output
    assert "calibrated by `fittsbench calibrate`: fitts_a_s, fitts_b_s" in result.output


def test_conditions_are_listed_with_what_they_act_on_and_their_parameters() -> None:
    result = runner.invoke(app, ["conditions"])
    assert result.exit_code == 0, result.output
    from fittsbench.conditions import CONDITIONS

    blocks = {b.split()[0]: b.splitlines() for b in result.output.strip().split("\n\n")}
    assert set(blocks) == set(CONDITIONS.names())
    head, summary, *params = blocks["frame_drops"]
    assert head.startswith("frame_drops  (built-in, fittsbench.conditions.frame_drops:FrameDrops")
    assert head.endswith("; acts on the view)")
    assert summary == (
        "  The operator's display refreshed with probability 1 - probability a step."
    )
    (line,) = params
    assert line.startswith("  probability = 0.1 (>= 0, < 1)  Probability, per control step,")


def test_square_brackets_survive_in_help_and_messages(tmp_path) -> None:
    result = runner.invoke(app, ["render", "--help"], env={"COLUMNS": "120"})
    assert "Image width [px]." in result.output and "Frames per second [Hz]." in result.output
    bad = tmp_path / "t.csv"
    bad.write_text("participant,gamma\n1,0\n")
    result = runner.invoke(app, ["score", str(bad), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "missing column(s) ['mt_s', 'id_bits (or radius_m and width_m)']" in result.output


def test_install_hints_name_the_extra_from_a_clone() -> None:
    for path in (
        "fittsbench_cli/fittsbench/report/render.py",
        "fittsbench_cli/fittsbench/runner/executor.py",
    ):
        source = (REPO / path).read_text()
        assert "fittsbench[" not in source
    assert (
        "pip install '.[render]'"
        in (REPO / "fittsbench_cli/fittsbench/report/render.py").read_text()
    )


def test_shell_completion_is_offered() -> None:
    result = runner.invoke(app, ["--help"], env={"COLUMNS": "120"})
    assert "--install-completion" in result.output
