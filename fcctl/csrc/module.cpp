// The compiled simulation kernels of fcctl, `fcctl._sim`: the ground-truth plant (`Plant`,
// plant.hpp) and the numerics of the robot's own controller (`Robot`, robot.hpp). The models
// are rebuilt from the Python models' joints and inertias (fcctl/compiled.py), so both
// implementations compute on the same multibody systems.
#include "plant.hpp"
#include "robot.hpp"

namespace py = pybind11;
using fcctl::Plant;
using fcctl::Robot;
using fcctl::RowMatrix;
using fcctl::VectorXd;

PYBIND11_MODULE(_sim, m) {
  m.doc() = "Compiled simulation kernels of fcctl: plant and robot (see fcctl/csrc).";
  py::class_<Plant>(m, "Plant")
      .def(py::init<const py::list&, const fcctl::Vector3d&, const VectorXd&, int,
                    const Eigen::Matrix4d&, int, const fcctl::Matrix6d&, const fcctl::Matrix6d&,
                    py::handle, bool, py::handle, py::handle, const fcctl::Vector6d&>(),
           py::arg("joints"), py::arg("gravity"), py::arg("armature"), py::arg("tcp_joint"),
           py::arg("tcp_placement"), py::arg("n_arm"), py::arg("K"), py::arg("D"),
           py::arg("plant"), py::arg("ideal"), py::arg("contact"), py::arg("object_frame"),
           py::arg("prestress") = fcctl::Vector6d::Zero().eval())
      .def_property_readonly(
          "q", [](Plant& e) -> Eigen::Ref<VectorXd> { return e.q(); },
          py::return_value_policy::reference_internal)
      .def_property_readonly(
          "v", [](Plant& e) -> Eigen::Ref<VectorXd> { return e.v(); },
          py::return_value_policy::reference_internal)
      .def_property_readonly("time", &Plant::time)
      .def_property_readonly("nq", &Plant::nq)
      .def_property_readonly("nv", &Plant::nv)
      .def_property_readonly("step_deflection", &Plant::step_deflection)
      .def_property_readonly("tip_pose7", &Plant::tip_pose7)
      .def_property_readonly("contact_wrench_world", &Plant::contact_wrench_world)
      .def_property_readonly("in_contact", &Plant::in_contact)
      .def_property_readonly("normal_force", &Plant::normal_force)
      .def_property_readonly("penetration", &Plant::penetration)
      .def_property_readonly("object_pose7", &Plant::object_pose7)
      .def_property_readonly("deflection", &Plant::deflection)
      .def("check", &Plant::check, py::arg("limit"))
      .def("aba", &Plant::aba, py::arg("q"), py::arg("v"), py::arg("tau"))
      .def("energy", &Plant::energy)
      .def("bind_servo", &Plant::bind_servo, py::arg("servo"))
      .def("bind_record", &Plant::bind_record, py::arg("joint_position").noconvert(),
           py::arg("joint_velocity").noconvert(), py::arg("joint_effort").noconvert(),
           py::arg("deflection").noconvert(), py::arg("tcp_pose").noconvert(),
           py::arg("contact_wrench").noconvert(), py::arg("object_pose"))
      .def("step", &Plant::step, py::arg("tau_arm"), py::arg("arm_motion") = py::none())
      .def("advance", &Plant::advance, py::arg("first"), py::arg("count"),
           py::arg("command_torque"), py::arg("plan"));

  py::class_<Robot>(m, "Robot")
      .def(py::init<const py::list&, const fcctl::Vector3d&, const py::list&,
                    const fcctl::Vector3d&, const VectorXd&, int, const Eigen::Matrix4d&,
                    py::handle, double, double, int, const VectorXd&>(),
           py::arg("arm"), py::arg("arm_gravity"), py::arg("payload"),
           py::arg("payload_gravity"), py::arg("payload_armature"), py::arg("joint"),
           py::arg("T_j_a"), py::arg("servo"), py::arg("period"), py::arg("step"),
           py::arg("steps"), py::arg("q0"))
      .def_property_readonly(
          "coeffs", [](Robot& r) -> Eigen::Ref<RowMatrix> { return r.coeffs(); },
          py::return_value_policy::reference_internal)
      .def_property_readonly(
          "feedforward", [](Robot& r) -> Eigen::Ref<RowMatrix> { return r.feedforward(); },
          py::return_value_policy::reference_internal)
      .def_property_readonly(
          "command_torque",
          [](Robot& r) -> Eigen::Ref<RowMatrix> { return r.command_torque(); },
          py::return_value_policy::reference_internal)
      .def_property_readonly("plan",
                             [](py::object self) {
                               Robot& r = self.cast<Robot&>();
                               return fcctl::view(r.plan_data(), {r.steps() + 1, 3, r.n()},
                                                  self);
                             })
      .def("inverse", &Robot::inverse, py::arg("target"), py::arg("q_seed"), py::arg("tol"),
           py::arg("max_iter"))
      .def("knot_velocity", &Robot::knot_velocity, py::arg("q_i"), py::arg("before"),
           py::arg("at"), py::arg("after"), py::arg("span"), py::arg("first"))
      .def("replan", &Robot::replan, py::arg("s"), py::arg("target"), py::arg("v_target"),
           py::arg("tau_contact"));
}
