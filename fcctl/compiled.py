"""The bridge to the compiled simulation kernels (`fcctl._sim`, built from fcctl/_sim.cpp).

The kernels rebuild Pinocchio models from plain data, so that the compiled module needs no
binary compatibility with the installed `pin` wheel: `model_joints` exports a model's joints
and inertias in the form `_sim.Plant` and `_sim.Robot` take.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin


def kernels() -> ModuleType:
    """The compiled module.

    Raises:
        ImportError: it was not built; the message says how to get it, or to do without.
    """
    try:
        from fcctl import _sim
    except ImportError as exc:
        raise ImportError(
            "fcctl's compiled simulation kernels (fcctl._sim) are not built: reinstall with "
            "`pip install -e .` (needs a C++17 compiler), or set plant.engine: python "
            f"({exc})"
        ) from None
    return _sim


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
