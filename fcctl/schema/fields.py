"""Field types and the base model shared by every config format.

Units are SI throughout (m, rad, N, N·m, kg, s); the formats say what each field means.
6-vectors are (x, y, z, α, β, γ) = (translation, rotation) or (force, torque), and a 6×6 matrix
maps one such vector onto another in the same order.
"""

from __future__ import annotations

import numbers
import unicodedata
from collections.abc import Mapping
from typing import Annotated, Any, Self

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field

from fcctl.errors import escaped


def _number(value: Any, what: str = "a valid number") -> Any:
    """A physical quantity is a YAML number: `true` is not 1 kg, and `"60"` (quoted) is text,
    not 60 (pydantic's lax mode would take both)."""
    if isinstance(value, bool | np.bool_):
        raise ValueError(f"Input should be {what}, not a boolean")
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            raise ValueError(f"Input should be {what}, not text") from None
        raise ValueError(f"Input should be {what}, not text: write it without quotes")
    return value


def _integer(value: Any) -> Any:
    """A count or an index is a YAML number too; 3.0 is taken as 3 (a value computed by a
    sweep), 3.5 is refused by pydantic."""
    value = _number(value, "a valid integer")
    if isinstance(value, numbers.Integral):
        return int(value)
    return value


def control_characters(text: str) -> str:
    """The control characters (NUL, newline, escape, ...) in `text`, escaped and comma
    separated; empty when there are none."""
    found = dict.fromkeys(ch for ch in text if unicodedata.category(ch) == "Cc")
    return ", ".join(escaped(ch) for ch in found)


#: The longest file name (one part of a path) and path the file systems fcctl runs on take.
NAME_MAX, PATH_MAX = 255, 4096


def file_name_problem(value: str) -> str | None:
    """Why `value` cannot name a file (control characters, a part or the whole too long for
    the file system); None if it can."""
    if bad := control_characters(value):
        return f"cannot hold control characters ({bad}): it names a file or directory"
    if len(value.encode("utf-8", "surrogateescape")) > PATH_MAX:
        return f"a path longer than {PATH_MAX} bytes: no file system takes it"
    if any(len(part.encode("utf-8", "surrogateescape")) > NAME_MAX for part in value.split("/")):
        return f"a file name longer than {NAME_MAX} bytes: no file system takes it"
    return None


def _file_name(value: str) -> str:
    if (problem := file_name_problem(value)) is not None:
        raise ValueError(problem)
    return value


#: A float that must be given as a number (not a boolean, not text); constrain it further
#: with `Annotated[Real, Field(...)]`.
Real = Annotated[float, BeforeValidator(_number)]
#: An integer that must be given as a number (3 or 3.0, not `true` or `"3"`).
Integer = Annotated[int, BeforeValidator(_integer)]
Finite = Annotated[Real, Field(allow_inf_nan=False)]
Positive = Annotated[Real, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[Real, Field(ge=0.0, allow_inf_nan=False)]
#: A file a config names (relative to the file it is written in), or a name used for a file or
#: directory (an experiment's run directory): no control characters.
FileName = Annotated[str, AfterValidator(_file_name)]
Vec3 = tuple[Finite, Finite, Finite]
Vec6 = tuple[Finite, Finite, Finite, Finite, Finite, Finite]
PositiveVec6 = tuple[Positive, Positive, Positive, Positive, Positive, Positive]
NonNegativeVec6 = tuple[
    NonNegative, NonNegative, NonNegative, NonNegative, NonNegative, NonNegative
]
Matrix6 = tuple[Vec6, Vec6, Vec6, Vec6, Vec6, Vec6]


class Model(BaseModel):
    """Base of every config model: immutable, no unknown keys, every change validated.

    Attribute assignment is refused (frozen). `model_copy(update=...)` validates the copy
    as loading does, unlike pydantic's own, which sets the values unchecked: a config
    changed in code is as valid as one read from a file.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Self:
        """A copy with the fields in `update` replaced, validated like the model itself.

        The fields this model was given explicitly, with `update` over them, are validated
        again (every field and model validator, the cross-section checks of an experiment
        included); the others take their defaults, as they had. Nested models that are
        already instances of their class pass as they are (pydantic does not revalidate
        them), so that a copy costs little more than the checks of this one level.

        Args:
            update: field name → new value (a model instance or plain data for a section).
            deep: copy the result deeply, as pydantic's `model_copy` does.

        Raises:
            pydantic.ValidationError: a value is not valid, or a key names no field.
        """
        if not update:
            return super().model_copy(deep=deep)
        data = {name: getattr(self, name) for name in self.model_fields_set}
        data.update(update)
        copied = self.model_validate(data)
        return super(Model, copied).model_copy(deep=True) if deep else copied


def check_stiffness_matrix(matrix: np.ndarray) -> None:
    """Raise ValueError unless `matrix` is a symmetric positive definite 6×6 stiffness.

    Shared by every format that carries a stiffness (an experiment's sensor, a sensor design
    result), so that each rejects the same matrices with the same message.
    """
    if matrix.shape != (6, 6):
        raise ValueError("stiffness matrix must be 6×6")
    if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-9 * float(np.abs(matrix).max())):
        raise ValueError("stiffness matrix must be symmetric")
    eig = np.linalg.eigvalsh(matrix)
    if eig[0] <= 0.0:
        axes = ("x", "y", "z", "α", "β", "γ")
        weakest = np.linalg.eigh(matrix)[1][:, 0]
        raise ValueError(
            "stiffness matrix must be positive definite; it cannot carry load along "
            f"{axes[int(np.argmax(np.abs(weakest)))]}"
        )
