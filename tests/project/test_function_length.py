"""The house rule on function length: no function of the package is over 80 lines.

A command of the command line (a function registered as a typer command) is measured by its
body, after its signature: the signature holds the command's option declarations (each option's
type, default, bounds and help text), which is the command line's documentation rather than
code. Everything else is measured whole, from ``def`` to its last line."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.project.test_layers import source_roots

REPO = Path(__file__).resolve().parents[2]
#: pyproject's source roots (fittsbench_cli, arbiters, human_models), each holding a package.
ROOTS = tuple(root.name for root in source_roots(REPO))
LIMIT = 80
#: The decorators that register a typer command: the command line's own ``@_command(...)``
#: (``fittsbench_cli/fittsbench/cli.py``) and typer's ``@app.command(...)``.
COMMAND_DECORATORS = ("_command", "command")


def is_command(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Whether the function is registered as a typer command by one of its decorators."""
    for decorator in node.decorator_list:
        target = decorator.func if isinstance(decorator, ast.Call) else decorator
        if isinstance(target, ast.Attribute):
            name = target.attr
        elif isinstance(target, ast.Name):
            name = target.id
        else:
            continue
        if name in COMMAND_DECORATORS:
            return True
    return False


def function_lengths(root: Path = REPO) -> dict[str, int]:
    """Every function and method of the package: ``path:qualified.name`` -> lines (a
    command's: the lines of its body, from the first line after its signature)."""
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
            first = node.body[0].lineno if is_command(node) else node.lineno
            out[f"{self.path}:{name}"] = (node.end_lineno or node.lineno) - first + 1
            self.stack.append(node.name)
            self.generic_visit(node)
            self.stack.pop()

        visit_AsyncFunctionDef = visit_FunctionDef  # type: ignore[assignment]

    for top in ROOTS:
        for path in sorted((root / top).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            Visitor(rel).visit(ast.parse(path.read_text(encoding="utf-8")))
    return out


def over_the_limit(root: Path = REPO) -> dict[str, int]:
    """The functions over the limit, with their lengths."""
    return {name: n for name, n in sorted(function_lengths(root).items()) if n > LIMIT}


def test_no_function_is_over_80_lines() -> None:
    over = over_the_limit()
    assert not over, f"over the limit of {LIMIT} lines: {over}"


def test_the_ratchet_sees_a_long_new_function(tmp_path: Path) -> None:
    pkg = tmp_path / "arbiters" / "fittsbench_arbiters"
    pkg.mkdir(parents=True)
    body = "\n".join(f"        x{i} = {i}" for i in range(LIMIT))
    (pkg / "long.py").write_text(f"class A:\n    def f(self):\n{body}\n", encoding="utf-8")
    assert function_lengths(tmp_path) == {"arbiters/fittsbench_arbiters/long.py:A.f": LIMIT + 1}
    assert over_the_limit(tmp_path) == {"arbiters/fittsbench_arbiters/long.py:A.f": LIMIT + 1}


def test_a_command_is_measured_by_its_body(tmp_path: Path) -> None:
    """Long option declarations pass; a long body, or a long function that is no command,
    does not."""
    pkg = tmp_path / "fittsbench_cli" / "fittsbench"
    pkg.mkdir(parents=True)
    options = "".join(
        f"    o{i}: Annotated[int, typer.Option(help='option {i}')] = {i},\n" for i in range(LIMIT)
    )

    def body(n: int) -> str:
        return "".join(f"    x{i} = o0 + {i}\n" for i in range(n))

    (pkg / "cli.py").write_text(
        "@_command()\n"
        f"def short(\n{options}) -> None:\n    '''A short body.'''\n{body(3)}\n\n"
        "@app.command('long-body')\n"
        f"def long_body(\n{options}) -> None:\n{body(LIMIT + 1)}\n\n"
        f"def declared(\n{options}) -> None:\n{body(3)}",
        encoding="utf-8",
    )
    lengths = function_lengths(tmp_path)
    assert lengths["fittsbench_cli/fittsbench/cli.py:short"] == 4  # the docstring and 3 lines
    assert lengths["fittsbench_cli/fittsbench/cli.py:declared"] == LIMIT + 5  # not a command: whole
    assert over_the_limit(tmp_path) == {
        "fittsbench_cli/fittsbench/cli.py:declared": LIMIT + 5,
        "fittsbench_cli/fittsbench/cli.py:long_body": LIMIT + 1,
    }


def test_the_commands_measured_by_their_body_are_the_registered_ones() -> None:
    """The decorators the ratchet reads find exactly the functions typer registered."""
    from fittsbench.cli import app

    tree = ast.parse(
        (REPO / "fittsbench_cli" / "fittsbench" / "cli.py").read_text(encoding="utf-8")
    )
    found = {
        node.name
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and is_command(node)
    }
    registered = {info.callback.__name__ for info in app.registered_commands if info.callback}
    assert found == registered
    assert {"run", "score", "compare", "validate", "power", "live"} <= found
