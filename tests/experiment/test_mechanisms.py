"""The mechanisms behind the paper's findings, each checked against its formula.

The findings of §4 and §6 (tests/experiment/test_paper_findings.py) say *that* the tool tilts,
drifts and presses; these tests say *by how much*, from the statics of the shipped set-up: the
sensor's compliance (its design's stiffness, `sensor.design`), the lever arm d = ˢp_a from the
sensor centre to the tcp (`tool.tcp_offset`; ˢR_a = I, so sensor and tcp axes coincide) and the
force. None of the expected values comes from fcctl's own output: each is computed here from
the config by the formula in the docstring.

Set-up (configs/paper/point_surface.yaml): the tcp presses along its z with f, at d = (d_x, 0,
d_z) = (0.35, 0, 0.20) m from the sensor centre. A force f·ẑ at d loads the sensor with the
moment d × f·ẑ = −d_x f about y, so the sensor tilts by c_β d_x f (c_β = 1/K_β, its rotational
compliance about y), and its tcp moves by that tilt times the lever: the tcp compliances of a
rigid lever on a diagonal sensor compliance are

    c_xx = c_x + c_β d_z²,  c_zz = c_z + c_β d_x²,  c_xz = −c_β d_x d_z.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import fcctl
from fcctl.config import load_experiment
from fcctl.plant.multibody import sensor_stiffness
from fcctl.spatial import se3_from_config


class Statics:
    """The compliances of the formulas above, from a config's sensor and tool."""

    def __init__(self, name: str) -> None:
        config = load_experiment(name).config
        K = sensor_stiffness(config)
        assert np.count_nonzero(K - np.diag(np.diag(K))) == 0, "the formulas assume diagonal K"
        assert np.allclose(config.tool.tcp_rotation, 0.0), "... and sensor axes = tcp axes"
        self.c_x, _, self.c_z, _, self.c_beta, _ = 1.0 / np.diag(K)
        self.d_x, d_y, self.d_z = config.tool.tcp_offset
        assert d_y == 0.0
        self.c_xx = self.c_x + self.c_beta * self.d_z**2
        self.c_zz = self.c_z + self.c_beta * self.d_x**2
        self.c_xz = -self.c_beta * self.d_x * self.d_z

    def tilt(self, force: float) -> float:
        """Sensor tilt [rad] under a push `force` [N] along tcp z."""
        return self.c_beta * self.d_x * force


POINT_SURFACE = Statics("paper/point_surface")


def _metrics(config: str, stage: str, **overrides: object) -> dict:
    run = fcctl.simulate(config, stage=stage, overrides=overrides)
    metrics = run[stage].metrics
    assert metrics["status"] == "complete"
    return metrics


@pytest.mark.parametrize("force", [50.0, 100.0, 150.0])
@pytest.mark.parametrize("stage", ["none", "4.4"])
def test_the_tilt_under_the_push_is_c_beta_d_x_f(stage: str, force: float) -> None:
    """The sensor's rotational deflection in contact is c_β d_x f for the force f held.

    Tolerance 5 %: the lateral friction force (at most μ f = 0.05 f) acts at the lever d_z and
    adds up to μ d_z / d_x ≈ 3 % to the moment; the deflection is one reading (10 µrad noise).
    """
    metrics = _metrics(
        "paper/point_surface", stage, **{"controller.desired_wrench": [0, 0, force, 0, 0, 0]}
    )
    tilt = 1e-3 * metrics["measured_rotation_beta_mrad_end"]
    expected = POINT_SURFACE.tilt(metrics["normal_force_final_mean_N"])
    assert tilt == pytest.approx(expected, rel=0.05)


def test_the_none_stage_drift_rate_times_tau_is_the_tilt() -> None:
    """Without compensation the desired tilt drifts at the tilt over τ (paper §4, Fig. 10a).

    Mechanism: the controller takes the sensor's tilt under the push, c_β d_x f, for a pose
    error and adds it to the raw desired pose every cycle (the object's orientation (10) is
    the real, tilted tcp; the desired torque is zero). The raw pose so stays the tilt ahead of
    the smoothed one, which follows at rate (raw − smoothed)/τ: the drift rate is
    c_β d_x f / τ, so rate × τ is the same for every τ and equals the tilt. This is why the
    drift's size in Fig. 12 ("tens of mrad") is set by the smoothing's τ, not a property of
    the sensor alone.

    Tolerance 10 % (the issue's): the discrete filter's gain 1 − exp(−T0/τ) is T0/τ to 3 % at
    τ = 0.15 s, and the tilt to 5 % (see the test above).
    """
    products, tilts = [], []
    for tau in (0.15, 0.3, 0.6):
        metrics = _metrics(
            "paper/point_surface", "none", **{"controller.filter_time_constant": tau}
        )
        products.append(1e-3 * metrics["desired_beta_drift_rate_mrad_per_s"] * tau)
        tilts.append(POINT_SURFACE.tilt(metrics["normal_force_final_mean_N"]))
    assert max(products) <= 1.1 * min(products)
    for product, tilt in zip(products, tilts, strict=True):
        assert abs(product) == pytest.approx(tilt, rel=0.1)


