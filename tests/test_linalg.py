"""fcctl.linalg.solve: LAPACK's dgesv as scipy binds it, loaded without scipy.linalg."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg.lapack import dgesv

from fcctl import linalg


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7])
def test_solve_is_scipys_dgesv_to_the_bit(n) -> None:
    """The same binary function: equal results, not merely close (numpy.linalg.solve, with
    numpy's own OpenBLAS, differs in the last bits for about one system in ten)."""
    rng = np.random.default_rng(n)
    for k in range(200):
        a = rng.standard_normal((n, n))
        b = rng.standard_normal(n) if k % 2 else rng.standard_normal((n, 3))
        assert np.array_equal(linalg.solve(a, b), dgesv(a, b)[2])


def test_a_singular_matrix_raises() -> None:
    with pytest.raises(np.linalg.LinAlgError, match="dgesv info = 2"):
        linalg.solve(np.array([[1.0, 2.0], [2.0, 4.0]]), np.ones(2))


def test_the_first_solve_loads_dgesv_without_the_scipy_linalg_package() -> None:
    """In a fresh interpreter: the solve does not import scipy.linalg (its __init__ is what
    costs start-up), and importing scipy.linalg afterwards works and binds the very same
    function (not the fallback: scipy's module is where `linalg` looks for it)."""
    code = (
        "import sys, numpy as np\n"
        "from fcctl import linalg\n"
        "x = linalg.solve(np.array([[2.0, 1.0], [1.0, 3.0]]), np.array([1.0, 2.0]))\n"
        "print('scipy.linalg' in sys.modules)\n"
        "from scipy.linalg.lapack import dgesv\n"
        "print(dgesv is linalg._dgesv, np.allclose(x, [0.2, 0.6]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["False", "True", "True"]
