"""The controller's model apart from the world (`controller_model`): runs against the statics.

The exact model (the default, or the plant's values written out) must give today's run; a
wrong model must bias the force by what the statics of the pose loop predict, worked out in
each test's docstring from the controller's equations, not read off a run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.experiment.metrics import stage_metrics
from fcctl.experiment.runner import run_stage
from fcctl.plant.multibody import sensor_stiffness
from fcctl.signals import SIGNALS, StageRecord
from fcctl.spatial import se3_from_config

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
POINT_SURFACE = CONFIGS / "paper" / "point_surface.yaml"
FULL_CONTACT = CONFIGS / "examples" / "full_contact.yaml"
GRAVITY = 9.81  # |g| of the shipped configs [m/s²]


def _run(path: Path, overrides: list[str]) -> tuple[StageRecord, dict]:
    config = load_experiment(path, overrides).config
    record = run_stage(config).record
    T_w_o = se3_from_config(config.task.goal_pose) * se3_from_config(config.contact.object.offset)
    return record, stage_metrics(record, config, T_w_o.rotation[:, 2])


# -- the exact model ------------------------------------------------------------------------
SHORT_43 = ["controller.stage=4.3", "task.duration=4.0"]  # (28)+(29): every part of the model


def test_the_exact_model_given_outright_reproduces_the_run_without_the_section() -> None:
    """The plant's own values written into `controller_model` (stiffness matrix, mass, centre
    of mass, tcp offset and rotation) give the same record, array for array and bit for bit,
    as the run without the section: the section is the one source of the controller's model
    and its default is the plant."""
    plant = load_experiment(POINT_SURFACE).config
    tool = plant.tool
    K = sensor_stiffness(plant)
    explicit = [
        f"controller_model.sensor.stiffness_matrix={K.tolist()}",
        f"controller_model.tool.mass={tool.mass!r}",
        f"controller_model.tool.center_of_mass={list(tool.center_of_mass)}",
        f"controller_model.tool.tcp_offset={list(tool.tcp_offset)}",
        f"controller_model.tool.tcp_rotation={list(tool.tcp_rotation)}",
    ]
    plain, _ = _run(POINT_SURFACE, SHORT_43)
    given, _ = _run(POINT_SURFACE, [*SHORT_43, *explicit])
    assert plain.status == given.status == "complete"
    compared = 0
    for signal in SIGNALS:
        a, b = getattr(plain, signal.name), getattr(given, signal.name)
        np.testing.assert_array_equal(a, b, err_msg=signal.name)
        compared += a.size > 0
    assert compared > 20  # the record's arrays, not empty ones


# -- a wrong sensor stiffness ---------------------------------------------------------------
@pytest.fixture(scope="module")
def exact_43() -> dict:
    return _run(POINT_SURFACE, ["controller.stage=4.3"])[1]


@pytest.mark.parametrize("scale", [0.8, 1.25])
def test_a_scaled_stiffness_biases_the_force_by_one_over_the_scale(
    scale: float, exact_43: dict
) -> None:
    """Statics of the pose loop: the controller measures the tcp displacement ᵃx_a' from the
    deflection by geometry, (11), with no stiffness in it, and commands x_d = x_o · ᵒT_d with
    ᵒp_d = C f_d, (5) and (10). At rest x_a = x_d, so the measured displacement is
    ᵃx_a' = C_model f_d: it regulates its estimated force f̂ = K_model δ to f_d. The plant
    answers that displacement with its own stiffness, f = K_true δ. With K_model = s K_true
    on every axis, C_model = C_true / s (every compliance model is linear in C_s), so
    f = f_d / s along the pressing axis; the §4.1 conditions (25)-(27) are ratios of
    compliances and do not change. Checked on the mean normal force (ground truth) of the
    last 2 s of the paper's point-surface run in stage 4.3 (no drift), against the exact
    model's run: the ratio within 1 %, what remains of the transient and the friction
    coupling (configs/paper/point_surface.yaml: 0.5 % per 0.01 of μ)."""
    _, m = _run(
        POINT_SURFACE,
        ["controller.stage=4.3", f"controller_model.sensor.stiffness_scale={[scale] * 6}"],
    )
    assert m["status"] == "complete" and exact_43["status"] == "complete"
    ratio = m["normal_force_final_mean_N"] / exact_43["normal_force_final_mean_N"]
    assert ratio == pytest.approx(1.0 / scale, rel=0.01)
    assert m["normal_force_final_error"] == pytest.approx(1.0 / scale - 1.0, abs=0.02)


# -- a wrong tool mass -----------------------------------------------------------------------
TILT = 0.1  # rad: the tool turned about tcp y after the tare, and the face with it


def _turned_after_the_tare(mass_scale: float) -> list[str]:
    """Full contact (all six DOF, the coupled compliance: the statics are exact) with the
    tool turned by TILT about tcp y in free space after the tare, onto a face turned the
    same: the tool's weight gains the component |g| sin TILT along the pressing axis tcp z."""
    return [
        "task.duration=8.0",
        f"task.moves=[{{start: 0.3, duration: 0.6, displacement: [0, 0, 0, 0, {TILT}, 0]}}]",
        "task.approach.start=1.0",
        f"contact.object.offset.rotvec=[0, {TILT}, 0]",
        f"controller_model.tool.mass_scale={mass_scale}",
    ]


