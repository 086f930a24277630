// The robot's own controller: see robot.hpp.
#include "robot.hpp"

#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <stdexcept>

namespace fcctl {

Robot::Robot(const py::list& arm, const Vector3d& arm_gravity, const py::list& payload,
             const Vector3d& payload_gravity, const VectorXd& payload_armature, int joint,
             const Eigen::Matrix4d& T_j_a, py::handle servo, double period, double step,
             int steps, const VectorXd& q0)
    : arm_(build_model(arm, arm_gravity, VectorXd::Zero(static_cast<int>(q0.size())))),
      arm_data_(arm_),
      payload_(build_model(payload, payload_gravity, payload_armature)),
      payload_data_(payload_),
      joint_(static_cast<pin::JointIndex>(joint)),
      T_j_a_(se3_from(T_j_a)),
      T_a_j_action_(T_j_a_.inverse().toActionMatrix()),
      kp_(servo.attr("kp").cast<VectorXd>()),
      kd_(servo.attr("kd").cast<VectorXd>()),
      feedforward_(servo.attr("feedforward").cast<bool>()),
      period_(period),
      steps_(steps),
      n_(static_cast<int>(q0.size())) {
  if (arm_.nq != n_ || arm_.nv != n_ || payload_.nv != n_)
    throw std::invalid_argument("the arm models must have one coordinate per joint");
  if (kp_.size() != n_ || kd_.size() != n_)
    throw std::invalid_argument("servo gains need one value per joint");
  J_ = Data::Matrix6x::Zero(6, n_);
  coeffs_ = RowMatrix::Zero(4, n_);
  coeffs_.row(0) = q0.transpose();
  plan_ = VectorXd::Zero((steps_ + 1) * 3 * n_);
  feedforward_torque_ = RowMatrix::Zero(steps_, n_);
  command_torque_ = RowMatrix::Zero(steps_, n_);
  // Rows (1, s, s², s³), (0, 1, 2s, 3s²), (0, 0, 2, 6s) of the servo steps s = 0, h, ..., T0.
  basis_ = RowMatrix::Zero((steps_ + 1) * 3, 4);
  for (int k = 0; k <= steps_; ++k) {
    const double t = step * k;
    basis_.row(3 * k) << 1.0, t, t * t, t * t * t;
    basis_.row(3 * k + 1) << 0.0, 1.0, 2.0 * t, 3.0 * t * t;
    basis_.row(3 * k + 2) << 0.0, 0.0, 2.0, 6.0 * t;
  }
  fill_plan();
}

std::pair<bool, VectorXd> Robot::inverse(const Eigen::Matrix4d& target,
                                         const VectorXd& q_seed, double tol, int max_iter) {
  const pin::SE3 T_w_a = se3_from(target);
  VectorXd q = q_seed;
  for (int it = 0; it < max_iter; ++it) {
    const pin::SE3 T = tcp_pose(q);
    const Vector6d err = pin::log6(T.actInv(T_w_a)).toVector();  // in the tcp frame
    const double size = err.dot(err);
    if (size < tol * tol) return {true, q};
    const Eigen::Matrix<double, 6, Eigen::Dynamic> J_a = tcp_jacobian_local(q);
    const Matrix6d A = J_a * J_a.transpose() + 1e-10 * Matrix6d::Identity();
    q += J_a.transpose() * A.partialPivLu().solve(err);
    if (size < 1e-12) return {true, q};  // the step leaves an error of order |err|² < tol
  }
  return {false, q};
}

VectorXd Robot::knot_velocity(const VectorXd& q_i, const Eigen::Matrix4d& before,
                              const Eigen::Matrix4d& at, const Eigen::Matrix4d& after,
                              double span, bool first) {
  if (n_ != 6) throw std::invalid_argument("knot velocities need a 6-joint arm");
  const pin::SE3 B = se3_from(before), A = se3_from(at), C = se3_from(after);
  Vector6d twist = pin::log6(A.actInv(C)).toVector();
  if (!first) twist += pin::log6(B.actInv(A)).toVector();
  const Eigen::Matrix<double, 6, Eigen::Dynamic> J_a = tcp_jacobian_local(q_i);
  return Matrix6d(J_a).partialPivLu().solve(twist / span);
}

void Robot::replan(double s, const VectorXd& target, const VectorXd& v_target,
                   const VectorXd& tau_contact) {
  const double T = period_;
  const Eigen::RowVector4d bq(1.0, s, s * s, s * s * s), bv(0.0, 1.0, 2.0 * s, 3.0 * s * s);
  const VectorXd q_now = (bq * coeffs_).transpose();
  const VectorXd v_now = (bv * coeffs_).transpose();
  const VectorXd dq = target - q_now;
  coeffs_.row(0) = q_now.transpose();
  coeffs_.row(1) = v_now.transpose();
  coeffs_.row(2) = ((3.0 * dq - (2.0 * v_now + v_target) * T) / (T * T)).transpose();
  coeffs_.row(3) = ((-2.0 * dq + (v_now + v_target) * T) / (T * T * T)).transpose();
  fill_plan();
  // RNEA at both ends of the period, linear in between (fcctl/robot/inner_loop.py says why).
  VectorXd ff_start = VectorXd::Zero(n_), ff_end = VectorXd::Zero(n_);
  if (feedforward_) {
    ff_start = rnea_row(0);
    ff_end = rnea_row(steps_);
  }
  for (int k = 0; k < steps_; ++k) {
    const double ramp = static_cast<double>(k) / steps_;
    const VectorXd ff = ff_start + ramp * (ff_end - ff_start) + tau_contact;
    feedforward_torque_.row(k) = ff.transpose();
    const Eigen::Map<const VectorXd> q_cmd(plan_.data() + 3 * n_ * k, n_);
    const Eigen::Map<const VectorXd> v_cmd(plan_.data() + 3 * n_ * k + n_, n_);
    command_torque_.row(k) =
        (kp_.cwiseProduct(q_cmd) + kd_.cwiseProduct(v_cmd) + ff).transpose();
  }
}

pin::SE3 Robot::tcp_pose(const VectorXd& q) {
  pin::forwardKinematics(arm_, arm_data_, q);
  return arm_data_.oMi[joint_] * T_j_a_;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> Robot::tcp_jacobian_local(const VectorXd& q) {
  J_.setZero();
  pin::computeJointJacobian(arm_, arm_data_, q, joint_, J_);  // local joint frame
  return T_a_j_action_ * J_;
}

VectorXd Robot::rnea_row(int k) {
  const double* row = plan_.data() + 3 * n_ * k;
  return pin::rnea(payload_, payload_data_, Eigen::Map<const VectorXd>(row, n_),
                   Eigen::Map<const VectorXd>(row + n_, n_),
                   Eigen::Map<const VectorXd>(row + 2 * n_, n_));
}

void Robot::fill_plan() {
  Eigen::Map<RowMatrix> plan(plan_.data(), (steps_ + 1) * 3, n_);
  plan.noalias() = basis_ * coeffs_;
}

}  // namespace fcctl
