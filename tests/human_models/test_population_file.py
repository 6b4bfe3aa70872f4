"""Population files go through a schema like scenarios: every number finite and in its domain,
bounds ordered, correlations in [-1, 1] between known parameters, the matrix positive
definite; each refusal names the file, the key, the value and what is valid."""

from __future__ import annotations

import pytest
import yaml

from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import ScenarioError
from fittsbench.runner.executor import SHIPPED_POPULATIONS, population

from ..conftest import small_scenario_dict


def _population(tmp_path, content) -> list[dict[str, float]]:
    path = tmp_path / "pop.yaml"
    path.write_text(content if isinstance(content, str) else yaml.safe_dump(content))
    human = {"name": "min_jerk", "participants": 4, "population": str(path)}
    return population(parse_scenario(small_scenario_dict(human=human)))


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ({"parameters": {"fitts_b_s": {"lower": 0.7, "upper": 0.05}}}, ["lower 0.7", "upper 0.05"]),
        ({"parameters": {"fitts_b_s": {"mean": 0.3, "sd": -0.1}}}, ["fitts_b_s", "sd", "-0.1"]),
        ({"parameters": {"fitts_b_s": {"mean": 2.0, "upper": 0.7}}}, ["mean 2.0", "above upper"]),
        ({"parameters": {"fitts_b_s": {"mean": ".nan"}}}, ["fitts_b_s", "mean"]),
        ("parameters:\n  fitts_b_s: {mean: .inf}\n", ["fitts_b_s", "inf"]),
        ({"parameters": {"fitts_b_s": {"mean": 0.3, "spread": 1}}}, ["spread", "unknown key"]),
        ({"parameters": {"fitts_b_s": "fast"}}, ["fitts_b_s", "'fast'"]),
        ({"correlations": {"fitts_a_s,fitts_b_s": 5}}, ["fitts_a_s,fitts_b_s", "5", "[-1, 1]"]),
        ({"correlations": {"fitts_a_s": 0.5}}, ["'fitts_a_s'", "not a pair"]),
        ({"correlations": {"fitts_a_s,nope": 0.5}}, ["nope", "unknown parameter"]),
        ({"parameters": {"nope": 1.0}}, ["nope", "unknown population parameter"]),
        ({"colour": "red"}, ["colour", "unknown key"]),
        ("- 1\n- 2\n", ["a list", "valid: a YAML mapping"]),
        (
            {
                "correlations": {
                    "fitts_a_s,fitts_b_s": 0.9,
                    "fitts_b_s,reaction_s": 0.9,
                    "fitts_a_s,reaction_s": -0.9,
                }
            },
            ["not positive definite", "smallest eigenvalue"],
        ),
    ],
    ids=[
        "bounds-reversed",
        "negative-sd",
        "mean-above-upper",
        "nan",
        "inf",
        "unknown-field",
        "word",
        "correlation-5",
        "not-a-pair",
        "unknown-in-pair",
        "unknown-parameter",
        "unknown-top-key",
        "a-list",
        "not-positive-definite",
    ],
)
def test_bad_population_files_are_refused(tmp_path, content, words) -> None:
    with pytest.raises(ScenarioError) as info:
        _population(tmp_path, content)
    msg = str(info.value)
    assert msg.startswith("human.population"), msg
    for word in words:
        assert word in msg, msg


@pytest.mark.parametrize("path", sorted(SHIPPED_POPULATIONS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_population_passes_the_schema(path) -> None:
    model = yaml.safe_load(path.read_text())["model"]
    human = {"name": model, "participants": 3, "population": path.stem}
    people = population(parse_scenario(small_scenario_dict(human=human)))
    assert len(people) == 3


def test_a_good_override_is_sampled_within_its_bounds(tmp_path) -> None:
    people = _population(
        tmp_path,
        {
            "parameters": {"fitts_b_s": {"mean": 0.3, "sd": 0.5, "lower": 0.2, "upper": 0.4}},
            "correlations": {"fitts_a_s,fitts_b_s": -0.5},
        },
    )
    assert all(0.2 <= p["fitts_b_s"] <= 0.4 for p in people)
