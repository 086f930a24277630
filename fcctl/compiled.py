"""The bridge to the compiled simulation kernels (`fcctl._sim`, built from fcctl/csrc).

The kernels rebuild Pinocchio models from plain data, so that the compiled module needs no
binary compatibility with the installed `pin` wheel: `model_joints` exports a model's joints
and inertias in the form `_sim.Plant` and `_sim.Robot` take.

The module is optional (setup.py builds it where a C++17 compiler exists). Without it,
`plant.engine: compiled` runs the Python plant and robot kernel, the same physics several times
slower, and says so once per process with a `KernelsMissingWarning`.
"""

from __future__ import annotations

import functools
import warnings
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin


class KernelsMissingWarning(Warning):
    """The compiled kernels are not built: fcctl runs its Python plant instead.

    A category of its own (not a UserWarning), so that it can be filtered by name and a test
    suite that turns fcctl's UserWarnings into errors still runs without the kernels.
    """


@functools.cache
def _import() -> tuple[ModuleType | None, str]:
    try:
        from fcctl import _sim
    except ImportError as exc:
        return None, f"fcctl._sim is not built ({exc})"
    return _sim, "fcctl._sim"


def kernels() -> ModuleType:
    """The compiled module.

    Raises:
        ImportError: it was not built; the message says how to get it, or to do without.
    """
    module, reason = _import()
    if module is None:
        raise ImportError(
            f"fcctl's compiled simulation kernels are not available: {reason}; reinstall with "
            "`pip install -e .` where a C++17 compiler exists, or set plant.engine: python"
        )
    return module


def engine_status() -> tuple[str, str]:
    """The engine `plant.engine: compiled` runs, and why: ("compiled", the module's name) or
    ("python", why the compiled module is missing)."""
    module, reason = _import()
    return ("compiled" if module is not None else "python"), reason


_warned = False


def engine_in_use(requested: str) -> str:
    """The engine a run with `plant.engine = requested` uses: `python` when asked for, or
    when the compiled kernels are not built (warned once per process)."""
    global _warned
    if requested == "python":
        return "python"
    engine, reason = engine_status()
    if engine == "python" and not _warned:
        _warned = True
        warnings.warn(
            f"fcctl runs the Python plant: {reason}. It computes the same, several times "
            "slower; reinstall with a C++17 compiler to build the compiled kernels",
            KernelsMissingWarning,
            stacklevel=2,
        )
    return engine


def model_joints(model: pin.Model) -> list[dict[str, Any]]:
    """Every joint after the universe: type, axis, parent, placement, total inertia, name."""
    joints = []
    for i in range(1, model.njoints):
        joint = model.joints[i].extract()
        inertia = model.inertias[i]
        joints.append(
            {
                "kind": joint.shortname(),
                "axis": np.asarray(getattr(joint, "axis", np.zeros(3)), dtype=float),
                "parent": int(model.parents[i]),
                "placement": np.asarray(model.jointPlacements[i].homogeneous),
                "mass": float(inertia.mass),
                "lever": np.asarray(inertia.lever),
                "inertia": np.asarray(inertia.inertia),
                "name": model.names[i],
            }
        )
    return joints
