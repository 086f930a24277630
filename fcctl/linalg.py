"""Small dense solves in the hot loops.

`numpy.linalg.solve` spends ~4 µs per 6×6 call on argument checks; LAPACK's dgesv through
scipy (already a dependency) takes under 1 µs. The loops solve a few thousand such systems per
run (inverse kinematics, joint-space tangents, the ideal robot's tool dynamics).

dgesv is taken from scipy's LAPACK extension module (`scipy.linalg._flapack`, what
`scipy.linalg.lapack.dgesv` is) on the first solve, loaded from its file without running
the `scipy.linalg` package: that package's __init__ costs ~0.15 s of start-up (it builds
scipy's array-API view of numpy, which imports numpy.f2py, numpy.testing and pydoc), the
extension module ~0.02 s. The function is the same binary either way, so the results are
bit-identical; should scipy move the module, `_load_dgesv` falls back to the public import.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

_FLAPACK = "scipy.linalg._flapack"
_dgesv: Callable[..., Any] | None = None


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a @ x = b for a square, non-singular `a`.

    Raises:
        numpy.linalg.LinAlgError: `a` is singular.
    """
    _, _, x, info = (_dgesv or _load_dgesv())(a, b)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (LAPACK dgesv info = {info})")
    return np.asarray(x)


def _load_dgesv() -> Callable[..., Any]:
    """scipy's dgesv, from its extension module alone if it can be found (see the module)."""
    global _dgesv
    try:
        _dgesv = _flapack().dgesv
    except (ImportError, OSError, AttributeError):
        from scipy.linalg.lapack import dgesv

        _dgesv = dgesv
    return _dgesv


def _flapack() -> Any:
    """`scipy.linalg._flapack`, without importing `scipy.linalg` unless it is imported already.

    Raises:
        ImportError: no such extension module file in the scipy package.
    """
    if _FLAPACK in sys.modules:
        return sys.modules[_FLAPACK]
    import importlib.machinery
    import importlib.util

    import scipy  # the package alone is small: its version checks, _distributor_init

    for directory in scipy.__path__:
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = Path(directory, "linalg", f"_flapack{suffix}")
            if path.is_file():
                # The import system's steps for a file found, the parent package left out;
                # `import scipy.linalg` later finds the module in sys.modules.
                spec = importlib.util.spec_from_file_location(_FLAPACK, path)
                if spec is None or spec.loader is None:
                    break
                module = importlib.util.module_from_spec(spec)
                sys.modules[_FLAPACK] = module
                try:
                    spec.loader.exec_module(module)
                except BaseException:
                    del sys.modules[_FLAPACK]
                    raise
                return module
    raise ImportError(f"no {_FLAPACK} extension module in {list(scipy.__path__)}")
