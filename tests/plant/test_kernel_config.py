"""The compiled kernels' config structs are generated from the pydantic models
(fcctl/csrc/generate_config.py): their fields are the models' fields that have a C++ type, in
declaration order, and a type without a C++ counterpart is left out, named in the header."""

from __future__ import annotations

import types
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import pydantic
import pytest

from fcctl.config import contact, plant
from fcctl.csrc import generate_config as gen

REPO = Path(__file__).resolve().parents[2]
MODELS: dict[str, type[pydantic.BaseModel]] = {
    "PlantConfig": plant.PlantConfig,
    "FrictionConfig": contact.FrictionConfig,
    "ConveyorConfig": contact.ConveyorConfig,
    "ObjectConfig": contact.ObjectConfig,
    "SurfaceStepConfig": contact.SurfaceStepConfig,
    "ContactConfig": contact.ContactConfig,
}


def runtime_cpp_type(annotation: Any, structs: dict[type, str]) -> str | None:
    """The C++ type of a field from the annotation pydantic resolved at import: the oracle for
    the generator, which reads the source text."""
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        return runtime_cpp_type(args[0], structs)
    if origin in (Union, types.UnionType):
        others = [a for a in args if a is not type(None)]
        if len(args) != 2 or len(others) != 1:
            return None
        inner = runtime_cpp_type(others[0], structs)
        return None if inner is None else f"std::optional<{inner}>"
    if origin is Literal:
        return "std::string" if all(isinstance(a, str) for a in args) else None
    if origin is tuple:
        floats = all(runtime_cpp_type(a, structs) == "double" for a in args)
        return {3: "Vector3d", 6: "Vector6d"}.get(len(args)) if floats else None
    if annotation in structs:
        return structs[annotation]
    return {float: "double", int: "int", bool: "bool", str: "std::string"}.get(annotation)


def test_the_sections_are_the_models_the_kernels_read() -> None:
    assert [s.model for s in gen.SECTIONS] == list(MODELS)
    for section in gen.SECTIONS:
        module = plant if section.source.endswith("plant.py") else contact
        assert getattr(module, section.model) is MODELS[section.model]


def test_the_generated_fields_are_the_models_fields_with_a_cpp_type_in_order() -> None:
    generated = gen.section_fields(REPO)
    structs: dict[type, str] = {}
    for section, fields in generated.items():
        model = MODELS[section.model]
        assert [f.name for f in fields] == list(model.model_fields)  # every field, in order
        expected = [
            (name, runtime_cpp_type(info.annotation, structs))
            for name, info in model.model_fields.items()
        ]
        assert [(f.name, f.cpp_type) for f in fields] == expected
        structs[model] = section.struct


def test_the_header_has_each_kind_of_field_and_names_what_it_leaves_out() -> None:
    """A few fields the kernels use, one of each kind (not the whole list: a new parameter
    must not need an edit here), and the one field the object's struct cannot hold."""
    fields = {s.struct: f for s, f in gen.section_fields(REPO).items()}
    contact_fields = {f.name: f.cpp_type for f in fields["Contact"]}
    assert contact_fields["type"] == "std::string"
    assert contact_fields["stiffness"] == "double"
    assert contact_fields["friction"] == "Friction"
    assert contact_fields["object"] == "Object"
    assert contact_fields["surface_step"] == "std::optional<SurfaceStep>"
    assert [(f.name, f.annotation) for f in fields["Object"] if f.cpp_type is None] == [
        ("offset", "PoseConfig")
    ]
    text = gen.header(REPO)
    assert "//   left out: offset: PoseConfig" in text
    assert "X(std::optional<double>, stiffness)" in text
    assert "X(std::optional<Conveyor>, conveyor)" in text
    assert "S(SurfaceStep, FCCTL_SURFACE_STEP_FIELDS)" in text


def _repository(tmp_path: Path, models: str) -> Path:
    (tmp_path / "fcctl" / "schema").mkdir(parents=True)
    (tmp_path / "fcctl" / "schema" / "fields.py").write_text(
        (REPO / "fcctl" / "schema" / "fields.py").read_text(encoding="utf-8")
    )
    (tmp_path / "models.py").write_text(models)
    return tmp_path


