"""The compliance the controller assumes (paper §3), as a 6×6 matrix in the tcp frame.

§3: "The assumed compliance C results from the environmental compliance, the robot
compliance, and the sensor compliance, and is computed as the sum of them." Which sensor
compliance is meant matters for a long tool: a force at the tcp also bends the sensor
rotationally, which moves the tcp through the lever arm d. Three models:

- ``paper``: eq. (5)-(6) read literally, the sensor's own translational and rotational
  compliances Cp, Cφ, no lever arm. In point-surface contact the commanded offset is then too
  small and so is the force, by the factor c_z / (c_z + c_β d_x²) for the paper's set-up.
- ``tcp_diagonal``: eq. (5)-(6) with per-axis compliances at the tcp, the diagonal of the tcp
  compliance C_a = ᵃX_s C_s ᵃX_sᵀ (what pushing the tool along each tcp axis in turn
  calibrates). The force along each axis is right; the cross-couplings of the lever arm are
  not predicted: a push along z tilts the sensor (β) and moves the tcp along x, both of which
  the controller takes for sensed pose changes. With all six DOF controlled this is the
  evasive rotation and, with small friction, the sliding in x of §4 — the paper's findings
  in Fig. 9-12 (in form fit the hole stops the sliding and the lateral force holds back the
  tilt).
- ``tcp_decoupled``: the translational and rotational blocks of C_a: the translational cross-
  coupling is predicted (no sliding), the force→rotation coupling is not (tilt drift only).
- ``tcp_coupled``: the full C_a including the force→rotation coupling. Exact for full and for
  point-surface contact under the linear model.

Environment and robot compliances are added per axis. Note that the object pose of (10) is
measured at the real, already yielded contact, so an environment term in C biases the force by
the factor (1 + C_env / C_sensor); it is there to study exactly that.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from fcctl.spatial import tcp_compliance

ComplianceModel = Literal["paper", "tcp_diagonal", "tcp_decoupled", "tcp_coupled"]


def assumed_compliance(
    model: ComplianceModel,
    sensor_stiffness: np.ndarray,
    T_s_a: pin.SE3,
    environment: np.ndarray | None = None,
    robot: np.ndarray | None = None,
) -> np.ndarray:
    """6×6 compliance mapping a tcp wrench (f, m) to the tcp displacement (p, φ), tcp frame.

    Args:
        model: which sensor compliance (see module docstring).
        sensor_stiffness: 6×6 stiffness at the sensor centre, sensor frame, SI.
        T_s_a: ˢT_a, nominal tcp in the sensor frame.
        environment, robot: per-axis compliances in the tcp frame (6,), SI.
    """
    C_s = np.linalg.inv(sensor_stiffness)
    C_a = tcp_compliance(C_s, T_s_a)
    if model == "tcp_coupled":
        C = C_a
    elif model == "tcp_diagonal":
        C = np.diag(np.diag(C_a))
    elif model == "tcp_decoupled":
        C = np.zeros((6, 6))
        C[:3, :3] = C_a[:3, :3]
        C[3:, 3:] = C_a[3:, 3:]
    elif model == "paper":
        R = T_s_a.rotation  # sensor blocks expressed in tcp axes, no lever arm
        C = np.zeros((6, 6))
        C[:3, :3] = R.T @ C_s[:3, :3] @ R
        C[3:, 3:] = R.T @ C_s[3:, 3:] @ R
    else:
        raise ValueError(f"unknown compliance model {model!r}")
    for extra in (environment, robot):
        if extra is not None:
            C = C + np.diag(np.asarray(extra, dtype=float))
    return np.asarray(0.5 * (C + C.T))
