"""Small dense solves in the hot loops.

`numpy.linalg.solve` spends ~4 µs per 6×6 call on argument checks; LAPACK's dgesv through
scipy (already a dependency) takes under 1 µs. The loops solve a few thousand such systems per
run (inverse kinematics, joint-space tangents, the ideal robot's tool dynamics).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgesv


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a @ x = b for a square, non-singular `a`.

    Raises:
        numpy.linalg.LinAlgError: `a` is singular.
    """
    _, _, x, info = dgesv(a, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (LAPACK dgesv info = {info})")
    return np.asarray(x)
