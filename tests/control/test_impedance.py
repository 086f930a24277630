"""§2.2: the banded least-squares of eq. (1)-(3), its static bias, its singular cases."""

from __future__ import annotations

import itertools
from decimal import Decimal, localcontext
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import LinAlgError, cholesky_banded

from fcctl.config import impedance_equations, load_experiment
from fcctl.config.impedance_equations import AXES6, cholesky_pivots, normal_equations
from fcctl.control.impedance import ImpedanceAdaptation, singular_axes
from fcctl.experiment.run_dir import measure_stage
from fcctl.experiment.runner import run_stage

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
T0 = 0.01


def dense_solution(
    K: float, D: float, M: float, n: int, explicit: np.ndarray, past: float
) -> np.ndarray:
    """Reference: eq. (1)-(3) for i = 0..n written out as one dense least-squares problem
    over u_0..u_n (u_{-1} = past, u_{n+1} = u_n), solved by numpy's SVD-based lstsq."""
    rows, rhs = [], []

    def unit(i: int) -> np.ndarray:
        e = np.zeros(n + 1)
        e[min(i, n)] = 1.0
        return e

    for i in range(n + 1):
        rows.append(K * unit(i))  # (1): K u_i = x_e(k+i)
        rhs.append(explicit[i])
        before = unit(i - 1) if i > 0 else np.zeros(n + 1)
        known = past if i == 0 else 0.0
        # (2): D/(2T0) (u_{i+1} − u_{i−1}) = 0, the known u_{−1} moved to the right
        rows.append(D / (2 * T0) * (unit(i + 1) - before))
        rhs.append(D / (2 * T0) * known)
        # (3): M/T0² (u_{i+1} − 2u_i + u_{i−1}) = 0
        rows.append(M / T0**2 * (unit(i + 1) - 2 * unit(i) + before))
        rhs.append(-M / T0**2 * known)
    return np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]


parameters = st.tuples(
    st.floats(0.1, 3.0), st.floats(0.0, 0.5), st.floats(0.0, 0.05)
)  # K [-], D [s], M [s²]


@settings(max_examples=40, deadline=None)
@given(
    dofs=st.lists(parameters, min_size=6, max_size=6),
    n=st.integers(1, 12),
    seed=st.integers(0, 2**16),
)
def test_banded_solution_equals_the_dense_least_squares_solution(dofs, n, seed) -> None:
    rng = np.random.default_rng(seed)
    K, D, M = (np.array(v) for v in zip(*dofs, strict=True))
    explicit = rng.normal(scale=1e-3, size=(6, n + 1))
    past = rng.normal(scale=1e-3, size=6)
    solution = ImpedanceAdaptation(K, D, M, n, T0).solve(explicit, past)
    for j in range(6):
        expected = dense_solution(K[j], D[j], M[j], n, explicit[j], past[j])
        np.testing.assert_allclose(solution[j], expected, rtol=1e-8, atol=1e-13)


def test_the_normal_matrix_is_pentadiagonal_and_stacked_by_dof() -> None:
    """One banded factor for all six DOFs: 3 rows (diagonal and two above), 6 (n + 1)
    columns, and nothing coupling the last unknown of one DOF to the next DOF's first."""
    n = 20
    adaptation = ImpedanceAdaptation(np.ones(6), np.full(6, 0.1), np.full(6, 0.01), n, T0)
    assert adaptation.band.shape == (3, 6 * (n + 1))
    starts = np.arange(6) * (n + 1)
    assert np.all(adaptation.band[0, starts] == 0.0) and np.all(
        adaptation.band[0, starts + 1] == 0.0
    )
    assert np.all(adaptation.band[1, starts] == 0.0)


def test_static_case_with_K_one_reproduces_the_explicit_modification_exactly() -> None:
    """K = I, static (x_e constant and already commanded): every equation error is zero, so
    the solution is x_e itself whatever D and M are: no bias of the desired force."""
    n = 30
    adaptation = ImpedanceAdaptation(np.ones(6), np.full(6, 0.2), np.full(6, 0.02), n, T0)
    x_e = np.array([1e-4, -2e-4, 4.3e-4, 1e-3, -5e-4, 2e-4])
    solution = adaptation.solve(np.repeat(x_e[:, None], n + 1, axis=1), x_e)
    np.testing.assert_allclose(solution, np.repeat(x_e[:, None], n + 1, axis=1), atol=1e-15)
    # ... and from rest it converges there, cycle by cycle (the receding horizon; its slowest
    # mode here takes about 0.3 s, so 15 s leave exp(-50) of the start).
    past = np.zeros(6)
    for _ in range(1500):
        past = adaptation.solve(np.repeat(x_e[:, None], n + 1, axis=1), past)[:, 0]
    np.testing.assert_allclose(past, x_e, rtol=1e-9)


def test_K_other_than_one_scales_the_static_modification() -> None:
    """Static, D and M idle: the minimiser of (K u − x_e)² is u = x_e / K."""
    n = 10
    K = np.array([1.0, 2.0, 0.5, 1.5, 3.0, 1.0])
    adaptation = ImpedanceAdaptation(K, np.full(6, 0.1), np.zeros(6), n, T0)
    x_e = np.full(6, 1e-3)
    past = x_e / K
    solution = adaptation.solve(np.repeat(x_e[:, None], n + 1, axis=1), past)
    np.testing.assert_allclose(solution[:, 0], x_e / K, rtol=1e-12)


