"""The configs shipped inside the package: where they are, what each is, and finding one by name.

The repository's `configs/` is installed as `fcctl/configs/`, so the paths the docs and the
`--help` texts give (`configs/paper/point_surface.yaml`) work inside a clone, and the same
names work anywhere after a plain install: a relative path that does not exist from the
current directory is looked up among the shipped configs, with or without the `configs/`
prefix and the `.yaml` suffix, or by a unique file name (`point_surface`).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path, PurePosixPath

#: What each shipped folder holds: the command that takes its files.
KINDS = {
    "paper": "experiment",
    "examples": "experiment",
    "section2": "experiment",
    "sweeps": "sweep",
    "comparisons": "comparison",
    "sensors": "sensor design",
    "robots": "robot model",
}
#: The command that takes each kind of file.
COMMANDS = {
    "experiment": "fcctl simulate",
    "sweep": "fcctl sweep",
    "comparison": "fcctl compare",
    "sensor design": "fcctl design-sensor",
    "robot model": "robot.urdf",
}
SUFFIXES = (".yaml", ".urdf")


def shipped_configs() -> Path:
    """Directory of the configs shipped inside the package (`configs/` of the repository)."""
    return Path(str(resources.files("fcctl") / "configs"))


@dataclass(frozen=True)
class ShippedConfig:
    """One shipped file: its name (relative to the shipped folder), kind and description."""

    name: str
    kind: str
    description: str
    path: Path


def shipped_files() -> list[Path]:
    """Every shipped config file, by folder and name."""
    return sorted(p for p in shipped_configs().rglob("*") if p.suffix in SUFFIXES and p.is_file())


def catalogue() -> list[ShippedConfig]:
    """Every shipped config with its kind and description (this reads each file)."""
    root = shipped_configs()
    found = []
    for path in shipped_files():
        name = path.relative_to(root).as_posix()
        kind = KINDS.get(name.split("/")[0], "file")
        found.append(ShippedConfig(name, kind, description(path), path))
    return found


def description(path: Path) -> str:
    """A file's top-level `description:` or else the first sentence of its leading comment
    block (YAML `#` lines, or the first XML comment of a URDF), on one line."""
    text = path.read_text(encoding="utf-8")
    for line in text.splitlines():
        if line.startswith("description:"):  # a plain scalar in every shipped file
            return line.partition(":")[2].split(" #")[0].strip().strip("'\"")
    if path.suffix == ".urdf":
        start = text.find("<!--")
        end = text.find("-->", start)
        block = text[start + 4 : end] if start >= 0 and end > start else ""
    else:
        lines: list[str] = []
        for line in text.splitlines():
            stripped = line.strip()
            if not stripped.startswith("#"):
                break
            body = stripped.lstrip("#").strip()
            if not body and lines:  # the first paragraph only
                break
            lines.append(body)
        block = " ".join(lines)
    return first_sentence(" ".join(block.split()))


def first_sentence(text: str) -> str:
    """Up to the first full stop that ends a sentence (not one in "Fig. 9" or "e.g.")."""
    for i, char in enumerate(text):
        if char != "." or (i + 1 < len(text) and text[i + 1] != " "):
            continue
        word = text[: i + 1].rsplit(" ", 1)[-1]
        if word in {"Fig.", "e.g.", "i.e.", "cf.", "vs.", "eq.", "Eq.", "approx."}:
            continue
        return text[: i + 1]
    return text


def find_shipped(name: str | Path) -> Path | None:
    """The shipped file a relative `name` means, or None.

    Tried in order: `name` under the shipped folder, without a leading `configs/`, each with
    `.yaml` added when it has no suffix; then a unique file name (stem or name) among all
    shipped files.
    """
    posix = PurePosixPath(Path(name).as_posix())
    if posix.is_absolute() or ".." in posix.parts:
        return None
    root = shipped_configs()
    parts = posix.parts[1:] if posix.parts[:1] == ("configs",) else posix.parts
    if not parts:
        return None
    relative = PurePosixPath(*parts)
    for candidate in (relative, relative.with_name(relative.name + ".yaml")):
        if candidate.suffix in SUFFIXES and (root / candidate).is_file():
            return root / candidate
    if len(parts) == 1:
        matches = [path for path in shipped_files() if parts[0] in {path.name, path.stem}]
        if len(matches) == 1:
            return matches[0]
    return None


def find_file(value: str | Path, here: Path) -> Path | None:
    """The file a config names: `value` itself when absolute, else relative to `here` (the
    directory of the file it is written in), else the shipped config of that name."""
    candidate = expanded(value)
    if candidate.is_absolute():
        return candidate if _is_file(candidate) else None
    if _is_file(here / candidate):
        return here / candidate
    return find_shipped(candidate)


def expanded(value: str | Path) -> Path:
    """`value` as a path with `~` expanded (left as it is for a `~user` of no user)."""
    try:
        return Path(value).expanduser()
    except RuntimeError:
        return Path(value)


def _is_file(path: Path) -> bool:
    """`path.is_file()`, False also where the file system refuses to look (a directory that
    may not be read, a name too long)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def similar_names(name: str | Path, count: int = 3) -> list[str]:
    """Shipped names close to `name` (as a path, or by file name), for a 'did you mean' hint."""
    import difflib

    root = shipped_configs()
    names = [path.relative_to(root).as_posix() for path in shipped_files()]
    given = Path(name).as_posix().removeprefix("configs/")
    close = difflib.get_close_matches(given, names, n=count, cutoff=0.8)
    stems = {Path(n).stem: n for n in names}
    close += [stems[s] for s in difflib.get_close_matches(Path(given).stem, stems, cutoff=0.8)]
    return list(dict.fromkeys(close))[:count]
