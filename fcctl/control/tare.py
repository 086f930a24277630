"""The tare: the sensor's reading in free space, subtracted from every later reading.

The heavy tool deflects the compliant sensor under its own weight (docs/design.md §3), so the
controller averages the reading while the robot stands still before the approach and takes
the rest as the contact's. With the mass model on, it also follows the change of the weight's
load when the sensor turns after the tare (§5 warns that orientation changes change it).
"""

from __future__ import annotations

import numpy as np

from fcctl.spatial import skew


class Tare:
    """Mean free-space reading and, with the mass model, the weight's deflection at its
    orientation.

    Args:
        sensor_compliance: C_s, 6×6, sensor frame [m/N, rad/(N m)].
        tool_mass: m [kg]; tool_com: its centre of mass c in sensor axes [m].
        gravity: g in world axes [m/s²].
        gravity_model: subtract the change of the weight's deflection since the tare.
    """

    def __init__(
        self,
        sensor_compliance: np.ndarray,
        tool_mass: float,
        tool_com: np.ndarray,
        gravity: np.ndarray,
        gravity_model: bool,
    ) -> None:
        self.gravity_model = gravity_model
        self.gravity = np.array(gravity, dtype=float)
        # C_s · [I; [c]×] · m: gravity vector in sensor axes → deflection (linear in g).
        self._gravity_map = sensor_compliance @ np.vstack((np.eye(3), skew(tool_com))) * tool_mass
        self._sum = np.zeros(6)
        self._count = 0
        self.offset = np.zeros(6)  # the tare [m, rad]
        self._offset_gravity = np.zeros(6)  # the weight's deflection at the tare's orientation

    def gravity_deflection(self, R_w_s: np.ndarray) -> np.ndarray:
        """Deflection the tool weight causes at sensor orientation R_w_s: C_s · w_g [m, rad].

        w_g = (f, c × f) with f = m ˢR_w g: the weight at the centre of mass c, sensor frame.
        """
        return np.asarray(self._gravity_map @ (R_w_s.T @ self.gravity))

    def add(self, reading: np.ndarray, R_w_s: np.ndarray) -> None:
        """Take one free-space reading, taken at sensor orientation R_w_s, into the mean."""
        self._sum += reading
        self._count += 1
        self.offset = self._sum / self._count
        self._offset_gravity = self.gravity_deflection(R_w_s)

    def deflection(self, reading: np.ndarray, R_w_s: np.ndarray) -> np.ndarray:
        """Reading minus tare (and, with the mass model, minus the change of the weight load)."""
        deflection = reading - self.offset
        if self.gravity_model:
            deflection = deflection - (self.gravity_deflection(R_w_s) - self._offset_gravity)
        return np.asarray(deflection)