@pytest.mark.parametrize(
    ("K", "D", "M", "message"),
    [
        ([0.0, 1, 1, 1, 1, 1], [0.0] * 6, [0.0] * 6, "x: K = D = M = 0 leaves ʳx_d free"),
        ([1, 1, 0.0, 1, 1, 1], [0.0] * 6, [0.0] * 6, "z: K = D = M = 0"),
    ],
)
def test_singular_parameter_sets_are_named_per_axis(K, D, M, message) -> None:
    problems = singular_axes(np.array(K), np.array(D), np.array(M), 10, T0)
    assert len(problems) == 1 and problems[0].startswith(message)
    with pytest.raises(ValueError, match="leaves"):
        ImpedanceAdaptation(np.array(K), np.array(D), np.array(M), 10, T0)


def test_K_zero_with_damping_or_inertia_is_regular() -> None:
    """K = 0 keeps the past modification (nothing pulls it toward x_e), but D or M still
    pin every future value through u_{−1}: not singular."""
    assert singular_axes(np.zeros(6), np.full(6, 0.1), np.zeros(6), 10, T0) == []
    assert singular_axes(np.zeros(6), np.zeros(6), np.full(6, 0.01), 10, T0) == []


def scipy_singular_axes(
    stiffness: np.ndarray, damping: np.ndarray, inertia: np.ndarray, horizon: int, period: float
) -> list[str]:
    """Reference: `singular_axes` as it was written with scipy's banded Cholesky (LAPACK
    dpbtrf), before the config path stopped importing scipy."""
    problems = []
    for j, axis in enumerate(AXES6):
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
        if not ratio > impedance_equations.RCOND_LIMIT:
            problems.append(
                f"{axis}: numerically singular (Cholesky pivot ratio {ratio:.2g}, K = {K:g}, "
                f"D = {D:g} s, M = {M:g} s²)"
            )
    return problems


#: K [-], D [s], M [s²], n_imp, T0 [s]: the shipped configs' horizons (8, 50), the limits of
#: the field (1, 2000), and parameter mixes from well conditioned to a pivot ratio of 1e-10.
PIVOT_GRID = list(
    itertools.product(
        (0.0, 1e-6, 1.0, 3.0, 1e3),
        (0.0, 1e-5, 0.1, 50.0),
        (0.0, 1e-7, 0.01, 100.0),
        (1, 2, 8, 50, 400, 2000),
        (1e-3, 0.01),
    )
)


def exact_pivots(band: np.ndarray) -> np.ndarray:
    """Reference: the pivots of the same factorisation in 60-digit decimal arithmetic."""
    with localcontext() as context:
        context.prec = 60
        second, first, diagonal = ([Decimal(float(x)) for x in row] for row in band)
        size = len(diagonal)
        for j in range(size):
            u = diagonal[j].sqrt()
            r1 = first[j + 1] / u if j + 1 < size else Decimal(0)
            r2 = second[j + 2] / u if j + 2 < size else Decimal(0)
            if j + 1 < size:
                diagonal[j + 1] -= r1 * r1
            if j + 2 < size:
                first[j + 2] -= r1 * r2
                diagonal[j + 2] -= r2 * r2
        return np.array([float(d) for d in diagonal])


def pivot_tolerance(pivots: np.ndarray) -> float:
    """Relative round-off of the pivots of a factorisation in doubles: with a pivot ratio r
    the smallest pivot is the difference of terms ~1/r larger, so it carries ~eps/r."""
    return 64 * np.finfo(float).eps * float(pivots.max() / pivots.min())


def test_cholesky_pivots_are_those_of_scipys_banded_cholesky() -> None:
    """The Python factorisation against scipy.linalg.cholesky_banded (dpbtrf) on the grid.

    Equal to round-off: the order of operations is dpbtf2's, but OpenBLAS fuses the
    multiply-add of the trailing update (one rounding instead of two), so an ill-conditioned
    DOF's smallest pivots differ by its round-off (see the next test: both are that close to
    the exact ones). The pivot ratio the check prints is equal to its printed digits.
    """
    for K, D, M, n, period in PIVOT_GRID:
        if K == D == M == 0.0:
            continue
        band, _ = normal_equations(K, D, M, n, period)
        expected = cholesky_banded(band, lower=False, check_finite=False)[2] ** 2
        pivots = cholesky_pivots(band)
        assert pivots is not None
        np.testing.assert_allclose(pivots, expected, rtol=pivot_tolerance(expected), atol=0)
        ratio, expected_ratio = pivots.min() / pivots.max(), expected.min() / expected.max()
        assert f"{ratio:.2g}" == f"{expected_ratio:.2g}"


