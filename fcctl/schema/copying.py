"""`fcctl init`: copy a shipped config to edit, its file references still working.

A shipped config names other files relative to itself (`extends: ../paper/point_surface.yaml`,
`robot.urdf: ../robots/kr210_r2700.urdf`). In the copy each such reference becomes the
shipped name of its target (`paper/point_surface.yaml`), which every loader finds among the
shipped configs when no file of that name stands next to the copy. With `resolve`, the
`extends` chain is merged into the one file instead, so that it holds every value it sets.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from ruamel.yaml.comments import CommentedMap, CommentedSeq

from fcctl.errors import ConfigError
from fcctl.files import write_atomic
from fcctl.schema.loader import PathKey, YamlDocument, _yaml, read_yaml
from fcctl.schema.shipped import find_shipped, shipped_configs, similar_names

#: Keys whose values name another file, relative to the file they are written in.
FILE_KEYS: tuple[PathKey, ...] = (
    ("extends",),
    ("robot", "urdf"),
    ("sensor", "design"),
    ("base",),
)


def copy_shipped(
    name: str, directory: Path, *, resolve: bool = False, overwrite: bool = False
) -> Path:
    """Copy the shipped config `name` into `directory` (created if missing); returns the file.

    Raises:
        ConfigError: no shipped config of that name, or the target exists (without
            `overwrite`).
    """
    source = find_shipped(name)
    if source is None:
        hint = similar_names(name)
        also = f"; did you mean {', '.join(hint)}?" if hint else ""
        raise ConfigError.single(name, f"no shipped config of that name{also}", path="NAME")
    target = directory / source.name
    if target.exists() and not overwrite:
        raise ConfigError.single(
            str(target), "exists; choose another directory or pass --overwrite", path="DIR"
        )
    shipped_name = source.relative_to(shipped_configs()).as_posix()
    if source.suffix != ".yaml":
        text = source.read_text(encoding="utf-8")
    elif resolve:
        doc = read_yaml(source)
        _rename_references(doc, doc.data)
        text = _header(shipped_name, merged=True) + _dump(doc.data)
    else:
        doc = read_yaml_alone(source)
        _rename_references(doc, doc.data)
        text = _header(shipped_name, merged=False) + _dump(doc.data)
    directory.mkdir(parents=True, exist_ok=True)
    write_atomic(target, text)
    return target


def read_yaml_alone(path: Path) -> YamlDocument:
    """The file itself, its `extends` left as written (not merged)."""
    doc = YamlDocument(str(path), _yaml().load(path.read_text(encoding="utf-8")))
    doc.tag(doc.data, str(path))
    return doc


def _rename_references(doc: YamlDocument, data: Any) -> None:
    """Every relative file reference that points into the shipped folder becomes the shipped
    name of its target."""
    keys = [*FILE_KEYS]
    variants = data.get("variants") if isinstance(data, CommentedMap) else None
    if isinstance(variants, CommentedSeq):
        keys += [("variants", i, "config") for i in range(len(variants))]
    for key in keys:
        parent = _parent(data, key)
        if parent is None or not isinstance(parent.get(key[-1]), str):
            continue
        value = parent[key[-1]]
        if Path(value).is_absolute():
            continue
        written_in, _ = doc.locate(key)
        target = (Path(written_in.source).resolve().parent / value).resolve()
        root = shipped_configs().resolve()
        if target.is_file() and target.is_relative_to(root):
            parent[key[-1]] = target.relative_to(root).as_posix()


def _parent(data: Any, key: PathKey) -> Any:
    node = data
    for part in key[:-1]:
        if isinstance(node, CommentedMap) and isinstance(part, str):
            node = node.get(part)
        elif isinstance(node, CommentedSeq) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            return None
    return node if isinstance(node, CommentedMap) else None


def _header(name: str, *, merged: bool) -> str:
    how = (
        "its `extends` chain merged into this one file"
        if merged
        else "file references renamed to shipped names, found when no such file stands here"
    )
    return f"# Copied by `fcctl init` from the shipped {name}: {how}.\n"


def _dump(data: Any) -> str:
    stream = io.StringIO()
    yaml = _yaml()
    yaml.width = 100
    yaml.dump(data, stream)
    return stream.getvalue()


__all__ = ["copy_shipped", "find_shipped"]
