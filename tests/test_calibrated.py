"""Every shipped value chosen to make a run resemble the paper is marked `# CALIBRATED:` in its
config and listed in docs/paper-notes.md ("Calibrated, not predicted"), and nothing else is."""

from __future__ import annotations

import re
from pathlib import Path

from ruamel.yaml import YAML

ROOT = Path(__file__).resolve().parents[1]
MARK = re.compile(r"^[ \t]*([A-Za-z_]\w*):[ \t]*([^#\n]*?)[ \t]*#[ \t]*CALIBRATED:", re.M)


def _marked() -> set[tuple[str, str, str]]:
    found = set()
    for path in sorted((ROOT / "configs").rglob("*.yaml")):
        for key, value in MARK.findall(path.read_text(encoding="utf-8")):
            found.add((str(path.relative_to(ROOT)), key, value))
    return found


def _listed() -> set[tuple[str, str]]:
    notes = (ROOT / "docs" / "paper-notes.md").read_text(encoding="utf-8")
    section = notes.split("## Calibrated, not predicted", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| `(configs/[^`]+)` \| `(\w+)` \|", section, re.M)
    return set(rows)


def test_every_calibrated_mark_is_listed_in_the_paper_notes_and_back() -> None:
    marked = _marked()
    assert len(marked) >= 5
    assert {(path, key) for path, key, _ in marked} == _listed()


def test_each_mark_sits_on_a_value_the_config_really_sets() -> None:
    """The mark is on a key with a value in the YAML (not in a comment of another key)."""
    yaml = YAML(typ="safe")
    for path, key, value in _marked():
        assert value, f"{path}: {key} marked without a value"
        data = yaml.load((ROOT / path).read_text(encoding="utf-8"))
        stack, found = [data], False
        while stack:
            node = stack.pop()
            if isinstance(node, dict):
                found |= key in node
                stack.extend(node.values())
        assert found, f"{path}: no key {key}"
