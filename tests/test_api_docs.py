"""docs/api.md runs: every ```python block, in order, in one namespace, in an empty
directory (the shipped configs by name), so that the page cannot drift from the API."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import REPO

PAGE = REPO / "docs" / "api.md"
BLOCK = re.compile(r"^```python\n(.*?)^```$", re.MULTILINE | re.DOTALL)


def python_blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown text, in order."""
    return BLOCK.findall(text)


def test_the_block_finder_finds_every_block() -> None:
    text = "a\n```python\nx = 1\n```\n```bash\nls\n```\n```python\ny = x\n```\n"
    assert python_blocks(text) == ["x = 1\n", "y = x\n"]


def test_the_walk_through_of_docs_api_md_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    blocks = python_blocks(PAGE.read_text(encoding="utf-8"))
    assert len(blocks) >= 10
    namespace: dict[str, object] = {"__name__": "docs_api"}
    for number, block in enumerate(blocks, 1):
        code = compile(block, f"{PAGE}:block {number}", "exec")
        exec(code, namespace)
    printed = capsys.readouterr().out
    assert "overrides['tool.mass']: tool.mass: Input should be greater than 0" in printed
    assert "Run('point_surface', status='complete', stages=['4.4'])" in printed
    assert (tmp_path / "runs" / "point_surface" / "fig10_beta.png").is_file()
    assert (tmp_path / "runs" / "friction" / "results.csv").is_file()
