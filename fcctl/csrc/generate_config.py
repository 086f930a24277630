"""The field lists of the compiled kernels' config structs, generated from the pydantic models.

fcctl/csrc/config.hpp declares one C++ struct per configuration section the kernels read, and a
reader that fills it from the pydantic model object field by field. The fields come from here:
this module reads the models' source with `ast` (setup.py runs it in pip's isolated build
environment, where neither pydantic nor fcctl can be imported) and writes one X-macro list per
section into a header of the build's temporary directory, which config.hpp includes. So a new
field of a section reaches the kernels without a line of C++ plumbing.

Type mapping (after resolving the aliases of fcctl/schema/fields.py and `Annotated[T, ...]` to
T; pydantic checks the constraints, the kernels read validated values):

    float                        -> double
    int                          -> int
    bool                         -> bool
    str, Literal["a", "b", ...]  -> std::string
    tuple of 3 / 6 floats        -> Vector3d / Vector6d
    a model of an earlier SECTION -> its struct
    X | None, Optional[X]        -> std::optional<X>

A field of any other type (another model such as PoseConfig, a matrix, a list, an unknown name)
is left out of its struct and named in a comment of the header: the kernels cannot read it, and
a kernel that uses it anyway fails to compile at that use (no member of that name).

Pure Python and standard library only, importable by path (setup.py) and as
`fcctl.csrc.generate_config` (the tests). Command line: `python generate_config.py OUT_DIR
[ROOT]` writes OUT_DIR/config_fields.hpp from the repository at ROOT (default: the current
directory).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

#: The header this module writes, as config.hpp includes it.
HEADER = "config_fields.hpp"


class Section(NamedTuple):
    """A configuration section the kernels read: a pydantic model and the struct of it."""

    struct: str  #: C++ struct in fcctl::config
    model: str  #: pydantic class
    source: str  #: module defining the class, relative to the repository root


class Field(NamedTuple):
    """A field of a model as the generator sees it."""

    name: str
    annotation: str  #: the type expression as written
    cpp_type: str | None  #: None: no C++ type, left out of the struct


#: In declaration order: a struct may hold the structs of sections above it.
SECTIONS: tuple[Section, ...] = (
    Section("Plant", "PlantConfig", "fcctl/config/plant.py"),
    Section("Friction", "FrictionConfig", "fcctl/config/contact.py"),
    Section("Conveyor", "ConveyorConfig", "fcctl/config/contact.py"),
    Section("Object", "ObjectConfig", "fcctl/config/contact.py"),
    Section("SurfaceStep", "SurfaceStepConfig", "fcctl/config/contact.py"),
    Section("Contact", "ContactConfig", "fcctl/config/contact.py"),
)

#: Modules whose module-level type aliases (`Positive = Annotated[float, ...]`) the models use.
ALIAS_SOURCES: tuple[str, ...] = ("fcctl/schema/fields.py",)

SCALARS: Mapping[str, str] = {"float": "double", "int": "int", "bool": "bool", "str": "std::string"}
VECTORS: Mapping[int, str] = {3: "Vector3d", 6: "Vector6d"}


def model_sources(sections: Sequence[Section] = SECTIONS) -> list[str]:
    """The sources the header is generated from, relative to the repository root."""
    return sorted({*ALIAS_SOURCES, *(s.source for s in sections)})


class GeneratorError(ValueError):
    """The models cannot be turned into field lists (a class missing, sections out of order)."""


def aliases_of(tree: ast.Module) -> dict[str, ast.expr]:
    """Module-level `Name = <type expression>` and `type Name = ...` assignments."""
    found: dict[str, ast.expr] = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
            if isinstance(target, ast.Name):
                found[target.id] = node.value
        elif (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and node.value is not None
            and ast.unparse(node.annotation) in ("TypeAlias", "typing.TypeAlias")
        ):
            found[node.target.id] = node.value
    return found


def class_fields(tree: ast.Module, model: str) -> list[tuple[str, ast.expr]]:
    """The annotated fields of class `model` in declaration order (as pydantic sees them:
    no ClassVar, no private `_name`)."""
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name == model:
            fields = []
            for item in node.body:
                if not (isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name)):
                    continue
                name = item.target.id
                if name.startswith("_") or _head(item.annotation) in ("ClassVar", "InitVar"):
                    continue
                fields.append((name, item.annotation))
            return fields
    raise GeneratorError(f"no class {model} in the source")


def _head(expr: ast.expr) -> str | None:
    """The last name of `expr` or of its subscripted base: `typing.Literal[...]` → Literal."""
    if isinstance(expr, ast.Subscript):
        expr = expr.value
    if isinstance(expr, ast.Attribute):
        return expr.attr
    if isinstance(expr, ast.Name):
        return expr.id
    return None


def _items(expr: ast.Subscript) -> list[ast.expr]:
    index = expr.slice
    return list(index.elts) if isinstance(index, ast.Tuple) else [index]


def _is_none(expr: ast.expr) -> bool:
    return isinstance(expr, ast.Constant) and expr.value is None


def cpp_type(
    expr: ast.expr, aliases: Mapping[str, ast.expr], structs: Mapping[str, str]
) -> str | None:
    """The C++ type of a field's type expression, or None if the kernels cannot read it.

    Args:
        expr: the annotation.
        aliases: type alias name → its definition, resolved recursively.
        structs: pydantic class name → C++ struct, of the sections declared so far.
    """
    return _cpp_type(expr, aliases, structs, frozenset())


def _cpp_type(
    expr: ast.expr,
    aliases: Mapping[str, ast.expr],
    structs: Mapping[str, str],
    seen: frozenset[str],
) -> str | None:
    def recurse(inner: ast.expr) -> str | None:
        return _cpp_type(inner, aliases, structs, seen)

    if isinstance(expr, ast.Constant) and isinstance(expr.value, str):
        return recurse(ast.parse(expr.value, mode="eval").body)  # a quoted annotation
    if isinstance(expr, ast.BinOp) and isinstance(expr.op, ast.BitOr):
        return _optional([expr.left, expr.right], recurse)
    head = _head(expr)
    if isinstance(expr, ast.Subscript):
        items = _items(expr)
        if head == "Annotated":
            return recurse(items[0])
        if head == "Optional":
            return _optional([items[0], ast.Constant(None)], recurse)
        if head == "Union":
            return _optional(items, recurse)
        if head == "Literal":
            values = [item.value for item in items if isinstance(item, ast.Constant)]
            strings = len(values) == len(items) and all(isinstance(v, str) for v in values)
            return "std::string" if strings else None
        if head == "tuple" and items and not any(isinstance(i, ast.Constant) for i in items):
            floats = all(recurse(item) == "double" for item in items)
            return VECTORS.get(len(items)) if floats else None
        return None
    if isinstance(expr, ast.Name):
        name = expr.id
        if name in structs:
            return structs[name]
        if name in aliases and name not in seen:
            return _cpp_type(aliases[name], aliases, structs, seen | {name})
        return SCALARS.get(name)
    return None


def _optional(members: Sequence[ast.expr], recurse: Callable[[ast.expr], str | None]) -> str | None:
    """`X | None` → std::optional<X>; any other union has no C++ type."""
    others = [m for m in members if not _is_none(m)]
    if len(others) != 1 or len(members) != 2:
        return None
    inner = recurse(others[0])
    return None if inner is None else f"std::optional<{inner}>"


def _parse(root: Path, source: str, cache: dict[str, ast.Module]) -> ast.Module:
    if source not in cache:
        path = root / source
        cache[source] = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return cache[source]


def section_fields(
    root: Path, sections: Sequence[Section] = SECTIONS
) -> dict[Section, list[Field]]:
    """Every section's fields, with their C++ types (None: left out), from the sources at
    `root`."""
    cache: dict[str, ast.Module] = {}
    shared: dict[str, ast.expr] = {}
    for source in ALIAS_SOURCES:
        if (root / source).is_file():
            shared.update(aliases_of(_parse(root, source, cache)))
    structs: dict[str, str] = {}
    result: dict[Section, list[Field]] = {}
    for section in sections:
        tree = _parse(root, section.source, cache)
        aliases = {**shared, **aliases_of(tree)}
        fields = class_fields(tree, section.model)
        later = {s.model for s in sections} - set(structs) - {section.model}
        for name, annotation in fields:
            used = {n.id for n in ast.walk(annotation) if isinstance(n, ast.Name)} & later
            if used:
                raise GeneratorError(
                    f"{section.model}.{name} holds {', '.join(sorted(used))}, a section listed "
                    f"after it in SECTIONS of {Path(__file__).name}: list that one first"
                )
        result[section] = [
            Field(name, ast.unparse(annotation), cpp_type(annotation, aliases, structs))
            for name, annotation in fields
        ]
        structs[section.model] = section.struct
    return result


def macro_name(struct: str) -> str:
    """FCCTL_<STRUCT>_FIELDS, with the struct's CamelCase in upper snake case."""
    snake = "".join(f"_{c}" if c.isupper() and i else c for i, c in enumerate(struct))
    return f"FCCTL_{snake.upper()}_FIELDS"


