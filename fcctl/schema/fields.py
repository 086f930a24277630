"""Field types and the base model shared by every config format.

Units are SI throughout (m, rad, N, N·m, kg, s); the formats say what each field means.
6-vectors are (x, y, z, α, β, γ) = (translation, rotation) or (force, torque), and a 6×6 matrix
maps one such vector onto another in the same order.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
Vec6 = tuple[Finite, Finite, Finite, Finite, Finite, Finite]
PositiveVec6 = tuple[Positive, Positive, Positive, Positive, Positive, Positive]
NonNegativeVec6 = tuple[
    NonNegative, NonNegative, NonNegative, NonNegative, NonNegative, NonNegative
]
Matrix6 = tuple[Vec6, Vec6, Vec6, Vec6, Vec6, Vec6]


class Model(BaseModel):
    """Base of every config model: immutable, no unknown keys."""

    model_config = ConfigDict(frozen=True, extra="forbid")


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
