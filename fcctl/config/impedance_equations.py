"""The least-squares problem of impedance-based adaptation, paper §2.2, eq. (1)-(3): its rows,
its normal equations, and whether it is regular.

Each interface cycle k the future modifications u_i = ʳx_d(k+i), i = 0..n (n = n_imp), of
one DOF minimise the equation errors

    K u_i − ʳx_e(k+i)                       (1)
    D/(2T0) · (u_{i+1} − u_{i−1})            (2)
    M/T0² · (u_{i+1} − 2 u_i + u_{i−1})      (3)

over i = 0..n, with u_{−1} = ʳx_d(k−1) fixed and u_{n+1} = u_n. The normal matrix AᵀA is
pentadiagonal and depends only on K, D, M, n and T0.

It is here, and not in fcctl.control.impedance (which solves it every cycle), because the
config rejects K, D, M that make it singular when it is loaded (`fcctl.config.checks`), and
the config depends on nothing above it. Its regularity check factorises in Python (see
`cholesky_pivots`), so that loading a config does not import scipy.linalg (~0.14 s of start-up).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from fcctl.config.common import AXES6

#: A DOF whose normal matrix has a Cholesky pivot ratio (smallest²/largest²) below this is
#: treated as singular: the solution would be dominated by round-off.
RCOND_LIMIT = 1e-12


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


def cholesky_pivots(band: np.ndarray) -> np.ndarray | None:
    """The squared diagonal of U in N = UᵀU, N pentadiagonal in upper banded storage (3, n),
    as `normal_equations` returns it; None when N is not positive definite.

    The column-by-column factorisation of LAPACK's dpbtf2 (what
    `scipy.linalg.cholesky_banded` runs for a bandwidth of 2), written out: O(n) like it,
    under 1 ms for the largest horizon (n = 2001), and equal to scipy's to round-off (scipy's
    OpenBLAS fuses the update's multiply-add; tests/control/test_impedance.py).
    """
    second, first, diagonal = (row.tolist() for row in band)  # N[j−2,j], N[j−1,j], N[j,j]
    size = len(diagonal)
    pivots = []
    for j in range(size):
        a = diagonal[j]
        if a <= 0.0:  # as dpbtf2: not positive definite (a NaN goes on, as there)
            return None
        u = math.sqrt(a)
        pivots.append(u * u)
        scale = 1.0 / u
        # Row j of U right of the diagonal, then the rank-1 update of the trailing block.
        r1 = first[j + 1] * scale if j + 1 < size else 0.0
        r2 = second[j + 2] * scale if j + 2 < size else 0.0
        if j + 1 < size:
            diagonal[j + 1] -= r1 * r1
        if j + 2 < size:
            first[j + 2] -= r1 * r2
            diagonal[j + 2] -= r2 * r2
    return np.array(pivots)


def singular_axes(
    stiffness: np.ndarray,
    damping: np.ndarray,
    inertia: np.ndarray,
    horizon: int,
    period: float,
) -> list[str]:
    """Why the problem of each DOF is singular, as messages; empty when all are regular."""
    problems = []
    for j, axis in enumerate(AXES6):
        K, D, M = float(stiffness[j]), float(damping[j]), float(inertia[j])
        if K == 0.0 and D == 0.0 and M == 0.0:
            problems.append(f"{axis}: K = D = M = 0 leaves ʳx_d free (no equation pins it)")
            continue
        band, _ = normal_equations(K, D, M, horizon, period)
        pivots = cholesky_pivots(band)
        if pivots is None:
            problems.append(f"{axis}: the normal matrix is not positive definite")
            continue
        ratio = float(pivots.min() / pivots.max())
        if not ratio > RCOND_LIMIT:
            problems.append(
                f"{axis}: numerically singular (Cholesky pivot ratio {ratio:.2g}, K = {K:g}, "
                f"D = {D:g} s, M = {M:g} s²)"
            )
    return problems
