// The ground-truth plant: see plant.hpp.
//
// Why compiled: a Python loop around Pinocchio costs about 20 µs per 1 kHz plant step, of which
// the Pinocchio algorithms are about 3 µs; the rest is per-call overhead of numpy on 3- and
// 6-vectors. Here the step runs Pinocchio's C++ algorithms directly (header-only templates,
// compiled into this module, so it does not depend on the ABI of the installed `pin` wheel).
#include "plant.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fcctl {

namespace {

// fcctl/motion.py
double minimum_jerk(double s) {
  if (s <= 0.0) return 0.0;
  if (s >= 1.0) return 1.0;
  if (s > 0.5) {  // f(s) = 1 − f(1 − s): evaluated this way it cannot round beyond 1
    const double u = 1.0 - s;
    return 1.0 - u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
  }
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

double minimum_jerk_integral(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return u - 0.5;
  return u * u * u * u * (2.5 + u * (-3.0 + u));
}

Contact::Kind parse_kind(const std::string& name) {
  if (name == "none") return Contact::Kind::none;
  if (name == "point_surface") return Contact::Kind::point_surface;
  if (name == "form_fit") return Contact::Kind::form_fit;
  if (name == "full") return Contact::Kind::full;
  throw std::invalid_argument("unknown contact type '" + name + "'");
}

double* rows(Array& a, py::ssize_t first, py::ssize_t count, py::ssize_t width,
             const char* name) {
  if (a.ndim() != 2 || a.shape(1) != width || first < 0 || first + count > a.shape(0))
    throw std::invalid_argument(std::string("record array ") + name + " has the wrong shape");
  return a.mutable_data() + first * width;
}

template <typename T>
T read_section(py::handle section) {
  T out;
  config::read(section, out);
  return out;
}

}  // namespace

// --- ConveyorProfile -------------------------------------------------------------------------
ConveyorProfile::ConveyorProfile(const config::Conveyor& config)
    : cfg(config),
      stop_and_go(config.profile == "stop_and_go"),
      cycle(config.run_duration + config.stop_duration),
      per_cycle(config.run_duration - config.ramp_duration) {}

double ConveyorProfile::speed(double t) const {
  double tau = t - cfg.start;
  if (tau <= 0.0) return 0.0;
  const double r = cfg.ramp_duration, run = cfg.run_duration;
  if (!stop_and_go) return (r == 0.0 || tau >= r) ? 1.0 : minimum_jerk(tau / r);
  tau = std::fmod(tau, cycle);
  if (tau >= run) return 0.0;
  if (r > 0.0 && tau < r) return minimum_jerk(tau / r);
  if (r > 0.0 && tau > run - r) return minimum_jerk((run - tau) / r);
  return 1.0;
}

double ConveyorProfile::distance(double t) const {
  double tau = t - cfg.start;
  if (tau <= 0.0) return 0.0;
  const double r = cfg.ramp_duration, run = cfg.run_duration;
  if (!stop_and_go)
    return (r == 0.0 || tau >= r) ? tau - 0.5 * r : r * minimum_jerk_integral(tau / r);
  // Python's divmod: floor division and a remainder of the divisor's sign (here ≥ 0).
  const double cycles = std::floor(tau / cycle);
  tau = tau - cycles * cycle;
  const double covered = cycles * per_cycle;
  if (tau >= run) return covered + per_cycle;
  if (r > 0.0 && tau < r) return covered + r * minimum_jerk_integral(tau / r);
  if (r > 0.0 && tau > run - r)
    return covered + per_cycle - r * minimum_jerk_integral((run - tau) / r);
  return covered + 0.5 * r + (tau - r);
}

// --- SurfaceStep -----------------------------------------------------------------------------
SurfaceStep::SurfaceStep(const config::SurfaceStep& config)
    : cfg(config), axis(config.axis == "x" ? 0 : 1) {}

std::pair<double, double> SurfaceStep::height_and_slope(double u) const {
  const double s = (u - cfg.position) / cfg.width;
  if (s <= 0.0) return {0.0, 0.0};
  if (s >= 1.0) return {cfg.height, 0.0};
  return {cfg.height * s * s * (3.0 - 2.0 * s), cfg.height * 6.0 * s * (1.0 - s) / cfg.width};
}

// --- ObjectState -----------------------------------------------------------------------------
ObjectState::ObjectState(const config::Object& config, const config::ObjectFrame& frame)
    : cfg(config),
      R(frame.R),
      Rt(frame.R.transpose()),
      origin0(frame.origin0),
      cx(frame.cx),
      cy(frame.cy),
      cz(frame.cz),
      quaternion(frame.quaternion) {
  if (cfg.conveyor) profile.emplace(*cfg.conveyor);
}

Vector3d ObjectState::offset() const {
  const double t = profile ? profile->distance(time) : time;
  return {cx * t, cy * t, cz * t + x};
}

Vector3d ObjectState::offset_velocity() const {
  if (!profile) return {cx, cy, cz + xd};
  const double s = profile->speed(time);
  return {cx * s, cy * s, cz * s + xd};
}

void ObjectState::advance(double normal_force, double h) {
  time += h;
  if (cfg.stiffness) {
    const double f = normal_force - *cfg.stiffness * x - cfg.damping * xd;
    xd += h * f / cfg.mass;
    x += h * xd;
  }
}

double ObjectState::energy() const {
  if (!cfg.stiffness) return 0.0;
  return 0.5 * cfg.mass * xd * xd + 0.5 * *cfg.stiffness * x * x;
}

// --- Contact ---------------------------------------------------------------------------------
Contact::Contact(const config::Contact& config)
    : cfg(config), kind(parse_kind(config.type)), b2(config.backlash * config.backlash) {
  if (cfg.surface_step) step.emplace(*cfg.surface_step);
}

bool Contact::update(const pin::SE3& tip, const Model& model, Data& data,
                     pin::FrameIndex frame, const ObjectState& obj) {
  if (kind == Kind::none) return false;
  const Vector3d r = obj.Rt * (tip.translation() - obj.origin0);
  const Vector3d o = obj.offset();
  double rx = r[0] - o[0], ry = r[1] - o[1], pen = r[2] - o[2];
  double slope = 0.0;
  bool along_x = false;
  if (step) {
    along_x = step->axis == 0;
    const auto hs = step->height_and_slope(along_x ? rx : ry);
    pen += hs.first;
    slope = hs.second;
  }
  penetration = pen;
  const bool wall = kind == Kind::form_fit && pen > -cfg.hole_depth && rx * rx + ry * ry > b2;
  if (pen <= 0.0 && !wall) {
    anchor[0] = rx;
    anchor[1] = ry;
    in_contact = false;
    return false;
  }
  const pin::Motion vel = pin::getFrameVelocity(model, data, frame, pin::LOCAL_WORLD_ALIGNED);
  const Vector3d vo = obj.Rt * vel.linear();
  const Vector3d u = obj.offset_velocity();
  double vx = vo[0] - u[0], vy = vo[1] - u[1], vz = vo[2] - u[2];
  if (slope != 0.0) vz += slope * (along_x ? vx : vy);
  double fx = 0.0, fy = 0.0, fn = 0.0;
  if (pen > 0.0) fn = cfg.stiffness * pen + cfg.damping * vz;
  if (fn > 0.0) {
    friction(rx, ry, vx, vy, fn, fx, fy);
    if (slope != 0.0) {
      if (along_x)
        fx -= fn * slope;
      else
        fy -= fn * slope;
    }
    in_contact = true;
  } else {
    fn = 0.0;
    anchor[0] = rx;
    anchor[1] = ry;
    in_contact = false;
  }
  if (wall) {
    double wx, wy;
    wall_force(rx, ry, vx, vy, wx, wy);
    fx += wx;
    fy += wy;
  }
  Vector3d torque = Vector3d::Zero();
  if (kind == Kind::full) {
    const Matrix3d R_rel = obj.Rt * tip.rotation();
    if (fn > 0.0)
      torque = obj.R * face(R_rel, obj.Rt * vel.angular(), fn);
    else
      anchor_torsion = pin::log3(R_rel)[2];
  }
  if (fn == 0.0 && fx == 0.0 && fy == 0.0) return false;
  normal_force = fn;
  wrench.head<3>() = obj.R * Vector3d(fx, fy, -fn);
  wrench.tail<3>() = torque;
  return true;
}

void Contact::friction(double rx, double ry, double vx, double vy, double fn, double& fx,
                       double& fy) {
  const config::Friction& f = cfg.friction;
  fx = -f.stick_stiffness * (rx - anchor[0]) - f.stick_damping * vx;
  fy = -f.stick_stiffness * (ry - anchor[1]) - f.stick_damping * vy;
  const double limit = f.coefficient * fn;
  const double norm = std::hypot(fx, fy);
  if (norm > limit) {  // slip: the stick point follows so that the spring carries μ f_n
    const double scale = limit / norm;
    fx *= scale;
    fy *= scale;
    anchor[0] = rx + fx / f.stick_stiffness;
    anchor[1] = ry + fy / f.stick_stiffness;
  }
}

void Contact::wall_force(double rx, double ry, double vx, double vy, double& wx,
                         double& wy) const {
  const double r = std::hypot(rx, ry);
  const double ux = rx / r, uy = ry / r;
  double f = cfg.lateral_stiffness * (r - cfg.backlash) + cfg.damping * (vx * ux + vy * uy);
  f = f > 0.0 ? f : 0.0;
  wx = -f * ux;
  wy = -f * uy;
}

Vector3d Contact::face(const Matrix3d& R_rel, const Vector3d& w_rel, double fn) {
  const double k_tilt = cfg.tilt_stiffness, c_tilt = cfg.tilt_damping;
  const Vector3d theta = pin::log3(R_rel);
  Eigen::Vector2d tilt = -k_tilt * theta.head<2>() - c_tilt * w_rel.head<2>();
  const double tilt_limit = fn * cfg.face_radius;  // beyond it the face lifts at one edge
  const double norm = std::hypot(tilt[0], tilt[1]);
  if (norm > tilt_limit) tilt *= tilt_limit / norm;
  double torsion = -k_tilt * (theta[2] - anchor_torsion) - c_tilt * w_rel[2];
  // uniform pressure disc
  const double torsion_limit = cfg.friction.coefficient * fn * cfg.face_radius * 2.0 / 3.0;
  if (std::abs(torsion) > torsion_limit) {
    torsion = std::copysign(torsion_limit, torsion);
    anchor_torsion = theta[2] + torsion / k_tilt;
  }
  return {tilt[0], tilt[1], torsion};
}

double Contact::energy(const Vector3d& p_tip, const Matrix3d& R_tip,
                       const ObjectState& obj) const {
  if (kind == Kind::none) return 0.0;
  const Vector3d r = obj.Rt * (p_tip - obj.position());
  double rx = r[0], ry = r[1], pen = r[2];
  if (step) pen += step->height_and_slope(step->axis == 0 ? rx : ry).first;
  double e = 0.0;
  if (pen > 0.0) {
    e += 0.5 * cfg.stiffness * pen * pen;
    if (in_contact) {
      const double ux = rx - anchor[0], uy = ry - anchor[1];
      e += 0.5 * cfg.friction.stick_stiffness * (ux * ux + uy * uy);
    }
  }
  if (kind == Kind::form_fit) {
    const double rr = std::hypot(rx, ry);
    if (rr > cfg.backlash)
      e += 0.5 * cfg.lateral_stiffness * (rr - cfg.backlash) * (rr - cfg.backlash);
  }
  if (kind == Kind::full && in_contact) {
    const Vector3d theta = pin::log3(obj.Rt * R_tip);
    e += 0.5 * cfg.tilt_stiffness * theta.head<2>().squaredNorm();
    e += 0.5 * cfg.tilt_stiffness * (theta[2] - anchor_torsion) * (theta[2] - anchor_torsion);
  }
  return e;
}

// --- Plant -----------------------------------------------------------------------------------
Plant::Plant(const py::list& joints, const Vector3d& gravity, const VectorXd& armature,
             int tcp_joint, const Eigen::Matrix4d& tcp_placement, int n_arm, const Matrix6d& K,
             const Matrix6d& D, py::handle plant, bool ideal, py::handle contact,
             py::handle object_frame, const Vector6d& prestress)
    : model_(build_model(joints, gravity, armature)),
      tcp_frame_(model_.addFrame(pin::Frame("tcp", static_cast<pin::JointIndex>(tcp_joint), 0,
                                            se3_from(tcp_placement), pin::OP_FRAME))),
      data_(model_),
      n_(n_arm),
      K_(K),
      D_(D),
      prestress_(prestress),
      cfg_(read_section<config::Plant>(plant)),
      h_(cfg_.step / cfg_.substeps),
      ideal_(ideal),
      object_(read_section<config::Contact>(contact).object,
              read_section<config::ObjectFrame>(object_frame)),
      contact_(read_section<config::Contact>(contact)) {
  if (n_ + 6 != model_.nv || n_ + 7 != model_.nq)
    throw std::invalid_argument("the last joint must be the sensor's free-flyer");
  q_ = pin::neutral(model_);
  v_ = VectorXd::Zero(model_.nv);
  ff_joint_ = static_cast<pin::JointIndex>(model_.njoints - 1);
  fext_.assign(model_.njoints, pin::Force::Zero());
  tau_ = VectorXd::Zero(model_.nv);
  J_ = Data::Matrix6x::Zero(6, model_.nv);
  Jd_.setZero();
  step_deflection_.setZero();
  tip_pose7_.setZero();
  contact_wrench_world_.setZero();
  q_next_ = q_;
  kp_ = kd_ = ki_ = VectorXd::Zero(n_);
}

Vector7d Plant::object_pose7() const {
  Vector7d out;
  out.head<3>() = object_.position();
  out.tail<4>() = object_.quaternion;
  return out;
}

Vector6d Plant::deflection() const {
  const pin::SE3 T = free_flyer();
  Vector6d d;
  d.head<3>() = T.translation();
  d.tail<3>() = pin::log3(T.rotation());
  return d;
}

int Plant::check(const Vector6d& limit) const {
  if (!std::isfinite(q_.sum() + v_.sum())) return -2;  // NaN and ∞ propagate
  for (int k = 0; k < 6; ++k)
    if (std::abs(step_deflection_[k]) > limit[k]) return k;
  return -1;
}

VectorXd Plant::aba(const VectorXd& q, const VectorXd& v, const VectorXd& tau) {
  return pin::aba(model_, data_, q, v, tau);
}

double Plant::energy() {
  const double kinetic = pin::computeKineticEnergy(model_, data_, q_, v_);
  const double potential = pin::computePotentialEnergy(model_, data_, q_);
  const Vector6d delta = deflection();
  const double spring = 0.5 * delta.dot(K_ * delta) - prestress_.dot(delta);
  pin::framesForwardKinematics(model_, data_, q_);
  const pin::SE3& tip = data_.oMf[tcp_frame_];
  return kinetic + potential + spring +
         contact_.energy(tip.translation(), tip.rotation(), object_) + object_.energy();
}

void Plant::bind_servo(py::handle servo) {
  const auto kp = servo.attr("kp").cast<VectorXd>();
  const auto kd = servo.attr("kd").cast<VectorXd>();
  const auto ki = servo.attr("ki").cast<VectorXd>();
  const py::object integral = servo.attr("integral");
  if (!py::isinstance<Array>(integral))  // no silent copy: the integral is updated in place
    throw std::invalid_argument("the servo's integral must be a C-contiguous float64 array");
  Array integral_array = py::reinterpret_borrow<Array>(integral);
  if (kp.size() != n_ || kd.size() != n_ || ki.size() != n_ || integral_array.ndim() != 1 ||
      integral_array.shape(0) != n_)
    throw std::invalid_argument("servo gains and integral need one value per arm joint");
  kp_ = kp;
  kd_ = kd;
  ki_ = ki;
  integral_array_ = std::move(integral_array);
  servo_step_ = servo.attr("step").cast<double>();
}

void Plant::bind_record(Array joint_position, Array joint_velocity, Array joint_effort,
                        Array deflection, Array tcp_pose, Array contact_wrench,
                        py::object object_pose) {
  joint_position_ = std::move(joint_position);
  joint_velocity_ = std::move(joint_velocity);
  joint_effort_ = std::move(joint_effort);
  deflection_ = std::move(deflection);
  tcp_pose_ = std::move(tcp_pose);
  contact_wrench_ = std::move(contact_wrench);
  record_object_ = !object_pose.is_none();
  if (record_object_) {
    if (!py::isinstance<Array>(object_pose))  // no silent copy: the writes must land
      throw std::invalid_argument("object_pose must be a C-contiguous float64 array");
    object_pose_ = py::reinterpret_borrow<Array>(object_pose);
  }
  recording_ = true;
}

void Plant::step(const VectorXd& tau_arm, const std::optional<RowMatrix>& arm_motion) {
  if (tau_arm.size() != n_) throw std::invalid_argument("tau_arm needs one value per joint");
  const double* motion = nullptr;
  if (arm_motion) {
    if (arm_motion->rows() != 3 || arm_motion->cols() != n_)
      throw std::invalid_argument("arm_motion has shape (3, n_arm)");
    motion = arm_motion->data();
  }
  for (int k = 0; k < cfg_.substeps; ++k) substep(tau_arm.data(), motion, k == 0);
}

void Plant::advance(py::ssize_t first, py::ssize_t count, const Array& command_torque,
                    const Array& plan) {
  if (!recording_) throw std::logic_error("bind_record before advance");
  if (!ideal_ && integral_array_.size() == 0) throw std::logic_error("bind_servo first");
  if (command_torque.ndim() != 2 || command_torque.shape(0) < count ||
      command_torque.shape(1) != n_)
    throw std::invalid_argument("command_torque has shape (steps, n_arm)");
  if (plan.ndim() != 3 || plan.shape(0) < count + 1 || plan.shape(1) != 3 || plan.shape(2) != n_)
    throw std::invalid_argument("plan has shape (steps + 1, 3, n_arm)");
  double* qp = rows(joint_position_, first, count, n_, "joint_position");
  double* vp = rows(joint_velocity_, first, count, n_, "joint_velocity");
  double* ep = rows(joint_effort_, first, count, n_, "joint_effort");
  double* dp = rows(deflection_, first, count, 6, "deflection");
  double* tp = rows(tcp_pose_, first, count, 7, "tcp_pose");
  double* wp = rows(contact_wrench_, first, count, 6, "contact_wrench");
  double* op = record_object_ ? rows(object_pose_, first, count, 7, "object_pose") : nullptr;
  const double* cmd = command_torque.data();
  const double* pl = plan.data();
  double* integral = ideal_ ? nullptr : integral_array_.mutable_data();
  const py::ssize_t plan_row = 3 * n_;
  VectorXd tau(n_);
  py::gil_scoped_release release;
  for (py::ssize_t j = 0; j < count; ++j) {
    if (op != nullptr) Eigen::Map<Vector7d>(op + 7 * j) = object_pose7();
    Eigen::Map<VectorXd>(qp + n_ * j, n_) = q_.head(n_);
    Eigen::Map<VectorXd>(vp + n_ * j, n_) = v_.head(n_);
    const double* motion = nullptr;
    if (ideal_) {
      tau.setZero();
      motion = pl + (j + 1) * plan_row;
    } else {  // fcctl.robot.inner_loop.JointServo.torque
      const double* q_cmd = pl + j * plan_row;
      for (int a = 0; a < n_; ++a) {
        integral[a] += servo_step_ * (q_cmd[a] - q_[a]);
        tau[a] = cmd[j * n_ + a] - kp_[a] * q_[a] - kd_[a] * v_[a] + ki_[a] * integral[a];
      }
    }
    for (int k = 0; k < cfg_.substeps; ++k) substep(tau.data(), motion, k == 0);
    Eigen::Map<VectorXd>(ep + n_ * j, n_) = tau;
    Eigen::Map<Vector6d>(dp + 6 * j) = step_deflection_;
    Eigen::Map<Vector7d>(tp + 7 * j) = tip_pose7_;
    Eigen::Map<Vector6d>(wp + 6 * j) = contact_wrench_world_;
  }
}

pin::SE3 Plant::free_flyer() const {
  const double* x = q_.data() + n_;
  const Eigen::Quaterniond quat(x[6], x[3], x[4], x[5]);
  return pin::SE3(quat.toRotationMatrix(), Vector3d(x[0], x[1], x[2]));
}

void Plant::substep(const double* tau_arm, const double* arm_motion, bool observe) {
  const int n = n_;
  tau_.head(n) = Eigen::Map<const VectorXd>(tau_arm, n);
  // Sensor spring-damper on the free-flyer coordinates: τ = −J_δᵀ (K δ + D J_δ ν).
  const pin::SE3 T = free_flyer();
  const Matrix3d& R = T.rotation();
  Jd_.topLeftCorner<3, 3>() = R;
  Matrix3d Jlog;
  pin::Jlog3(R, Jlog);
  Jd_.bottomRightCorner<3, 3>() = Jlog;
  Vector6d delta;
  delta.head<3>() = T.translation();
  delta.tail<3>() = pin::log3(R);
  const Vector6d w = K_ * delta + D_ * (Jd_ * v_.tail<6>()) - prestress_;
  tau_.tail<6>() = -(Jd_.transpose() * w);
  // Contact at the tip.
  pin::forwardKinematics(model_, data_, q_, v_);
  const pin::SE3& tip = pin::updateFramePlacement(model_, data_, tcp_frame_);
  const bool touching = contact_.update(tip, model_, data_, tcp_frame_, object_);
  if (observe) {  // ground truth at the beginning of the step, for the record
    step_deflection_ = delta;
    tip_pose7_ = pose7(tip);
    contact_wrench_world_ = touching ? contact_.wrench : Vector6d::Zero();
  }
  if (arm_motion == nullptr) {
    // The contact wrench enters the dynamics as an external force on the tool body, in its
    // joint's frame (what τ += Jᵀ w does in the Python engine, without the Jacobian).
    auto& f_tool = fext_[ff_joint_];
    if (touching) {
      const Vector3d f = contact_.wrench.head<3>();
      const Vector3d m = contact_.wrench.tail<3>() + tip.translation().cross(f);
      f_tool = data_.oMi[ff_joint_].actInv(pin::Force(f, m));  // at the world origin → local
    } else {
      f_tool.setZero();
    }
    pin::aba(model_, data_, q_, v_, tau_, fext_);
    v_ += h_ * data_.ddq;
  } else {
    if (touching) {
      J_.setZero();
      pin::computeFrameJacobian(model_, data_, q_, tcp_frame_, pin::LOCAL_WORLD_ALIGNED, J_);
      tau_ += J_.transpose() * contact_.wrench;
    }
    const Eigen::Map<const VectorXd> v_arm(arm_motion + n, n);
    const Eigen::Map<const VectorXd> a_arm(arm_motion + 2 * n, n);
    pin::crba(model_, data_, q_);  // fills the upper triangle only
    const VectorXd nle = pin::nonLinearEffects(model_, data_, q_, v_);
    const Matrix6d M_ff = data_.M.bottomRightCorner<6, 6>().selfadjointView<Eigen::Upper>();
    const Vector6d rhs =
        tau_.tail<6>() - nle.tail<6>() - data_.M.topRightCorner(n, 6).transpose() * a_arm;
    const Vector6d a_ff = M_ff.partialPivLu().solve(rhs);
    v_.head(n) = v_arm;
    v_.tail<6>() += h_ * a_ff;
  }
  pin::integrate(model_, q_, v_ * h_, q_next_);
  if (arm_motion != nullptr) q_next_.head(n) = Eigen::Map<const VectorXd>(arm_motion, n);
  q_ = q_next_;
  object_.advance(touching ? contact_.normal_force : 0.0, h_);
  time_ += h_;
}

}  // namespace fcctl