def _macro(name: str, lines: Iterable[str]) -> list[str]:
    body = [f"#define {name}", *(f"  {line}" for line in lines)]
    width = max(len(line) for line in body) + 1
    return [
        *(line.ljust(width) + "\\" for line in body[:-1]),
        body[-1],
        "",
    ]


def header(root: Path, sections: Sequence[Section] = SECTIONS) -> str:
    """The generated header: one FCCTL_<STRUCT>_FIELDS(X) list of X(type, name) per section,
    and FCCTL_CONFIG_SECTIONS(S), which calls S(Struct, FCCTL_<STRUCT>_FIELDS) per section."""
    out = [
        f"// Generated by fcctl/csrc/{Path(__file__).name} from the pydantic models; do not edit.",
        "// The field lists of the config structs of config.hpp, one X(type, name) per field.",
        "#pragma once",
        "",
    ]
    for section, fields in section_fields(root, sections).items():
        out.append(f"// {section.model} ({section.source})")
        out += [f"//   left out: {f.name}: {f.annotation}" for f in fields if f.cpp_type is None]
        kept = [f"X({f.cpp_type}, {f.name})" for f in fields if f.cpp_type is not None]
        out += _macro(f"{macro_name(section.struct)}(X)", kept or ["/* no readable field */"])
    out += _macro(
        "FCCTL_CONFIG_SECTIONS(S)", [f"S({s.struct}, {macro_name(s.struct)})" for s in sections]
    )
    return "\n".join(out).rstrip("\n") + "\n"


def write_header(out_dir: Path, root: Path) -> Path:
    """Write `out_dir`/config_fields.hpp from the sources at `root`; an unchanged header is
    not rewritten (its time stamp would make every build recompile)."""
    text = header(root)
    path = out_dir / HEADER
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        out_dir.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return path


def main(argv: Sequence[str]) -> int:
    if len(argv) not in (1, 2):
        sys.stderr.write(f"usage: {Path(__file__).name} OUT_DIR [ROOT]\n")
        return 2
    root = Path(argv[1]) if len(argv) == 2 else Path.cwd()
    sys.stdout.write(f"{write_header(Path(argv[0]), root)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