@pytest.mark.parametrize(
    "K_D_M_n",
    [(1.0, 0.1, 0.01, 50), (0.0, 0.0, 1.0, 500), (0.0, 0.1, 100.0, 2000), (0.0, 0.0, 1e-3, 2000)],
)
def test_both_factorisations_are_within_round_off_of_the_exact_pivots(K_D_M_n) -> None:
    """Well conditioned (pivot ratio 3e-4) to the worst of the field's range (7e-11)."""
    band, _ = normal_equations(*K_D_M_n, T0)
    exact = exact_pivots(band)
    scipys = cholesky_banded(band, lower=False, check_finite=False)[2] ** 2
    for pivots in (cholesky_pivots(band), scipys):
        assert pivots is not None
        np.testing.assert_allclose(pivots, exact, rtol=pivot_tolerance(exact), atol=0)


@pytest.mark.parametrize(
    "band",
    [
        [[0.0, 0.0], [0.0, 2.0], [1.0, 1.0]],  # [[1, 2], [2, 1]]: indefinite
        [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, -1.0, 1.0]],  # a negative diagonal entry
        [[0.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 1.0]],  # fails at the last column
        [[0.0, 0.0], [0.0, 0.0], [0.0, 1.0]],  # singular: a zero pivot
    ],
)
def test_cholesky_pivots_reject_what_scipy_rejects(band) -> None:
    with pytest.raises(LinAlgError):
        cholesky_banded(np.array(band), lower=False, check_finite=False)
    assert cholesky_pivots(np.array(band)) is None


def test_singular_axes_says_what_the_scipy_version_said(monkeypatch) -> None:
    """The messages on the grid (its K, D, M six DOFs at a time, per horizon and period); with
    the pivot-ratio limit raised, the grid's ill-conditioned DOFs are reported too, ratio
    digits included."""
    groups: dict[tuple[int, float], list[tuple[float, float, float]]] = {}
    for K, D, M, n, period in PIVOT_GRID:
        if n <= 400:  # the longest horizons cost seconds here, and add no other case
            groups.setdefault((n, period), []).append((K, D, M))
    for limit in (impedance_equations.RCOND_LIMIT, 1e-4):
        monkeypatch.setattr(impedance_equations, "RCOND_LIMIT", limit)
        reported = 0
        for (n, period), dofs in groups.items():
            for start in range(0, len(dofs), 6):
                chunk = (dofs[start:] + dofs)[:6]  # the last one filled up from the start
                K, D, M = (np.array(v) for v in zip(*chunk, strict=True))
                problems = singular_axes(K, D, M, n, period)
                assert problems == scipy_singular_axes(K, D, M, n, period)
                reported += sum("numerically singular" in p for p in problems)
        assert reported > 0 if limit == 1e-4 else reported == 0


SHORT_CONTOUR = [
    "task.duration=3.2",
    "task.moves=[{start: 2.2, duration: 1.0, displacement: [0, 0.02, 0, 0, 0, 0]}]",
]


def test_K_one_without_D_and_M_is_explicit_force_control_exactly() -> None:
    """Through eq. (1)-(3) with K = 1, D = M = 0 the commanded poses are those of explicit
    force control, to the bit (the problem's solution is ʳx_e, its future included)."""
    path = CONFIGS / "section2" / "contour_step.yaml"
    explicit = run_stage(load_experiment(path, SHORT_CONTOUR).config).record
    adapted = run_stage(
        load_experiment(path, [*SHORT_CONTOUR, "controller.impedance.enabled=true"]).config
    ).record
    assert adapted.has("impedance") and not explicit.has("impedance")
    np.testing.assert_allclose(adapted.desired_pose, explicit.desired_pose, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(adapted.contact_wrench_tcp, explicit.contact_wrench_tcp)


@pytest.mark.parametrize(("stiffness", "biased"), [(1.0, False), (2.0, True)])
def test_the_desired_force_is_unbiased_with_K_one_in_the_static_case(stiffness, biased) -> None:
    """Static pressing (no move, no noise), D and M active: with K = 1 the adapted desired
    force ends at the nominal one; with K = 2 it does not (the test can fail)."""
    config = load_experiment(
        CONFIGS / "section2" / "contour_step.yaml",
        [
            "task.duration=5.0",
            "task.moves=[]",
            "sensor.noise_std=[0, 0, 0, 0, 0, 0]",
            "sensor.quantization=[0, 0, 0, 0, 0, 0]",
            "controller.impedance.enabled=true",
            f"controller.impedance.stiffness=[1, 1, {stiffness}, 1, 1, 1]",
            "controller.impedance.damping=[0, 0, 0.1, 0, 0, 0]",
            "controller.impedance.inertia=[0, 0, 0.01, 0, 0, 0]",
        ],
    ).config
    outcome, metrics = measure_stage(config)
    record = outcome.record
    last = slice(-20, None)
    adapted, nominal = record.desired_wrench_tcp[last, 2], record.nominal_wrench_tcp[last, 2]
    if biased:
        assert abs(metrics["impedance_force_bias"]) > 0.05
        assert np.all(np.abs(adapted - nominal) > 5.0)
    else:
        assert abs(metrics["impedance_force_bias"]) < 1e-4  # the last 2 s: settled
        np.testing.assert_allclose(adapted, nominal, rtol=1e-6)
