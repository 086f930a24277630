"""§2.2: the banded least-squares of eq. (1)-(3), its static bias, its singular cases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fcctl.config import load_experiment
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