@pytest.mark.parametrize("stage", ["none", "4.4"])
def test_the_literal_paper_model_presses_c_z_over_c_z_plus_c_beta_d_x_squared(stage: str) -> None:
    """With (5)-(6) read literally (the sensor's own c_z, no lever arm) the controller commands
    the offset c_z f_d; the tcp, free to turn in point-surface contact, yields by
    c_zz = c_z + c_β d_x² per newton, so the force is f_d c_z / (c_z + c_β d_x²): 0.22 f_d
    for the shipped sensor and tool, the −78 % of docs/paper-notes.md.

    Tolerance 3 %: the formula leaves out the friction force (up to μ f = 0.05 f) at the lever
    d_z, whose moment takes up to μ d_z / d_x ≈ 3 % of the tilt and so raises the force.
    """
    s = POINT_SURFACE
    metrics = _metrics("paper/point_surface", stage, **{"controller.compliance_model": "paper"})
    ratio = metrics["normal_force_final_mean_N"] / metrics["desired_normal_force_N"]
    assert ratio == pytest.approx(s.c_z / (s.c_z + s.c_beta * s.d_x**2), rel=0.03)


def test_form_fit_presses_by_the_factor_of_the_held_lateral_motion() -> None:
    """In form fit the controller ((7), all six DOF sensed) holds the tcp's lateral (x)
    deflection at its commanded c_xx·0 = 0, and the hole supplies the lateral force that
    takes: f_x = −c_xz f_z / c_xx. The tcp then yields along z only by c_zz − c_xz²/c_xx per
    newton, while the per-axis tcp model (`tcp_diagonal`) commands the offset c_zz f_d; so the
    force is f_d / (1 − c_xz² / (c_xx c_zz)): 2.14 f_d for the shipped set-up (the form-fit
    overshoot of docs/results/form-fit.md). In point-surface contact nothing supplies f_x,
    and the same condition is the x drift of §4, which here carries the screw to the wall.
    Stage 4.2 keeps the tool's orientation ((28)), where the linear statics hold; without
    compensation the evasive rotation changes the geometry as it goes (2.0 f_d after 12 s),
    and with (29) (4.3, 4.4) the x drift stops before the wall.

    Tolerance 1 % (as the calibrated check in test_paper_findings.py): the sensor noise and
    the friction of the screw in the hole.
    """
    s = Statics("paper/form_fit")
    metrics = _metrics("paper/form_fit", "4.2")
    ratio = metrics["normal_force_final_mean_N"] / metrics["desired_normal_force_N"]
    assert ratio == pytest.approx(1.0 / (1.0 - s.c_xz**2 / (s.c_xx * s.c_zz)), rel=0.01)


def test_full_contact_reports_when_the_tilted_face_comes_to_lie_flat() -> None:
    """Full contact on an object tilted by 10 mrad (configs/examples/full_contact_tilted.yaml):
    until the tool's face lies on the object's it rides on the face's edge, so the face carries the
    largest torque it can, f_n × r (r = `contact.face_radius`: beyond it the face lifts at one
    edge), and the summary says when the face came within 1 mrad (`alignment_time_s`, from
    contact) and the angle left at the end.

    The angle is checked against one computed here from the last tcp pose and the object's
    orientation (goal pose × `contact.object.offset`), the torque against f_n r while the face
    is still tilted by more than 2 mrad (the edge torque saturates the tilt spring, 5e5 N m/rad,
    for any tilt above f_n r / k ≈ 0.03 mrad).
    """
    loaded = load_experiment("examples/full_contact_tilted")
    run = fcctl.simulate(loaded.config, stage="none")
    stage = run["none"]
    metrics, record = stage.metrics, stage.signals.record
    contact = metrics["contact_time_s"]
    assert 1.0 < metrics["alignment_time_s"] < loaded.config.task.duration - contact
    T_w_o = se3_from_config(loaded.config.task.goal_pose) * se3_from_config(
        loaded.config.contact.object.offset
    )
    x, y, z, w = record.tcp_pose[-1, 3:]
    R_w_tcp = pin.Quaternion(w, x, y, z).toRotationMatrix()
    angle = np.arccos(np.clip(R_w_tcp[:, 2] @ T_w_o.rotation[:, 2], -1.0, 1.0))
    assert metrics["alignment_error_mrad_end"] == pytest.approx(1e3 * angle, abs=1e-3)
    assert angle < 1e-3

    t = record.plant_time
    tilted = (t > contact + loaded.config.controller.force_ramp_time) & (
        t < contact + metrics["alignment_time_s"] - 1.0
    )
    normal = -record.contact_wrench_tcp[tilted, 2]
    edge = normal * loaded.config.contact.face_radius
    tilt_torque = np.hypot(*record.contact_wrench_tcp[tilted, 3:5].T)
    assert np.count_nonzero(tilted) > 1000
    assert np.allclose(tilt_torque, edge, rtol=0.02)
    # ... and the force held meanwhile is short of f_d: what `force_error_rms_contact_N` shows.
    assert normal.mean() < 0.9 * metrics["desired_normal_force_N"]
    assert metrics["force_error_rms_contact_N"] > 0.1 * metrics["desired_normal_force_N"]


def test_a_face_that_never_comes_to_lie_flat_has_no_alignment_time() -> None:
    metrics = _metrics("examples/full_contact_tilted", "none", **{"task.duration": 3.0})
    assert metrics["alignment_time_s"] is None
    assert metrics["alignment_error_mrad_end"] > 1.0
