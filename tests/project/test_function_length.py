"""The house rule on function length, as a ratchet: no function of the package is over
80 lines, except the ones listed here at the length they had when the rule was written.
A listed function may shrink (then lower or remove its entry) but not grow, and no new one may
pass the limit. The command line's long commands are listed too (their option declarations
make most of their length)."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.project.test_layers import source_roots

REPO = Path(__file__).resolve().parents[2]
#: pyproject's source roots (fittsbench_cli, arbiters, human_models), each holding a package.
ROOTS = tuple(root.name for root in source_roots(REPO))
LIMIT = 80

#: path:qualified name -> its length in lines when the rule was written (2026-12-24).
KNOWN: dict[str, int] = {
    "arbiters/fittsbench_arbiters/policy_blend.py:_policy_rows": 92,
    "arbiters/fittsbench_arbiters/qp_kernels.py:qp_pass_native": 82,
    "fittsbench_cli/fittsbench/analysis/calibration.py:calibrate": 82,
    "fittsbench_cli/fittsbench/analysis/compare.py:compare_paths": 99,
    "fittsbench_cli/fittsbench/analysis/scoring/means.py:condition_means": 85,
    "fittsbench_cli/fittsbench/cli.py:compare": 105,
    "fittsbench_cli/fittsbench/cli.py:live": 82,
    "fittsbench_cli/fittsbench/cli.py:power": 110,
    "fittsbench_cli/fittsbench/cli.py:run": 109,
    "fittsbench_cli/fittsbench/cli.py:validate": 134,
    "fittsbench_cli/fittsbench/live/server.py:run_live": 94,
    "fittsbench_cli/fittsbench/pipelines.py:score_tables": 227,
}


def function_lengths(root: Path = REPO) -> dict[str, int]:
    """Every function and method of the package: ``path:qualified.name`` -> lines."""
    out: dict[str, int] = {}

    class Visitor(ast.NodeVisitor):
        def __init__(self, path: str) -> None:
            self.path, self.stack = path, []

        def visit_ClassDef(self, node: ast.ClassDef) -> None:
            self.stack.append(node.name)
            self.generic_visit(node)
            self.stack.pop()

        def visit_FunctionDef(self, node: ast.FunctionDef | ast.AsyncFunctionDef) -> None:
            name = ".".join([*self.stack, node.name])
            out[f"{self.path}:{name}"] = (node.end_lineno or node.lineno) - node.lineno + 1
            self.stack.append(node.name)
            self.generic_visit(node)
            self.stack.pop()

        visit_AsyncFunctionDef = visit_FunctionDef  # type: ignore[assignment]

    for top in ROOTS:
        for path in sorted((root / top).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            Visitor(rel).visit(ast.parse(path.read_text(encoding="utf-8")))
    return out


def test_no_function_grows_past_the_limit() -> None:
    lengths = function_lengths()
    for name, lines in sorted(lengths.items()):
        if lines <= LIMIT:
            continue
        assert name in KNOWN, f"{name}: {lines} lines, over the limit of 80"
        assert lines <= KNOWN[name], f"{name} grew from {KNOWN[name]} to {lines} lines"


def test_the_list_holds_only_functions_still_over_the_limit() -> None:
    lengths = function_lengths()
    stale = [n for n in KNOWN if lengths.get(n, 0) <= LIMIT]
    assert not stale, f"shorter now or gone: remove them from KNOWN: {stale}"


def test_the_ratchet_sees_a_long_new_function(tmp_path: Path) -> None:
    pkg = tmp_path / "arbiters" / "fittsbench_arbiters"
    pkg.mkdir(parents=True)
    body = "\n".join(f"        x{i} = {i}" for i in range(LIMIT))
    (pkg / "long.py").write_text(f"class A:\n    def f(self):\n{body}\n", encoding="utf-8")
    assert function_lengths(tmp_path) == {"arbiters/fittsbench_arbiters/long.py:A.f": LIMIT + 1}
