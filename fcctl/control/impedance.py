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

from collections.abc import Iterator

import numpy as np
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded

#: A DOF whose normal matrix has a Cholesky pivot ratio (smallest²/largest²) below this is
#: treated as singular: the solution would be dominated by round-off.
RCOND_LIMIT = 1e-12

AXES = ("x", "y", "z", "alpha", "beta", "gamma")


def equation_rows(
    stiffness: float, damping: float, inertia: float, horizon: int, period: float
) -> Iterator[tuple[dict[int, float], float, bool]]:
    """The rows of eq. (1)-(3) for one DOF: ({column: coefficient}, past coefficient, is_K).

    Columns are u_0..u_n; u_{−1} (the past value) has its own coefficient; u_{n+1} is u_n.
    A K row's right-hand side is ʳx_e(k+i); every other row's is 0.
    """
    n = horizon
    d = damping / (2.0 * period)
    m = inertia / period**2

    def column(j: int) -> int:
        return min(j, n)  # u_{n+1} = u_n: at rest at the end of the horizon

    for i in range(n + 1):
        yield {i: stiffness}, 0.0, True  # (1)
        first = ((i + 1, 1.0), (i - 1, -1.0))  # (2): central difference
        second = ((i + 1, 1.0), (i, -2.0), (i - 1, 1.0))  # (3): second difference
        for scale, terms in ((d, first), (m, second)):
            if scale == 0.0:
                continue
            row: dict[int, float] = {}
            past = 0.0
            for j, a in terms:
                if j < 0:
                    past += scale * a
                else:
                    row[column(j)] = row.get(column(j), 0.0) + scale * a
            yield row, past, False  # (2) or (3)


def normal_equations(
    stiffness: float, damping: float, inertia: float, horizon: int, period: float
) -> tuple[np.ndarray, np.ndarray]:
    """AᵀA of one DOF in upper banded storage (3, n + 1), and c with Aᵀb = K ʳx_e + u_{−1} c."""
    size = horizon + 1
    band = np.zeros((3, size))  # band[2 + i − j, j] = N[i, j] for i ≤ j ≤ i + 2
    past = np.zeros(size)
    for row, past_coefficient, _ in equation_rows(stiffness, damping, inertia, horizon, period):
        items = sorted(row.items())
        for a, (i, ai) in enumerate(items):
            for j, aj in items[a:]:
                band[2 + i - j, j] += ai * aj
            past[i] -= ai * past_coefficient  # moved to the right-hand side
    return band, past


def singular_axes(
    stiffness: np.ndarray,
    damping: np.ndarray,
    inertia: np.ndarray,
    horizon: int,
    period: float,
) -> list[str]:
    """Why the problem of each DOF is singular, as messages; empty when all are regular."""
    problems = []
    for j, axis in enumerate(AXES):
        K, D, M = float(stiffness[j]), float(damping[j]), float(inertia[j])
        if K == 0.0 and D == 0.0 and M == 0.0:
            problems.append(f"{axis}: K = D = M = 0 leaves ʳx_d free (no equation pins it)")
            continue
        band, _ = normal_equations(K, D, M, horizon, period)
        try:
            factor = cholesky_banded(band, lower=False, check_finite=False)
        except LinAlgError:
            problems.append(f"{axis}: the normal matrix is not positive definite")
            continue
        pivots = factor[2] ** 2
        ratio = float(pivots.min() / pivots.max())
        if not ratio > RCOND_LIMIT:
            problems.append(
                f"{axis}: numerically singular (Cholesky pivot ratio {ratio:.2g}, K = {K:g}, "
                f"D = {D:g} s, M = {M:g} s²)"
            )
    return problems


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
        u = cho_solve_banded((self.factor, False), rhs.reshape(-1), check_finite=False)
        return np.asarray(u).reshape(6, self.size)
