"""Load YAML configs with ruamel.yaml and validate them with pydantic, keeping locations.

Every config format (experiment configs, sensor design specs and results, sweep and comparison
specs) is a pydantic model validated from a `YamlDocument` read here. Every problem is reported
as `file:line:col: dotted.path: message`: ruamel's round-trip loader remembers where each key
and value stands, and pydantic's error `loc` is walked through that tree. Overrides given as
`--set a.b=value` are located at the override itself.
"""

from __future__ import annotations

import copy
import io
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.error import MarkedYAMLError, YAMLError
from ruamel.yaml.reader import ReaderError

from fcctl.errors import ConfigError, Location, Problem
from fcctl.schema import bounds
from fcctl.schema.bounds import BoundedComposer, LimitExceeded, format_bytes
from fcctl.schema.fields import file_name_problem
from fcctl.schema.shipped import (
    expanded,
    find_file,
    find_shipped,
    shipped_configs,
    similar_names,
)

ModelT = TypeVar("ModelT", bound=BaseModel)
T = TypeVar("T")

PathKey = tuple[str | int, ...]

#: pydantic error type of an error that carries several problems across sections, in its
#: context under `problems` as (dotted field path, message): `validate` locates each at its
#: own field.
CROSS_SECTION_ERROR = "cross_section"


_memo: ContextVar[dict[tuple[str, ...], Any] | None] = ContextVar("fcctl_file_memo", default=None)


@contextmanager
def files_read_once() -> Iterator[None]:
    """Within this block each YAML text is parsed once and each derived file result (a sensor
    design) computed once; the files are taken not to change meanwhile.

    A sweep builds every point from the same base experiment: without this it parsed the
    same YAML and computed the same sensor design for each point (23 ms a point, 96 points
    in 2.2 s; now 0.13 s). Every point still gets its own document, so overrides and located errors
    are exactly those of a fresh load.
    """
    token = _memo.set({})
    try:
        yield
    finally:
        _memo.reset(token)


def read_once(key: tuple[str, ...], compute: Callable[[], T]) -> T:
    """`compute()`, or inside `files_read_once` its result from the first call with `key`
    (the result must not be mutated by the caller)."""
    memo = _memo.get()
    if memo is None:
        return compute()
    if key not in memo:
        memo[key] = compute()
    return memo[key]


