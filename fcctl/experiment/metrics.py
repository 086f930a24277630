"""Numbers of a stage for `summary.json`, computed from its record alone.

Deviations of the desired and real tcp from the reference are expressed in the reference frame
(the tcp frame of the programmed pose): "x" is the paper's vertical component of Fig. 9/11,
"beta" the tilt β about y of Fig. 10/12.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from fcctl.config.models import ExperimentConfig
from fcctl.experiment.record import PHASE_CONTACT, StageRecord

#: The hold window starts this long after the desired force has been reached [s].
SETTLE_TIME = 1.0
#: The steady-state window at the end of the run [s] (the paper's figures: last 2 s).
FINAL_WINDOW = 2.0


def pose_deviation(reference: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Rows (x, y, z [m], α, β, γ [rad]) of each pose relative to its reference pose."""
    out = np.zeros((len(poses), 6))
    for k, (ref, pose) in enumerate(zip(reference, poses, strict=True)):
        T_r = pin.XYZQUATToSE3(ref)
        T = pin.XYZQUATToSE3(pose)
        out[k, :3] = T_r.rotation.T @ (T.translation - T_r.translation)
        out[k, 3:] = pin.log3(T_r.rotation.T @ T.rotation)
    return out


def normal_force(record: StageRecord, normal_world: np.ndarray) -> np.ndarray:
    """Force the robot exerts along the object normal at plant rate [N] (ground truth)."""
    f = np.zeros(len(record.plant_time))
    for k, (pose, wrench) in enumerate(
        zip(record.tcp_pose, record.contact_wrench_tcp, strict=True)
    ):
        R = pin.Quaternion(pose[6], pose[3], pose[4], pose[5]).toRotationMatrix()
        f[k] = -float(normal_world @ (R @ wrench[:3]))
    return f


def _drift(t: np.ndarray, values: np.ndarray, start: float) -> tuple[float, float]:
    """Change from `start` to the end, and the slope of a line fit over that window."""
    window = t >= start
    if np.count_nonzero(window) < 2:
        return float("nan"), float("nan")
    tw, vw = t[window], values[window]
    slope = float(np.polyfit(tw - tw[0], vw, 1)[0])
    return float(vw[-1] - vw[0]), slope


def _finite(value: float) -> float | None:
    return None if not np.isfinite(value) else float(value)


def stage_metrics(
    record: StageRecord, config: ExperimentConfig, normal_world: np.ndarray
) -> dict[str, Any]:
    """Metrics of one stage (JSON-ready: floats, ints, strings, None)."""
    ctrl = config.controller
    desired = np.array(ctrl.desired_wrench[:3])
    desired_normal = float(np.linalg.norm(desired))
    t_c = record.controller_time
    t_p = record.plant_time
    in_contact = np.flatnonzero(record.phase == PHASE_CONTACT)
    contact_time = float(t_c[in_contact[0]]) if len(in_contact) else None
    result: dict[str, Any] = {
        "status": record.status,
        "message": record.message,
        "simulated_time_s": float(t_p[-1] + config.plant.step) if len(t_p) else 0.0,
        "contact_time_s": contact_time,
        "saturated_readings": int(np.count_nonzero(record.saturated.any(axis=1))),
        "saturated_readings_per_axis": dict(
            zip(
                ("x", "y", "z", "alpha", "beta", "gamma"),
                record.saturated.sum(axis=0).tolist(),
                strict=True,
            )
        ),
    }
    sat = np.flatnonzero(record.saturated.any(axis=1))
    result["first_saturation_s"] = float(t_c[sat[0]]) if len(sat) else None
    if len(t_c) == 0:
        return result
    desired_dev = pose_deviation(record.reference_pose, record.desired_pose)
    result["desired_x_mm_end"] = 1e3 * float(desired_dev[-1, 0])
    result["desired_beta_mrad_end"] = 1e3 * float(desired_dev[-1, 4])
    if len(t_p):
        # Real tcp (ground truth) against the reference, at the end and in free space during
        # the tare: the tool sags on its springs under its own weight, and the programmed pose
        # is that of the hanging tool, so the error of the real orientation is the change.
        ratio = round(config.interface.period / config.plant.step)
        tare = min(max(0, round(0.5 * ctrl.tare.duration / config.interface.period)), len(t_c) - 1)
        real = pose_deviation(
            record.reference_pose[[tare, -1]],
            record.tcp_pose[[min(tare * ratio, len(t_p) - 1), -1]],
        )
        result["real_x_mm_end"] = 1e3 * float(real[1, 0])
        result["real_beta_mrad_end"] = 1e3 * float(real[1, 4])
        result["real_beta_free_space_mrad"] = 1e3 * float(real[0, 4])
        result["real_beta_error_mrad_end"] = 1e3 * float(real[1, 4] - real[0, 4])
    result["measured_rotation_beta_mrad_end"] = 1e3 * float(record.measured_rotation_tcp[-1, 1])
    if contact_time is None:
        return result
    hold_start = contact_time + ctrl.force_ramp_time + SETTLE_TIME
    x_drift, x_rate = _drift(t_c, desired_dev[:, 0], hold_start)
    b_drift, b_rate = _drift(t_c, desired_dev[:, 4], hold_start)
    result.update(
        {
            "hold_start_s": hold_start,
            "desired_x_drift_mm": _finite(1e3 * x_drift),
            "desired_x_drift_rate_mm_per_s": _finite(1e3 * x_rate),
            "desired_beta_drift_mrad": _finite(1e3 * b_drift),
            "desired_beta_drift_rate_mrad_per_s": _finite(1e3 * b_rate),
        }
    )
    force = normal_force(record, normal_world)
    result["peak_normal_force_N"] = float(force.max()) if len(force) else None
    if desired_normal > 0.0 and len(force):
        result["overshoot"] = float(force.max() / desired_normal - 1.0)
        final = t_p >= t_p[-1] - FINAL_WINDOW + 0.5 * config.plant.step
        hold = t_p >= hold_start
        f_final = force[final]
        # The force over each interface period T0: what a 10 ms interface can act on. The
        # average removes exactly the ripple at the interface rate that a piecewise commanded
        # trajectory leaves while the desired pose moves (drift stages).
        ratio = round(config.interface.period / config.plant.step)
        usable = len(f_final) - len(f_final) % ratio
        per_period = f_final[:usable].reshape(-1, ratio).mean(axis=1)
        result.update(
            {
                "desired_normal_force_N": desired_normal,
                "normal_force_final_mean_N": float(f_final.mean()),
                "normal_force_final_std_N": float(f_final.std()),
                "normal_force_final_min_N": float(f_final.min()),
                "normal_force_final_max_N": float(f_final.max()),
                "normal_force_final_error": float(f_final.mean() / desired_normal - 1.0),
                "normal_force_final_max_deviation": float(
                    np.abs(f_final / desired_normal - 1.0).max()
                ),
                "normal_force_final_max_deviation_per_period": (
                    float(np.abs(per_period / desired_normal - 1.0).max())
                    if len(per_period)
                    else None
                ),
                "force_error_rms_N": (
                    float(np.sqrt(np.mean((force[hold] - desired_normal) ** 2)))
                    if np.any(hold)
                    else None
                ),
            }
        )
    return result