@pytest.mark.parametrize("mass_scale", [0.9, 1.1])
def test_a_tool_mass_error_biases_the_force_by_its_weight_change_along_the_pressing_axis(
    mass_scale: float,
) -> None:
    """Statics of the tare: the tare measures the weight at the tare's orientation, so a
    wrong mass shows only in the change of the weight the mass model subtracts when the tool
    has turned since. The reading holds the contact's deflection plus C_s W_true(R); the
    controller removes the tare C_s W_true(R₀) and C_s (W_model(R) − W_model(R₀)), so its
    deflection is off by −C_s ΔW with ΔW = Δm (g_s, c × g_s) and g_s = ˢR_wᵀ g − ˢR_w₀ᵀ g, the
    change of g in sensor axes. In full contact with the coupled compliance the pose loop
    holds the estimated tcp wrench at w_d, so the true tcp wrench is w_d − ᵃX_s ΔW, and the
    force part of a wrench moves between frames unchanged: the true pressing force is
    f_d − Δm (g·n − g·n₀), n the pressing direction (tcp z) in the world. Turned by TILT
    from a horizontal n₀, g·n = |g| sin TILT: a heavier model (Δm > 0) presses less.
    Checked against the exact model's run of the same turn, within 5 % of the bias of 5.9 N
    (measured 5.76 N: the moment part of ΔW, Δm (c − d) × g, tilts the tool on the face a
    little)."""
    config = load_experiment(FULL_CONTACT).config
    delta_m = (mass_scale - 1.0) * config.tool.mass
    _, exact = _run(FULL_CONTACT, _turned_after_the_tare(1.0))
    _, wrong = _run(FULL_CONTACT, _turned_after_the_tare(mass_scale))
    assert exact["status"] == wrong["status"] == "complete"
    # The exact model presses f_d also in the turned orientation (the mass model works).
    assert exact["normal_force_final_error"] == pytest.approx(0.0, abs=0.01)
    bias = wrong["normal_force_final_mean_N"] - exact["normal_force_final_mean_N"]
    expected = -delta_m * GRAVITY * np.sin(TILT)
    assert bias == pytest.approx(expected, rel=0.05)


# -- located errors ------------------------------------------------------------------------
BAD_VALUES = [
    ("sensor:\n    stiffness_scale: [1, 1, -0.5, 1, 1, 1]", 2, "sensor.stiffness_scale.2"),
    ("tool:\n    mass_scale: 0", 2, "tool.mass_scale"),
    ("tool:\n    tcp_rotation_error: [0, 4.0, 0]", 2, "tool.tcp_rotation_error"),
    ("sensor:\n    coupling: maybe", 2, "sensor.coupling"),
    ("tool:\n    mas: 60.0", 2, "tool.mas"),
]


@pytest.mark.parametrize(("section", "offset", "path"), BAD_VALUES)
def test_a_bad_value_in_the_section_is_located(
    section: str, offset: int, path: str, tmp_path: Path
) -> None:
    """A bad value is `file:line:col: controller_model.<path>: message`, at its line."""
    text = f"extends: {POINT_SURFACE}\ncontroller_model:\n  {section}\n"
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_experiment(bad)
    (problem,) = info.value.problems
    message = str(problem)
    line = 2 + offset  # extends, controller_model, the subsection, the value
    assert message.startswith(f"{bad}:{line}:"), message
    assert f": controller_model.{path}: " in message


def test_both_forms_of_the_assumed_stiffness_are_refused_at_the_section(tmp_path: Path) -> None:
    """A matrix and a diagonal at once: which one the controller assumes is not clear."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        f"extends: {POINT_SURFACE}\ncontroller_model:\n  sensor:\n"
        "    stiffness_diagonal: [1.0e6, 1.0e6, 1.0e6, 3.0e4, 3.0e4, 3.0e4]\n"
        f"    stiffness_matrix: {np.diag([1e6] * 3 + [3e4] * 3).tolist()}\n"
    )
    with pytest.raises(ConfigError) as info:
        load_experiment(bad)
    (problem,) = info.value.problems
    assert str(problem).startswith(f"{bad}:3:3: controller_model.sensor: ")  # the section
    assert "controller_model.sensor" in str(problem) and "at most one way" in str(problem)
