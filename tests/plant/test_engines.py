"""The compiled plant engine against its Python reference: same model, same physics, step by
step and over whole closed-loop runs; and its guards against bad input."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from fcctl.compiled import model_joints
from fcctl.config import load_experiment
from fcctl.experiment.runner import run_stage
from fcctl.experiment.world import SimulatedWorld
from fcctl.plant.contact import ObjectState
from fcctl.plant.multibody import PythonEngine
from fcctl.robot.inner_loop import PythonRobotKernel
from fcctl.schema.loader import shipped_configs

QUIET = ["sensor.noise_std=[0,0,0,0,0,0]", "sensor.quantization=[0,0,0,0,0,0]"]
#: Start at the goal pose, the tip on the surface (tcp z = sensor z = world x into the
#: object), with gravity turned to press the tool onto it.
AT_SURFACE = [
    "task.approach.distance=0",
    "task.approach.overtravel=0",
    "plant.gravity=[9.81, 0, -2]",
]

#: One config per branch of the contact and object models.
CASES = {
    "point_surface": (None, []),
    "form_fit": (shipped_configs() / "paper/form_fit.yaml", []),
    "full": (shipped_configs() / "examples/full_contact.yaml", []),
    "surface_step": (shipped_configs() / "section2/contour_step.yaml", []),
    "conveyor_stop_and_go": (shipped_configs() / "section2/conveyor_stop_and_go.yaml", []),
    "compliant_object": (None, ["contact.object.stiffness=2e5", "contact.object.mass=300"]),
    "ideal_robot": (None, ["robot.mode=ideal"]),
    "substeps": (None, ["plant.substeps=3"]),
}


def _setups(path, overrides) -> tuple[SimulatedWorld, SimulatedWorld]:
    def build(engine: str) -> SimulatedWorld:
        return SimulatedWorld(load_experiment(path, [*overrides, f"plant.engine={engine}"]).config)

    return build("python"), build("compiled")


def test_the_rebuilt_model_has_the_dynamics_of_the_python_model() -> None:
    """aba of the model rebuilt in C++ from joints and inertias equals Pinocchio's on the
    original (KR 210 URDF + housing + free-flyer tool), at random states."""
    reference, compiled = _setups(None, [])
    model = reference.plant.model
    data = model.createData()
    rng = np.random.default_rng(7)
    for _ in range(20):
        # Seeded (pin.randomConfiguration draws the free-flyer quaternion from Eigen's own
        # unseeded generator): a random tangent step from the neutral configuration.
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, size=model.nv))
        v = rng.normal(size=model.nv)
        tau = rng.normal(scale=100.0, size=model.nv)
        expected = pin.aba(model, data, q, v, tau)
        np.testing.assert_allclose(
            compiled.plant.engine.aba(q, v, tau), expected, rtol=1e-10, atol=1e-10
        )


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_drop_into_contact_is_the_same_in_both_engines(case) -> None:
    """From the same disturbed state (tool pressed into the surface and pushed sideways on its
    springs), both
    engines give the same state, observations and energy at every step of a drop into contact
    with the robot's servo holding its start: the same floating-point physics up to rounding
    (the tolerance is rounding, amplified by 200 steps of a stiff contact)."""
    path, overrides = CASES[case]
    reference, compiled = _setups(path, [*QUIET, *AT_SURFACE, *overrides])
    steps = 200
    touches = 0
    for setup in (reference, compiled):
        plant = setup.plant
        n = plant.ids.n_arm
        plant.q[n + 2] += 6e-4  # sensor z points into the object: 0.15 mm into the surface
        plant.v[n + 1] = 0.05
        plant.v[n + 3] = 0.2
    hold = np.stack((reference.q0, np.zeros(6), np.zeros(6)))
    servo = reference.servo
    tau_hold = servo.feedforward_torque(hold)
    for _ in range(steps):
        taus = []
        for setup in (reference, compiled):
            plant = setup.plant
            n = plant.ids.n_arm
            if plant.ideal:
                plant.step(np.zeros(n), hold)
                taus.append(np.zeros(n))
            else:  # a PD hold on the start pose, the same law for both
                tau = tau_hold + servo.kp * (reference.q0 - plant.q[:n]) - servo.kd * plant.v[:n]
                plant.step(tau)
                taus.append(tau)
        a, b = reference.plant, compiled.plant
        touches += a.in_contact
        assert a.in_contact == b.in_contact
        np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-11)
        np.testing.assert_allclose(b.v, a.v, rtol=0, atol=1e-8)
        np.testing.assert_allclose(b.step_deflection, a.step_deflection, rtol=0, atol=1e-11)
        np.testing.assert_allclose(b.tip_pose7, a.tip_pose7, rtol=0, atol=1e-11)
        np.testing.assert_allclose(
            b.contact_wrench_world, a.contact_wrench_world, rtol=1e-7, atol=1e-6
        )
        np.testing.assert_allclose(b.object_pose7, a.object_pose7, rtol=0, atol=1e-11)
        assert b.energy() == pytest.approx(a.energy(), rel=1e-9, abs=1e-9)
    assert touches > 20  # the case did exercise its contact model
    assert isinstance(reference.plant.engine, PythonEngine)
    assert not isinstance(compiled.plant.engine, PythonEngine)


@pytest.mark.slow
@pytest.mark.parametrize(
    "case", ["point_surface", "form_fit", "conveyor_stop_and_go", "ideal_robot"]
)
def test_closed_loop_runs_agree_between_engines(case) -> None:
    """A 3 s closed-loop stage (controller, interface, servo, plant) records the same in both
    engines: the controller sees the same readings, so the loop does not amplify rounding."""
    path, overrides = CASES[case]
    configs = [
        load_experiment(path, [*overrides, "task.duration=3.0", f"plant.engine={engine}"]).config
        for engine in ("python", "compiled")
    ]
    records = [run_stage(config).record for config in configs]
    a, b = records
    assert a.status == b.status == "complete"
    for name in ("tcp_pose", "deflection", "joint_position", "desired_pose", "object_pose"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.joint_effort, a.joint_effort, rtol=1e-7, atol=1e-5)
    np.testing.assert_allclose(b.contact_wrench_tcp, a.contact_wrench_tcp, rtol=1e-6, atol=1e-4)
    np.testing.assert_array_equal(b.contact_detected, a.contact_detected)
    assert np.abs(a.contact_wrench_tcp[:, 2]).max() > 10.0  # in contact


def test_the_record_must_be_written_in_place() -> None:
    """The compiled engine writes into the run's arrays; one that would need a copy (another
    dtype, not contiguous) is refused instead of being written to a copy and lost."""
    setup = SimulatedWorld(load_experiment(None).config)
    engine = setup.plant.engine
    good = np.zeros((10, 6))
    for bad in (np.zeros((10, 6), dtype=np.float32), np.zeros((10, 12))[:, ::2]):
        with pytest.raises(TypeError):
            engine.bind_record(bad, good, good, good, np.zeros((10, 7)), good, None)
    with pytest.raises(ValueError, match="object_pose must be a C-contiguous float64 array"):
        engine.bind_record(
            good, good, good, good, np.zeros((10, 7)), good, np.zeros((10, 7), dtype=np.float32)
        )
    engine.bind_record(good, good, good, good, np.zeros((10, 7)), good, None)
    engine.bind_servo(setup.servo)
    plan = np.zeros((11, 3, 6))
    with pytest.raises(ValueError, match="record array joint_position has the wrong shape"):
        engine.advance(5, 10, np.zeros((10, 6)), plan)  # rows 5..14 of a 10-row record
    with pytest.raises(ValueError, match=r"plan has shape \(steps \+ 1, 3, n_arm\)"):
        engine.advance(0, 10, np.zeros((10, 6)), np.zeros((10, 3, 6)))


def test_a_joint_type_the_compiled_engine_lacks_is_named() -> None:
    """A URDF with a joint the compiled engine does not rebuild fails with the joint type and
    the way out, not with wrong dynamics."""
    from fcctl import _sim

    setup = SimulatedWorld(load_experiment(None).config)
    eye = np.eye(4)
    joints = [
        {
            "kind": "JointModelSpherical",
            "axis": np.zeros(3),
            "parent": 0,
            "placement": eye,
            "mass": 1.0,
            "lever": np.zeros(3),
            "inertia": np.eye(3),
            "name": "ball",
        }
    ]
    with pytest.raises(ValueError, match=r"JointModelSpherical is not supported.*engine: python"):
        _sim.Plant(
            joints,
            np.zeros(3),
            np.zeros(3),
            1,
            eye,
            0,
            setup.plant.K,
            setup.plant.D,
            setup.config.plant,
            False,
            setup.config.contact,
            ObjectState(setup.config.contact, setup.T_w_o),
        )


def test_the_compiled_engine_reads_the_configuration_sections_by_field_name() -> None:
    """The kernels take the pydantic sections as they are; a section without a field they
    read is refused with the field's name (no silent default)."""
    from fcctl import _sim

    setup = SimulatedWorld(load_experiment(None).config)
    plant, contact = setup.plant, setup.config.contact
    arguments = {
        "joints": model_joints(plant.model),
        "gravity": np.asarray(plant.model.gravity.linear),
        "armature": np.asarray(plant.model.armature, dtype=float),
        "tcp_joint": int(plant.model.frames[plant.ids.tcp_frame].parentJoint),
        "tcp_placement": plant.model.frames[plant.ids.tcp_frame].placement.homogeneous,
        "n_arm": plant.ids.n_arm,
        "K": plant.K,
        "D": plant.D,
        "plant": setup.config.plant,
        "ideal": False,
        "contact": contact,
        "object_frame": ObjectState(contact, setup.T_w_o),
    }
    _sim.Plant(**arguments)
    lacking = SimpleNamespace(**{**dict(contact), "friction": SimpleNamespace(coefficient=0.1)})
    with pytest.raises(ValueError, match="has no field 'stick_stiffness'"):
        _sim.Plant(**{**arguments, "contact": lacking})


def test_without_the_compiled_kernels_the_python_engine_runs_and_says_so_once(
    monkeypatch,
) -> None:
    """A missing compiled module: `plant.engine: compiled` builds the Python plant and robot
    kernel, with one KernelsMissingWarning per process however many plants are built."""
    import fcctl.compiled

    monkeypatch.setattr(fcctl.compiled, "_import", lambda: (None, "fcctl._sim is not built"))
    monkeypatch.setattr(fcctl.compiled, "_warned", False)
    config = load_experiment(None).config
    assert config.plant.engine == "compiled"
    with pytest.warns(fcctl.compiled.KernelsMissingWarning, match="Python plant") as caught:
        setups = [SimulatedWorld(config), SimulatedWorld(config)]
    assert len(caught) == 1
    for setup in setups:
        assert isinstance(setup.plant.engine, PythonEngine)
        assert isinstance(setup.inner.kernel, PythonRobotKernel)
    assert fcctl.compiled.engine_status() == ("python", "fcctl._sim is not built")
