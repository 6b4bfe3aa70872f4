"""``bench/mutants.py`` does not rot: every mutant still applies exactly once to the current
source, stays valid Python, and names tests that exist (the script itself is slow and runs
outside the default suite: ``python bench/mutants.py``)."""

from __future__ import annotations

import ast
import importlib.util
import re
import sys

import pytest

from ..conftest import REPO

SCRIPT = REPO / "bench" / "mutants.py"

#: The hand-made bugs the issue found surviving the suite; each must stay in the list.
LISTED_BUGS = {
    "anova-gg-uncorrected-p",
    "drift-rel-tol-ignored",
    "drift-68-percent-interval",
    "williams-cyclic",
    "resume-without-scenario-check",
    "resume-trusts-status-file",
    "random-effects-labels-swapped",
    "reach-column-renamed",
}


def _script():
    spec = importlib.util.spec_from_file_location("fittsbench_bench_mutants", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


MUTANTS = _script().MUTANTS


def test_the_list_parses_and_covers_the_listed_bugs() -> None:
    names = [m.name for m in MUTANTS]
    assert len(names) == len(set(names)), "mutant names must be unique"
    assert LISTED_BUGS <= set(names)


@pytest.mark.parametrize("mutant", MUTANTS, ids=lambda m: m.name)
def test_the_mutation_applies_exactly_once(mutant) -> None:
    source = (REPO / mutant.path).read_text(encoding="utf-8")
    assert mutant.old != mutant.new
    assert source.count(mutant.old) == 1, f"{mutant.path}: {mutant.old!r}"
    mutated = mutant.apply(source)
    assert mutated is not None and mutated != source
    ast.parse(mutated, filename=mutant.path)  # the mutant is a bug, not a syntax error


@pytest.mark.parametrize("mutant", MUTANTS, ids=lambda m: m.name)
def test_the_mutant_names_tests_that_exist(mutant) -> None:
    assert mutant.tests
    for target in mutant.tests:
        file, _, node = target.partition("::")
        path = REPO / file
        assert path.is_file() and path.name.startswith("test_"), target
        if node:
            name = re.sub(r"\[.*\]$", "", node.split("::")[-1])
            assert re.search(rf"^def {re.escape(name)}\(", path.read_text(), re.M), target
