"""Limits of what a YAML config may hold, enforced while it is parsed.

A config of fcctl is a few kilobytes and a few hundred values. A file that is far larger, or
whose aliases expand into far more (a "billion laughs": nine aliases of nine aliases of ... of
a list, a few hundred bytes that stand for 10⁹ values), would make every later step (merging
`extends`, locating errors, validating) take minutes and gigabytes. So the composer that turns
the parser's events into the document counts, as it goes, the values the document holds with
every alias expanded, and stops at the first alias or value beyond `LIMITS`: the cost of a
refused file is the cost of reading it up to that point, and the error names its line.

The counts are exact and cheap: a collection's expanded size is known when it is complete (the
values added to the running total while it was composed), so an alias adds the size of its
anchor in one step, however deep the nesting behind it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ruamel.yaml.composer import Composer
from ruamel.yaml.events import AliasEvent
from ruamel.yaml.nodes import ScalarNode


@dataclass(frozen=True)
class YamlLimits:
    """What one YAML document may hold.

    Attributes:
        file_bytes: size of a file (and of a `--set` value) [bytes]; the text of its scalars
            with every alias expanded is held to the same size.
        nodes: values (scalars, lists and mappings, keys included) with every alias expanded.
        depth: nesting of lists and mappings.
    """

    file_bytes: int = 1 << 20
    nodes: int = 50_000
    depth: int = 50


#: The limits the loader applies (replace it, e.g. in a test, to change them).
LIMITS = YamlLimits()


class LimitExceeded(Exception):
    """A document beyond `LIMITS`, or an alias that cannot be expanded; at `mark` (ruamel's
    0-based position of the event), or at the start of the text when None."""

    def __init__(self, message: str, mark: Any = None) -> None:
        super().__init__(message)
        self.message = message
        self.line = None if mark is None else mark.line + 1
        self.column = None if mark is None else mark.column + 1


class BoundedComposer(Composer):
    """ruamel's composer, counting the expanded document as it composes it (see the module)."""

    def __init__(self, loader: Any = None) -> None:
        super().__init__(loader)
        self._reset()

    def _reset(self) -> None:
        self._nodes = 0
        self._chars = 0
        self._sizes: dict[int, tuple[int, int]] = {}  # id(node) -> expanded (nodes, chars)

    def compose_document(self) -> Any:
        self._reset()
        try:
            return super().compose_document()
        finally:
            self._sizes = {}

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.parser.peek_event()
        if isinstance(event, AliasEvent):
            anchored = self.anchors.get(event.anchor)
            if anchored is not None:  # an undefined alias is ruamel's error
                size = self._sizes.get(id(anchored))
                if size is None:
                    raise LimitExceeded(
                        f"alias *{event.anchor} stands inside the value it names (a recursive "
                        "structure): a config cannot hold one",
                        event.start_mark,
                    )
                self._count(*size, event)
            return super().compose_node(parent, index)
        limits = LIMITS
        if self.depth >= limits.depth:
            raise LimitExceeded(
                f"lists and mappings nested deeper than {limits.depth} levels: not a config",
                event.start_mark,
            )
        nodes, chars = self._nodes, self._chars
        self._count(1, 0, event)
        node = super().compose_node(parent, index)
        if isinstance(node, ScalarNode) and isinstance(node.value, str):
            self._count(0, len(node.value), event)
        self._sizes[id(node)] = (self._nodes - nodes, self._chars - chars)
        return node

    def _count(self, nodes: int, chars: int, event: Any) -> None:
        self._nodes += nodes
        self._chars += chars
        limits = LIMITS
        if self._nodes <= limits.nodes and self._chars <= limits.file_bytes:
            return
        what = (
            f"more than {limits.nodes} values"
            if self._nodes > limits.nodes
            else f"more than {limits.file_bytes} characters of values"
        )
        if isinstance(event, AliasEvent):
            message = (
                f"alias *{event.anchor} expands the document to {what} (aliases of aliases "
                "that multiply, a 'billion laughs'?); a config holds a few hundred values"
            )
        else:
            message = f"the document holds {what} by here; a config holds a few hundred values"
        raise LimitExceeded(message, event.start_mark)


def format_bytes(count: float) -> str:
    """A size in bytes for a message: `1 MiB`, `3.2 GiB`, `512 bytes`."""
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if count >= size:
            return f"{count / size:.3g} {unit}"
    return f"{count:.0f} bytes"
