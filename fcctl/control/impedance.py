"""Impedance-based adaptation of the desired pose and force, paper §2.2, eq. (1)-(3).

Each interface cycle k the future modifications u_i = ʳx_d(k+i), i = 0..n (n = n_imp), of
one DOF minimise the equation errors

    K u_i − ʳx_e(k+i)                       (1)
    D/(2T0) · (u_{i+1} − u_{i−1})            (2)
    M/T0² · (u_{i+1} − 2 u_i + u_{i−1})      (3)

over i = 0..n, in the least-squares sense. The past value u_{−1} = ʳx_d(k−1) is fixed (what
was commanded last cycle) and the horizon ends at rest, u_{n+1} = u_n. Every equation touches
three consecutive unknowns, so the normal matrix AᵀA is pentadiagonal (bandwidth 2) and
symmetric positive definite unless the DOF has no equation that pins it (K = D = M = 0). It
depends only on K, D, M, n and T0: it is factorised once (banded Cholesky, O(n)), and a
cycle costs one banded back-substitution for all six DOFs together (DOF-major stacking keeps
the bandwidth at 2: the DOFs do not couple).

The right-hand side is linear in the explicit modification and the past value,
Aᵀb = K ʳx_e + u_{−1} c, with c precomputed.
"""

from __future__ import annotations

import numpy as np

# The problem's rows and normal equations live with the config, which checks them on load.
from fcctl.config.impedance_equations import (
    RCOND_LIMIT,
    equation_rows,
    normal_equations,
    singular_axes,
)

__all__ = [
    "RCOND_LIMIT",
    "ImpedanceAdaptation",
    "equation_rows",
    "normal_equations",
    "singular_axes",
]


class ImpedanceAdaptation:
    """The §2.2 least-squares problem of all six DOFs, factorised once.

    Args:
        stiffness, damping, inertia: K [-], D [s], M [s²] per DOF (x, y, z, α, β, γ).
        horizon: n_imp; the solution has n_imp + 1 values per DOF.
        period: T0 [s].

    Raises:
        ValueError: a DOF's problem is singular (see `singular_axes`).
    """

    def __init__(
        self,
        stiffness: np.ndarray,
        damping: np.ndarray,
        inertia: np.ndarray,
        horizon: int,
        period: float,
    ) -> None:
        problems = singular_axes(stiffness, damping, inertia, horizon, period)
        if problems:
            raise ValueError("; ".join(problems))
        # scipy.linalg here, not at the top: it costs ~0.15 s of start-up, and a controller
        # without the adaptation (the default) does not use it.
        from scipy.linalg import cho_solve_banded, cholesky_banded

        self._cho_solve_banded = cho_solve_banded
        self.size = horizon + 1
        self.stiffness = np.asarray(stiffness, dtype=float).reshape(6, 1)
        bands, pasts = zip(
            *(
                normal_equations(stiffness[j], damping[j], inertia[j], horizon, period)
                for j in range(6)
            ),
            strict=True,
        )
        # DOF-major: the band of each block, zero between blocks (its first super-diagonal
        # entries at a block start couple nothing).
        self.band = np.concatenate(bands, axis=1)
        self.factor = cholesky_banded(self.band, lower=False, check_finite=False)
        self.past = np.stack(pasts)  # (6, n + 1)

    def solve(self, explicit: np.ndarray, past: np.ndarray) -> np.ndarray:
        """ʳx_d(k..k+n) for the explicit modifications ʳx_e(k..k+n), shape (6, n + 1), and
        the past value ʳx_d(k−1), shape (6,)."""
        rhs = self.stiffness * explicit + past[:, None] * self.past
        u = self._cho_solve_banded((self.factor, False), rhs.reshape(-1), check_finite=False)
        return np.asarray(u).reshape(6, self.size)
