"""The controller's model of the world, from the `controller_model` section (docs/design.md §4).

Everything the controller assumes about the plant comes from here and nowhere else: the
sensor stiffness K_s (deflection → wrench, the compliance C of (5)-(6), the tare's weight
model, the §4.1 conditions), the tool's mass and centre of mass (the tare), the tcp ˢT_a
((11)-(16), the tcp kinematics, the direction of the compensation) and the environment and
robot compliances added to C (§3). By default every value is the plant's; the section makes
each free to differ, so that a run shows what a wrong model does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.config.sensor import given_stiffness
from fcctl.model.arm import MountGeometry
from fcctl.spatial import se3


@dataclass(frozen=True)
class ControllerModel:
    """What the controller assumes: K_s, the mount with the assumed tool, C's extra terms.

    Attributes:
        sensor_stiffness: 6×6 at the sensor centre, sensor frame, SI.
        mount: flange → sensor → the assumed tcp, and the assumed tool's inertia (its mass
            and centre of mass; the inertia about the centre of mass is the plant's).
        environment_compliance, robot_compliance: per-axis, tcp frame, SI (added to C).
    """

    sensor_stiffness: np.ndarray
    mount: MountGeometry
    environment_compliance: np.ndarray
    robot_compliance: np.ndarray

    @property
    def sensor_compliance(self) -> np.ndarray:
        """C_s = K_s⁻¹, sensor frame."""
        return np.asarray(np.linalg.inv(self.sensor_stiffness))

    @property
    def tool_mass(self) -> float:
        return float(self.mount.tool_inertia.mass)

    @property
    def tool_center_of_mass(self) -> np.ndarray:
        """In sensor axes [m]."""
        return np.array(self.mount.tool_inertia.lever, dtype=float)

    @classmethod
    def from_config(
        cls, config: ExperimentConfig, plant_stiffness: np.ndarray, plant_mount: MountGeometry
    ) -> ControllerModel:
        """The model of `config.controller_model`, each value not given taken from the plant.

        Args:
            plant_stiffness: the plant's 6×6 sensor stiffness (the default of K_s).
            plant_mount: the plant's mount (the defaults of the tool's values).
        """
        section = config.controller_model
        sensor, tool = section.sensor, section.tool
        given = given_stiffness(sensor.stiffness_matrix, sensor.stiffness_diagonal)
        K = np.array(plant_stiffness, dtype=float) if given is None else given
        if not sensor.coupling:
            K = np.diag(np.diag(K))
        root = np.sqrt(np.array(sensor.stiffness_scale, dtype=float))
        K = K * np.outer(root, root)  # D K D, D = diag(√s): K_ii scaled by s_i

        true_tool = config.tool
        mass = (true_tool.mass if tool.mass is None else tool.mass) * tool.mass_scale
        com = np.array(
            true_tool.center_of_mass if tool.center_of_mass is None else tool.center_of_mass,
            dtype=float,
        ) + np.array(tool.center_of_mass_error, dtype=float)
        offset = np.array(
            true_tool.tcp_offset if tool.tcp_offset is None else tool.tcp_offset, dtype=float
        ) + np.array(tool.tcp_offset_error, dtype=float)
        T_s_a = se3(
            offset, true_tool.tcp_rotation if tool.tcp_rotation is None else tool.tcp_rotation
        )
        if any(tool.tcp_rotation_error):
            T_s_a = T_s_a * pin.SE3(pin.exp3(np.array(tool.tcp_rotation_error)), np.zeros(3))
        true_inertia = plant_mount.tool_inertia
        mount = MountGeometry(
            T_f_s=plant_mount.T_f_s,
            T_s_a=T_s_a,
            tool_inertia=pin.Inertia(mass, com, true_inertia.inertia),
            housing_mass=plant_mount.housing_mass,
        )
        return cls(
            sensor_stiffness=K,
            mount=mount,
            environment_compliance=np.array(section.environment_compliance, dtype=float),
            robot_compliance=np.array(section.robot_compliance, dtype=float),
        )