@dataclass
class YamlDocument:
    """A parsed YAML document that still knows where every node came from."""

    source: str
    data: Any
    # The key paths that overrides set, and where each override was given (`--set a.b=1`).
    overrides: dict[PathKey, str] = field(default_factory=dict)
    # With `extends:`, nodes come from several files: the file of each container, and of each
    # key that a derived file set inside a container of its base.
    sources: dict[int, str] = field(default_factory=dict)
    key_sources: dict[tuple[int, str], str] = field(default_factory=dict)

    @property
    def directory(self) -> Path:
        return Path(self.source).resolve().parent

    def locate(self, loc: Sequence[str | int], *, at_key: bool = False) -> tuple[Location, str]:
        """Location and dotted path for a pydantic error `loc` (or any key path).

        Points at the value, or at the key itself when `at_key` (unknown keys).
        """
        keys = [k for k in loc if isinstance(k, str | int)]
        for n in range(len(keys), 0, -1):
            if tuple(keys[:n]) in self.overrides:
                return Location(self.overrides[tuple(keys[:n])]), _dotted(keys)
        for path, where in self.overrides.items():  # an error about a section an override set
            if keys and tuple(keys) == path[: len(keys)]:
                return Location(where), _dotted(keys)
        node = self.data
        line, col = 0, 0
        source = self.sources.get(id(node), self.source)
        if isinstance(node, CommentedMap | CommentedSeq):
            line, col = node.lc.line, node.lc.col
        used: list[str | int] = []
        for key in keys:
            if isinstance(node, CommentedMap) and isinstance(key, str) and key in node:
                source = self.key_sources.get((id(node), key), self.sources.get(id(node), source))
                placed = key in (node.lc.data or ())  # keys an override added have no position
                if placed:
                    line, col = node.lc.key(key)
                child = node[key]
                if not isinstance(child, CommentedMap | CommentedSeq) and not at_key and placed:
                    line, col = node.lc.value(key)
                node = child
            elif isinstance(node, CommentedSeq) and isinstance(key, int) and 0 <= key < len(node):
                source = self.sources.get(id(node), source)
                if key in (node.lc.data or ()):
                    line, col = node.lc.item(key)
                node = node[key]
            elif isinstance(key, str) and not _is_field_name(key):
                continue  # pydantic's union / function tags, not part of the document
            else:
                used.append(key)
                break  # missing key: point at its parent mapping
            used.append(key)
        if line is None:  # a document built from data, not parsed: no positions
            return Location(source), _dotted(keys)
        return Location(source, line + 1, col + 1), _dotted(keys)

    def tag(self, node: Any, source: str) -> None:
        """Record `source` as the file of every container under `node`."""
        if isinstance(node, CommentedMap):
            self.sources[id(node)] = source
            for value in node.values():
                self.tag(value, source)
        elif isinstance(node, CommentedSeq):
            self.sources[id(node)] = source
            for value in node:
                self.tag(value, source)

    def merge_over(self, base: CommentedMap, derived: CommentedMap, source: str) -> None:
        """Deep-merge `derived` (from file `source`) into `base`: mappings merge, the rest
        (scalars, lists) replaces."""
        for key, value in derived.items():
            old = base.get(key)
            if isinstance(old, CommentedMap) and isinstance(value, CommentedMap):
                self.merge_over(old, value, source)
                continue
            base[key] = value
            base.lc.data[key] = derived.lc.data[key]
            self.key_sources[(id(base), key)] = source


def _is_field_name(key: str) -> bool:
    return key.isidentifier() and not key[:1].isupper()


def _dotted(keys: Iterable[str | int]) -> str:
    return ".".join(str(k) for k in keys)


def _yaml() -> YAML:
    yaml = YAML(typ="rt")
    yaml.allow_duplicate_keys = False
    yaml.Composer = BoundedComposer  # counts the document with aliases expanded (bounds.LIMITS)
    return yaml


def read_yaml(path: str | Path, *, chain: tuple[Path, ...] = ()) -> YamlDocument:
    """Parse a YAML file; missing files and syntax errors become a located ConfigError.

    A top-level `extends: PATH` (relative to the file) loads that file first and merges this
    one over it; each value keeps the location of the file it was written in. Each file is
    held to `bounds.LIMITS` (size, values with aliases expanded, nesting), and a file name with a
    control character is refused before it is looked up.
    """
    source = str(path)
    if (problem := file_name_problem(source)) is not None:
        raise ConfigError.single(source, problem)
    if not chain and not Path(path).exists() and (shipped := find_shipped(path)) is not None:
        path, source = shipped, str(shipped)  # a shipped config by name, from any directory
    text = _read_text(Path(path), source, chain)
    doc = parse_yaml(text, source)
    doc.tag(doc.data, source)
    if "extends" not in doc.data:
        return doc
    base_name = doc.data["extends"]
    line, col = doc.data.lc.value("extends")
    if not isinstance(base_name, str):
        raise ConfigError.single(
            source, "extends: expected a file name", "extends", line + 1, col + 1
        )
    if (problem := file_name_problem(base_name)) is not None:
        raise ConfigError.single(source, f"extends: {problem}", "extends", line + 1, col + 1)
    # Relative to this file, or a shipped name: `extends: paper/point_surface.yaml` anywhere.
    found = find_file(base_name, Path(path).resolve().parent)
    base_path = (found or Path(path).resolve().parent / base_name).resolve()
    if base_path in chain or base_path == Path(path).resolve():
        raise ConfigError.single(
            source, f"extends: circular chain through {base_name}", "extends", line + 1, col + 1
        )
    if not base_path.is_file():
        raise ConfigError.single(
            source, f"extends: file not found: {base_path}", "extends", line + 1, col + 1
        )
    base = read_yaml(base_path, chain=(*chain, Path(path).resolve()))
    del doc.data["extends"]
    base.merge_over(base.data, doc.data, source)
    base.sources.update(doc.sources)
    base.source = source  # the file the user named; relative paths resolve against it
    return base


