// The numerics of the robot's own controller (`Robot`, the twin of
// fcctl.robot.inner_loop.PythonRobotKernel): what it does at each interface tick with the knots
// of its active segment — inverse kinematics, knot tangents, Hermite interpolation and RNEA
// feed-forward. tests/robot/test_robot_kernel.py compares both implementations.
#pragma once

#include "common.hpp"

#include <utility>

namespace fcctl {

class Robot {
 public:
  // arm: the robot's kinematic model; payload: arm + housing + tool as one rigid body (its
  // nominal dynamic model); joint, T_j_a: the nominal tcp in the last joint's frame; servo:
  // the fcctl.robot.inner_loop.JointServo whose gains kp, kd and `feedforward` switch apply.
  Robot(const py::list& arm, const Vector3d& arm_gravity, const py::list& payload,
        const Vector3d& payload_gravity, const VectorXd& payload_armature, int joint,
        const Eigen::Matrix4d& T_j_a, py::handle servo, double period, double step, int steps,
        const VectorXd& q0);

  // Views of the plan of the current interface period.
  RowMatrix& coeffs() { return coeffs_; }
  double* plan_data() { return plan_.data(); }
  RowMatrix& feedforward() { return feedforward_torque_; }
  RowMatrix& command_torque() { return command_torque_; }
  int steps() const { return steps_; }
  int n() const { return n_; }

  // ArmKinematics.inverse: damped least squares on the tcp-local error.
  std::pair<bool, VectorXd> inverse(const Eigen::Matrix4d& target, const VectorXd& q_seed,
                                    double tol, int max_iter);
  // Joint velocity at knot `at` along the segment: the central difference of the Cartesian
  // knots before, at, after (before = at at the first knot) over `span`, through the local
  // tcp Jacobian at q_i.
  VectorXd knot_velocity(const VectorXd& q_i, const Eigen::Matrix4d& before,
                         const Eigen::Matrix4d& at, const Eigen::Matrix4d& after, double span,
                         bool first);
  // Plan the next period from the command at s after the last plan to the knot target.
  void replan(double s, const VectorXd& target, const VectorXd& v_target,
              const VectorXd& tau_contact);

 private:
  pin::SE3 tcp_pose(const VectorXd& q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> tcp_jacobian_local(const VectorXd& q);
  VectorXd rnea_row(int k);
  void fill_plan();

  Model arm_;
  Data arm_data_;
  Model payload_;
  Data payload_data_;
  pin::JointIndex joint_;
  pin::SE3 T_j_a_;
  Matrix6d T_a_j_action_;
  VectorXd kp_, kd_;
  bool feedforward_;
  double period_;
  int steps_, n_;
  Data::Matrix6x J_;
  RowMatrix coeffs_, basis_, feedforward_torque_, command_torque_;
  VectorXd plan_;  // (steps + 1, 3, n), row-major
};

}  // namespace fcctl