MODELS_SOURCE = '''
from typing import Annotated, ClassVar, Literal, Optional
Angle = Annotated[float, "rad"]

class PartConfig(Model):
    gain: Positive

class ThingConfig(Model):
    """A model with one field of every kind."""
    scale: Positive = 1.0
    angle: Angle
    count: Annotated[int, Field(ge=1)]
    flag: bool
    name: Literal["a", "b"]
    quoted: "NonNegative"
    offset: Vec3
    wrench: Vec6
    part: PartConfig
    maybe_part: Optional[PartConfig] = None
    limit: None | Finite = None
    tolerance: ClassVar[float] = 1.0
    _cache: dict
    orientation: Quaternion
    table: dict[str, float]
    pair: tuple[int, int]
    number: Literal[1, 2]
    either: int | str | None
    pose: PoseConfig
    matrix: Matrix6
'''


def test_an_unknown_type_expression_is_left_out_and_named(tmp_path: Path) -> None:
    root = _repository(tmp_path, MODELS_SOURCE)
    sections = (
        gen.Section("Part", "PartConfig", "models.py"),
        gen.Section("Thing", "ThingConfig", "models.py"),
    )
    fields = gen.section_fields(root, sections)[sections[1]]
    assert [(f.name, f.cpp_type) for f in fields] == [
        ("scale", "double"),
        ("angle", "double"),  # an alias of the models' own module
        ("count", "int"),
        ("flag", "bool"),
        ("name", "std::string"),
        ("quoted", "double"),
        ("offset", "Vector3d"),
        ("wrench", "Vector6d"),
        ("part", "Part"),
        ("maybe_part", "std::optional<Part>"),
        ("limit", "std::optional<double>"),
        ("orientation", None),
        ("table", None),
        ("pair", None),
        ("number", None),
        ("either", None),
        ("pose", None),
        ("matrix", None),
    ]
    text = gen.header(root, sections)
    assert "//   left out: orientation: Quaternion" in text
    assert "//   left out: table: dict[str, float]" in text
    assert "X(std::optional<Part>, maybe_part)" in text
    assert ", orientation)" not in text and ", table)" not in text


def test_a_section_holding_a_later_one_is_refused(tmp_path: Path) -> None:
    root = _repository(tmp_path, MODELS_SOURCE)
    sections = (
        gen.Section("Thing", "ThingConfig", "models.py"),
        gen.Section("Part", "PartConfig", "models.py"),
    )
    with pytest.raises(gen.GeneratorError, match=r"ThingConfig\.part holds PartConfig"):
        gen.section_fields(root, sections)


def test_a_missing_model_is_refused(tmp_path: Path) -> None:
    root = _repository(tmp_path, MODELS_SOURCE)
    with pytest.raises(gen.GeneratorError, match="no class GoneConfig"):
        gen.section_fields(root, (gen.Section("Gone", "GoneConfig", "models.py"),))


def test_the_header_is_written_once_and_not_rewritten_unchanged(tmp_path: Path) -> None:
    path = gen.write_header(tmp_path / "include", REPO)
    assert path == tmp_path / "include" / "config_fields.hpp"
    assert path.read_text(encoding="utf-8") == gen.header(REPO)
    stamp = path.stat().st_mtime_ns
    path.touch()
    touched = path.stat().st_mtime_ns
    gen.write_header(tmp_path / "include", REPO)
    assert path.stat().st_mtime_ns == touched >= stamp


def test_the_sources_of_the_header_are_the_build_dependencies() -> None:
    assert gen.model_sources() == [
        "fcctl/config/contact.py",
        "fcctl/config/plant.py",
        "fcctl/schema/fields.py",
    ]
    assert all((REPO / source).is_file() for source in gen.model_sources())


def test_the_generator_imports_nothing_but_the_standard_library() -> None:
    """setup.py loads it by path in pip's build environment, without fcctl's dependencies."""
    import ast

    tree = ast.parse((REPO / "fcctl" / "csrc" / "generate_config.py").read_text("utf-8"))
    imported = {
        alias.name.split(".")[0]
        for node in ast.walk(tree)
        if isinstance(node, ast.Import)
        for alias in node.names
    } | {
        (node.module or "").split(".")[0]
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom)
    }
    assert imported <= {"__future__", "ast", "sys", "collections", "pathlib", "typing"}