def _read_text(path: Path, source: str, chain: tuple[Path, ...]) -> str:
    """The text of a config file, read no further than `LIMITS.file_bytes` (a device or a
    pipe that never ends is refused as soon as it passes the limit)."""
    limit = bounds.LIMITS.file_bytes
    try:
        with path.open("rb") as stream:
            data = stream.read(limit + 1)
    except FileNotFoundError:
        if chain or path.is_absolute():
            raise ConfigError.single(source, "no such file") from None
        hint = similar_names(path)
        also = f"; shipped configs like it: {', '.join(hint)}" if hint else ""
        raise ConfigError.single(
            source, f"no such file, nor a shipped config (`fcctl configs` lists them){also}"
        ) from None
    except IsADirectoryError:
        raise ConfigError.single(source, "is a directory, expected a YAML file") from None
    except OSError as exc:
        raise ConfigError.single(source, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise ConfigError.single(
            source,
            f"larger than {format_bytes(limit)}, the size limit of a config file: not a config",
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        column = len(before) - (before.rfind(b"\n") + 1) + 1
        raise ConfigError.single(
            source,
            f"not UTF-8 text (byte 0x{data[exc.start]:02x}): a config is a text file",
            line=line,
            column=column,
        ) from None


def parse_yaml(text: str, source: str) -> YamlDocument:
    """Parse YAML text; `source` names it in messages.

    Raises:
        ConfigError: the text is not YAML, is beyond `bounds.LIMITS`, is empty, or is not one
            mapping; located at the line that shows it.
    """
    if _memo.get() is None:
        data = _load(text, source)
    else:  # a private copy each time: overrides and merges change the tree in place
        data = _tree_copy(read_once(("yaml", source, text), lambda: _load(text, source)))
    if data is None:
        raise ConfigError.single(source, _empty(text), line=1, column=1)
    if not isinstance(data, CommentedMap):
        line, column = _first_content(text)
        if isinstance(data, CommentedSeq):
            what = "a list"
        else:
            shown = repr(data) if len(repr(data)) <= 40 else f"{repr(data)[:37]}..."
            what = f"a single value ({shown})"
        raise ConfigError.single(
            source,
            f"the document is {what}; expected a mapping of keys to values (`key: value` lines)",
            line=line,
            column=column,
        )
    return YamlDocument(source, data)


def _load(text: str, source: str, *, key: str = "", positions: bool = True) -> Any:
    """YAML text as ruamel's tree (an alias is the same object as its anchor, not a copy),
    held to `bounds.LIMITS`. Every problem is a ConfigError at `source` (and its line and column
    when `positions`), about `key`."""
    limit = bounds.LIMITS.file_bytes
    if len(text) > limit:
        raise ConfigError.single(
            source, f"longer than {format_bytes(limit)}, the size limit of a config", key
        )
    try:
        return _yaml().load(text)
    except LimitExceeded as exc:
        message, line, column = exc.message, exc.line, exc.column
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = " ".join(str(p) for p in (exc.context, exc.problem) if p) or str(exc)
        if "expected a single document" in problem:
            problem = "a second document starts here; a config is one YAML document"
        message = f"YAML syntax: {problem}"
        line = mark.line + 1 if mark is not None else None
        column = mark.column + 1 if mark is not None else None
    except ReaderError as exc:
        position = exc.position if isinstance(exc.position, int) else 0
        line = text.count("\n", 0, position) + 1
        column = position - (text.rfind("\n", 0, position) + 1) + 1
        message = (
            f"YAML text cannot hold the control character U+{exc.character:04X}; write it "
            "escaped in a double-quoted string if it is meant"
        )
    except YAMLError as exc:
        message, line, column = f"YAML: {exc}", None, None
    if not positions:
        line = column = None
    raise ConfigError.single(source, message, key, line, column) from None


def _content_lines(text: str) -> Iterator[tuple[int, str]]:
    """(1-based number, line) of the lines that are neither blank nor comments nor `---`."""
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped and not stripped.startswith("#") and stripped not in ("---", "..."):
            yield number, line


def _empty(text: str) -> str:
    """Why a document that parsed to nothing is empty, for its message."""
    expected = "expected a mapping of keys to values (`key: value` lines)"
    if next(_content_lines(text), None) is not None:
        return f"the document is null; {expected}"
    if not text.strip():
        return f"the file is empty; {expected}"
    return f"the file is empty (only comments); {expected}"


def _first_content(text: str) -> tuple[int, int]:
    """Line and column of the document's first value."""
    for number, line in _content_lines(text):
        stripped = line.lstrip()
        column = len(line) - len(stripped) + 1
        if stripped.startswith("--- "):
            column += 4
        return number, column
    return 1, 1


def _tree_copy(node: Any) -> Any:
    """A copy of a parsed tree with its positions (``lc``), without its comments: what
    locating and merging use, at a tenth of the cost of ``copy.deepcopy`` (which copies every
    comment token). Scalars are immutable and shared."""
    if isinstance(node, CommentedMap):
        new: CommentedMap | CommentedSeq = CommentedMap(
            (key, _tree_copy(value)) for key, value in node.items()
        )
    elif isinstance(node, CommentedSeq):
        new = CommentedSeq(_tree_copy(value) for value in node)
    elif isinstance(node, dict | list | set):
        return copy.deepcopy(node)
    else:
        return node
    new.lc.line, new.lc.col = node.lc.line, node.lc.col
    new.lc.data = None if node.lc.data is None else dict(node.lc.data)
    return new


def apply_overrides(doc: YamlDocument, overrides: Sequence[str]) -> None:
    """Apply `a.b.c=value` overrides in place; `value` is parsed as a YAML flow value.

    A problem in an override's value is located at the override, `--set a.b.c=value`.
    """
    for text in overrides:
        where = Location(f"--set {text}")
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError([Problem(where, "", "expected PATH=VALUE, e.g. seed=3")])
        value = _load(raw, where.source, key=key, positions=False) if raw.strip() else None
        _set_path(doc, key, value, where)


def apply_override_values(
    doc: YamlDocument, overrides: Mapping[str, Any], *, name: str = "overrides"
) -> None:
    """Apply overrides given as values, `{"tool.mass": 3.0}`, in place (the Python API's).

    Values are plain data as YAML would give: numbers, strings, booleans, None, lists and
    mappings; tuples, numpy arrays and scalars, paths and pydantic models are turned into
    those first. A problem is located at the override, `overrides['tool.mass']` (`name` and
    the key).

    Raises:
        ConfigError: a key that is not a dotted path, or one that goes through a value that
            is not a section; located at the override.
    """
    for key, value in overrides.items():
        where = Location(f"{name}[{key!r}]")
        if not isinstance(key, str) or not key.strip():
            raise ConfigError([Problem(where, "", "expected a dotted path, e.g. 'tool.mass'")])
        _set_path(doc, key.strip(), yaml_data(value), where)


def yaml_data(value: Any) -> Any:
    """A Python value as the data a parsed YAML document holds: numbers, strings, booleans,
    None, and mappings and lists as ruamel's containers (which overrides walk)."""
    if isinstance(value, BaseModel):
        value = value.model_dump(mode="json")
    elif hasattr(value, "tolist") and callable(value.tolist):  # numpy arrays and scalars
        value = value.tolist()
    elif isinstance(value, PurePath):
        value = str(value)
    if isinstance(value, Mapping):
        return CommentedMap((key, yaml_data(item)) for key, item in value.items())
    if isinstance(value, list | tuple):
        return CommentedSeq(yaml_data(item) for item in value)
    return value


def _set_path(doc: YamlDocument, key: str, value: Any, where: Location) -> None:
    """Set the value at dotted `key` of the document (list items by index), creating the
    sections on the way; `where` locates the override and its problems."""
    parts: list[str | int] = [int(p) if p.isdigit() else p for p in key.split(".")]
    node = doc.data
    for i, part in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(node, CommentedSeq) and isinstance(part, int):
            if part >= len(node):
                raise ConfigError([Problem(where, _dotted(parts[: i + 1]), "index out of range")])
            node = node[part]
            continue
        if not isinstance(node, CommentedMap):
            raise ConfigError([Problem(where, _dotted(parts[:i]), "is not a section")])
        if part not in node or node[part] is None:
            node[part] = CommentedSeq() if isinstance(nxt, int) else CommentedMap()
        node = node[part]
    last = parts[-1]
    in_list = isinstance(node, CommentedSeq) and isinstance(last, int) and last < len(node)
    if in_list or isinstance(node, CommentedMap):
        node[last] = value
    else:
        raise ConfigError([Problem(where, _dotted(parts[:-1]), "is not a section")])
    doc.overrides[tuple(parts)] = where.source


def validate(doc: YamlDocument, model: type[ModelT]) -> ModelT:
    """Validate a document against a pydantic model; every error is located."""
    try:
        return model.model_validate(_plain(doc.data))
    except ValidationError as exc:
        problems = []
        for err in exc.errors(include_url=False):
            if err["type"] == CROSS_SECTION_ERROR:  # several problems, each at its own field
                for dotted, message in err["ctx"]["problems"]:
                    location, path = doc.locate((*err["loc"], *dotted.split(".")))
                    problems.append(Problem(location, path, message))
                continue
            location, path = doc.locate(err["loc"], at_key=err["type"] == "extra_forbidden")
            problems.append(Problem(location, path, _message(err)))
        raise ConfigError(problems) from None


def _message(err: Any) -> str:
    msg = str(err["msg"])
    if err["type"] == "extra_forbidden":
        return "unknown key (not a field of this section)"
    if err["type"] == "missing":
        return "required field is missing"
    msg = msg.removeprefix("Value error, ")
    if "input" in err and err["type"] not in {"missing"}:
        shown = repr(err["input"])
        if len(shown) <= 60 and not isinstance(err["input"], dict | list):
            msg += f" (got {shown})"
    return msg


def _plain(node: Any) -> Any:
    """ruamel's commented containers as plain dict / list, for pydantic."""
    if isinstance(node, dict):
        return {str(k) if not isinstance(k, str) else k: _plain(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_plain(v) for v in node]
    return node


def resolve_file(doc: YamlDocument, value: str, path: PathKey) -> Path:
    """A file named in a config: absolute, relative to the YAML file it is written in, or
    relative to the shipped configs."""
    written_in, _ = doc.locate(path)  # relative to the file the value was written in
    here = Path(written_in.source).resolve().parent if written_in.line else doc.directory
    found = find_file(value, here)
    if found is not None:
        return found.resolve()
    candidate = expanded(value)
    options = (
        [candidate]
        if candidate.is_absolute()
        else [here / candidate, shipped_configs() / candidate]
    )
    location, dotted = doc.locate(path)
    tried = ", ".join(str(o) for o in options)
    raise ConfigError([Problem(location, dotted, f"file not found: {value} (tried {tried})")])


def dump_yaml(data: Any) -> str:
    """Plain data as block-style YAML text."""
    yaml = YAML(typ="safe", pure=True)
    yaml.default_flow_style = None
    yaml.width = 100
    yaml.representer.sort_base_mapping_type_on_output = False  # keep the models' field order
    stream = io.StringIO()
    yaml.dump(data, stream)
    return stream.getvalue()
