"""A bounded YAML loader: safe types only, and limits on what a small file can make.

A few hundred bytes of YAML aliases can stand for billions of values (an "alias bomb"), and a
few thousand nested brackets exhaust Python's recursion; both are refused while the document is
composed, before anything is built, with the line and column of the offending node.
"""

from __future__ import annotations

from typing import Any

import yaml

#: Deepest nesting of mappings and lists a fittsbench YAML file needs (a scenario uses 5).
MAX_DEPTH = 40
#: Most alias references (``*name``) in one document.
MAX_ALIASES = 200
#: Most values (scalars, lists, mappings) a document may expand to, aliases followed.
MAX_NODES = 200_000
#: Largest YAML text read [bytes].
MAX_BYTES = 5_000_000


def _error(problem: str, node_or_mark: Any) -> yaml.MarkedYAMLError:
    mark = getattr(node_or_mark, "start_mark", node_or_mark)
    return yaml.MarkedYAMLError(problem=problem, problem_mark=mark)


class BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with the limits above."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _error(
                    f"more than {MAX_ALIASES} alias references (*name); valid: at most "
                    f"{MAX_ALIASES}",
                    self.peek_event().start_mark,
                )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _error(
                    f"nested more than {MAX_DEPTH} levels deep; valid: at most {MAX_DEPTH}",
                    self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self) -> Any:
        node = super().compose_document()
        expanded_size(node)
        return node


def expanded_size(node: Any, limit: int = MAX_NODES) -> int:
    """Values ``node`` stands for with every alias followed; raises past ``limit`` or on a
    node that contains itself."""
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def size(n: Any) -> int:
        key = id(n)
        if key in sizes:
            return sizes[key]
        if key in active:
            raise _error("an alias refers to the node that contains it", n)
        active.add(key)
        total = 1
        if isinstance(n, yaml.SequenceNode):
            total += sum(size(child) for child in n.value)
        elif isinstance(n, yaml.MappingNode):
            total += sum(size(k) + size(v) for k, v in n.value)
        active.discard(key)
        if total > limit:
            raise _error(
                f"expands to more than {limit:,} values (aliases followed); valid: at most "
                f"{limit:,}",
                n,
            )
        sizes[key] = total
        return total

    return size(node) if node is not None else 0


def load_yaml(text: str, source: str = "<yaml>") -> Any:
    """Parse one YAML document with :class:`BoundedLoader`.

    Raises:
        yaml.YAMLError: malformed YAML, or past a limit (with the problem and its position).
    """
    if len(text) > MAX_BYTES:
        raise yaml.YAMLError(
            f"{source}: {len(text):,} characters; valid: at most {MAX_BYTES:,} for a YAML file"
        )
    return yaml.load(text, Loader=BoundedLoader)  # noqa: S506 - a SafeLoader subclass
