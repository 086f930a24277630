// The compiled simulation kernels of fcctl: the ground-truth plant (`Plant`, the same physics as
// `fcctl.plant.multibody.PythonEngine`, step for step, with the robot's joint servo, so that one
// call advances a whole interface period) and the numerics of the robot's own controller
// (`Robot`: inverse kinematics, knot tangents, Hermite interpolation and RNEA feed-forward, as
// `fcctl.robot.inner_loop.PythonRobotKernel`), and the §4.1 point-surface detection of the
// controller (`Detector`, as `fcctl.control.detection.PointSurfaceDetector`).
//
// Why compiled: a Python loop around Pinocchio costs about 20 µs per 1 kHz plant step, of which
// the Pinocchio algorithms are about 3 µs; the rest is per-call overhead of numpy on 3- and
// 6-vectors. Here the step runs Pinocchio's C++ algorithms directly (header-only templates,
// compiled into this module, so it does not depend on the ABI of the installed `pin` wheel).
//
// The models are rebuilt from the Python models' joints and inertias (`fcctl.compiled`), so both
// implementations compute on the same multibody systems; the tests compare them step by step
// (tests/plant/test_engines.py, tests/robot/test_robot_kernel.py,
// tests/control/test_detection.py). Keep each pair in step when changing either side.
//
// Conventions as in the Python engine: q, v are the plant model's configuration and velocity
// (arm joints first, then the free-flyer of the sensor deflection ˢT_s'); the sensor wrench is
// τ = −J_δᵀ (K δ + D J_δ ν) with δ = (p, log₃ R), J_δ = diag(R, Jlog₃(R)); contact wrenches act
// at the tcp frame, world-aligned; integration is semi-implicit Euler at h = step / substeps.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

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
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace py = pybind11;
namespace pin = pinocchio;

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Array = py::array_t<double, py::array::c_style>;

namespace {

// --- motion profiles (fcctl/motion.py) ------------------------------------------------------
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

// --- fcctl/plant/profiles.py: ConveyorProfile ------------------------------------------------
struct Conveyor {
  bool enabled = false;
  double start = 0.0, ramp = 0.0, run = 0.0, cycle = 0.0, per_cycle = 0.0;
  bool stop_and_go = false;

  double speed(double t) const {
    double tau = t - start;
    if (tau <= 0.0) return 0.0;
    const double r = ramp;
    if (!stop_and_go) return (r == 0.0 || tau >= r) ? 1.0 : minimum_jerk(tau / r);
    tau = std::fmod(tau, cycle);
    if (tau >= run) return 0.0;
    if (r > 0.0 && tau < r) return minimum_jerk(tau / r);
    if (r > 0.0 && tau > run - r) return minimum_jerk((run - tau) / r);
    return 1.0;
  }

  double distance(double t) const {
    double tau = t - start;
    if (tau <= 0.0) return 0.0;
    const double r = ramp;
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
};

// --- fcctl/plant/profiles.py: SurfaceStep ----------------------------------------------------
struct SurfaceStep {
  bool enabled = false;
  double height = 0.0, start = 0.0, width = 1.0;
  int axis = 0;

  std::pair<double, double> height_and_slope(double u) const {
    const double s = (u - start) / width;
    if (s <= 0.0) return {0.0, 0.0};
    if (s >= 1.0) return {height, 0.0};
    return {height * s * s * (3.0 - 2.0 * s), height * 6.0 * s * (1.0 - s) / width};
  }
};

// --- fcctl/plant/contact.py: ObjectState -----------------------------------------------------
struct ObjectState {
  Matrix3d R, Rt;
  Vector3d origin0;
  double cx = 0.0, cy = 0.0, cz = 0.0;
  Conveyor profile;
  Eigen::Vector4d quaternion;  // (x, y, z, w); the contact frame does not turn
  bool compliant = false;
  double stiffness = 0.0, damping = 0.0, mass = 1.0;
  double x = 0.0, xd = 0.0, time = 0.0;

  Vector3d offset() const {
    const double t = profile.enabled ? profile.distance(time) : time;
    return {cx * t, cy * t, cz * t + x};
  }

  Vector3d offset_velocity() const {
    if (!profile.enabled) return {cx, cy, cz + xd};
    const double s = profile.speed(time);
    return {cx * s, cy * s, cz * s + xd};
  }

  Vector3d position() const { return origin0 + R * offset(); }

  void advance(double normal_force, double h) {
    time += h;
    if (compliant) {
      const double f = normal_force - stiffness * x - damping * xd;
      xd += h * f / mass;
      x += h * xd;
    }
  }

  double energy() const {
    if (!compliant) return 0.0;
    return 0.5 * mass * xd * xd + 0.5 * stiffness * x * x;
  }
};

// --- fcctl/plant/contact.py: Contact ---------------------------------------------------------
enum class Kind { none, point_surface, form_fit, full };

Kind parse_kind(const std::string& name) {
  if (name == "none") return Kind::none;
  if (name == "point_surface") return Kind::point_surface;
  if (name == "form_fit") return Kind::form_fit;
  if (name == "full") return Kind::full;
  throw std::invalid_argument("unknown contact type '" + name + "'");
}

struct Contact {
  Kind kind = Kind::none;
  double k = 0.0, c = 0.0, mu = 0.0, kt = 1.0, ct = 0.0;
  double backlash = 0.0, b2 = 0.0, k_wall = 0.0, hole_depth = 0.0;
  double k_tilt = 0.0, c_tilt = 0.0, face_radius = 0.0;
  SurfaceStep step;
  double anchor[2] = {0.0, 0.0};
  double anchor_torsion = 0.0;
  bool in_contact = false;
  double penetration = 0.0;
  double normal_force = 0.0;
  Vector6d wrench = Vector6d::Zero();

  // Contact wrench on the tool at its tip into `wrench`; true if one acts.
  bool update(const pin::SE3& tip, const pin::Model& model, pin::Data& data,
              pin::FrameIndex frame, const ObjectState& obj) {
    if (kind == Kind::none) return false;
    const Vector3d r = obj.Rt * (tip.translation() - obj.origin0);
    const Vector3d o = obj.offset();
    double rx = r[0] - o[0], ry = r[1] - o[1], pen = r[2] - o[2];
    double slope = 0.0;
    bool along_x = false;
    if (step.enabled) {
      along_x = step.axis == 0;
      const auto hs = step.height_and_slope(along_x ? rx : ry);
      pen += hs.first;
      slope = hs.second;
    }
    penetration = pen;
    const bool wall =
        kind == Kind::form_fit && pen > -hole_depth && rx * rx + ry * ry > b2;
    if (pen <= 0.0 && !wall) {
      anchor[0] = rx;
      anchor[1] = ry;
      in_contact = false;
      return false;
    }
    const pin::Motion vel =
        pin::getFrameVelocity(model, data, frame, pin::LOCAL_WORLD_ALIGNED);
    const Vector3d vo = obj.Rt * vel.linear();
    const Vector3d u = obj.offset_velocity();
    double vx = vo[0] - u[0], vy = vo[1] - u[1], vz = vo[2] - u[2];
    if (slope != 0.0) vz += slope * (along_x ? vx : vy);
    double fx = 0.0, fy = 0.0, fn = 0.0;
    if (pen > 0.0) fn = k * pen + c * vz;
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

  void friction(double rx, double ry, double vx, double vy, double fn, double& fx, double& fy) {
    fx = -kt * (rx - anchor[0]) - ct * vx;
    fy = -kt * (ry - anchor[1]) - ct * vy;
    const double limit = mu * fn;
    const double norm = std::hypot(fx, fy);
    if (norm > limit) {  // slip: the stick point follows so that the spring carries μ f_n
      const double scale = limit / norm;
      fx *= scale;
      fy *= scale;
      anchor[0] = rx + fx / kt;
      anchor[1] = ry + fy / kt;
    }
  }

  void wall_force(double rx, double ry, double vx, double vy, double& wx, double& wy) const {
    const double r = std::hypot(rx, ry);
    const double ux = rx / r, uy = ry / r;
    double f = k_wall * (r - backlash) + c * (vx * ux + vy * uy);
    f = f > 0.0 ? f : 0.0;
    wx = -f * ux;
    wy = -f * uy;
  }

  Vector3d face(const Matrix3d& R_rel, const Vector3d& w_rel, double fn) {
    const Vector3d theta = pin::log3(R_rel);
    Eigen::Vector2d tilt = -k_tilt * theta.head<2>() - c_tilt * w_rel.head<2>();
    const double tilt_limit = fn * face_radius;  // beyond it the face lifts at one edge
    const double norm = std::hypot(tilt[0], tilt[1]);
    if (norm > tilt_limit) tilt *= tilt_limit / norm;
    double torsion = -k_tilt * (theta[2] - anchor_torsion) - c_tilt * w_rel[2];
    const double torsion_limit = mu * fn * face_radius * 2.0 / 3.0;  // uniform pressure disc
    if (std::abs(torsion) > torsion_limit) {
      torsion = std::copysign(torsion_limit, torsion);
      anchor_torsion = theta[2] + torsion / k_tilt;
    }
    return {tilt[0], tilt[1], torsion};
  }

  double energy(const Vector3d& p_tip, const Matrix3d& R_tip, const ObjectState& obj) const {
    if (kind == Kind::none) return 0.0;
    const Vector3d r = obj.Rt * (p_tip - obj.position());
    double rx = r[0], ry = r[1], pen = r[2];
    if (step.enabled) pen += step.height_and_slope(step.axis == 0 ? rx : ry).first;
    double e = 0.0;
    if (pen > 0.0) {
      e += 0.5 * k * pen * pen;
      if (in_contact) {
        const double ux = rx - anchor[0], uy = ry - anchor[1];
        e += 0.5 * kt * (ux * ux + uy * uy);
      }
    }
    if (kind == Kind::form_fit) {
      const double rr = std::hypot(rx, ry);
      if (rr > backlash) e += 0.5 * k_wall * (rr - backlash) * (rr - backlash);
    }
    if (kind == Kind::full && in_contact) {
      const Vector3d theta = pin::log3(obj.Rt * R_tip);
      e += 0.5 * k_tilt * theta.head<2>().squaredNorm();
      e += 0.5 * k_tilt * (theta[2] - anchor_torsion) * (theta[2] - anchor_torsion);
    }
    return e;
  }
};

// --- the model -------------------------------------------------------------------------------
template <typename T>
T item(const py::dict& d, const char* key) {
  if (!d.contains(key)) throw std::invalid_argument(std::string("missing key '") + key + "'");
  return d[key].cast<T>();
}

pin::SE3 se3_from(const Eigen::Matrix4d& H) {
  return pin::SE3(Matrix3d(H.topLeftCorner<3, 3>()), Vector3d(H.topRightCorner<3, 1>()));
}

pin::JointModel joint_model(const std::string& kind, const Vector3d& axis) {
  if (kind == "JointModelRX") return pin::JointModelRX();
  if (kind == "JointModelRY") return pin::JointModelRY();
  if (kind == "JointModelRZ") return pin::JointModelRZ();
  if (kind == "JointModelRevoluteUnaligned") return pin::JointModelRevoluteUnaligned(axis);
  if (kind == "JointModelRUBX") return pin::JointModelRUBX();
  if (kind == "JointModelRUBY") return pin::JointModelRUBY();
  if (kind == "JointModelRUBZ") return pin::JointModelRUBZ();
  if (kind == "JointModelRevoluteUnboundedUnaligned")
    return pin::JointModelRevoluteUnboundedUnaligned(axis);
  if (kind == "JointModelPX") return pin::JointModelPX();
  if (kind == "JointModelPY") return pin::JointModelPY();
  if (kind == "JointModelPZ") return pin::JointModelPZ();
  if (kind == "JointModelPrismaticUnaligned") return pin::JointModelPrismaticUnaligned(axis);
  if (kind == "JointModelFreeFlyer") return pin::JointModelFreeFlyer();
  throw std::invalid_argument("joint type " + kind +
                              " is not supported by the compiled plant engine "
                              "(plant.engine: python supports every Pinocchio joint)");
}

// joints: one dict per joint after the universe: kind, axis, parent, placement (4×4), mass,
// lever (3), inertia (3×3 about the centre of mass), name.
pin::Model build_model(const py::list& joints, const Vector3d& gravity, const VectorXd& armature) {
  pin::Model model;
  for (const auto& handle : joints) {
    const py::dict joint = handle.cast<py::dict>();
    const auto parent = item<pin::JointIndex>(joint, "parent");
    const auto id = model.addJoint(
        parent, joint_model(item<std::string>(joint, "kind"), item<Vector3d>(joint, "axis")),
        se3_from(item<Eigen::Matrix4d>(joint, "placement")), item<std::string>(joint, "name"));
    const pin::Inertia inertia(item<double>(joint, "mass"), item<Vector3d>(joint, "lever"),
                               item<Matrix3d>(joint, "inertia"));
    model.appendBodyToJoint(id, inertia, pin::SE3::Identity());
  }
  if (armature.size() != model.nv)
    throw std::invalid_argument("armature has " + std::to_string(armature.size()) +
                                " values for " + std::to_string(model.nv) + " velocities");
  model.armature = armature;
  model.gravity = pin::Motion(gravity, Vector3d::Zero());
  return model;
}

// A numpy view of `size` doubles at `data` with the given shape, keeping `owner` alive.
py::array view(double* data, std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(double);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = stride;
    stride *= shape[k];
  }
  return py::array(py::dtype::of<double>(), std::move(shape), std::move(strides), data, owner);
}

Eigen::Matrix<double, 7, 1> pose7(const pin::SE3& T) {
  Eigen::Matrix<double, 7, 1> out;
  out.head<3>() = T.translation();
  const Eigen::Quaterniond quat(T.rotation());
  out.tail<4>() = quat.coeffs();  // (x, y, z, w), as pin.SE3ToXYZQUAT
  return out;
}

double* rows(Array& a, py::ssize_t first, py::ssize_t count, py::ssize_t width,
             const char* name) {
  if (a.ndim() != 2 || a.shape(1) != width || first < 0 || first + count > a.shape(0))
    throw std::invalid_argument(std::string("record array ") + name + " has the wrong shape");
  return a.mutable_data() + first * width;
}

}  // namespace

class Plant {
 public:
  Plant(const py::list& joints, const Vector3d& gravity, const VectorXd& armature,
        int tcp_joint, const Eigen::Matrix4d& tcp_placement, int n_arm, const Matrix6d& K,
        const Matrix6d& D, double step, int substeps, bool ideal, const py::dict& contact,
        const py::dict& object)
      : model_(build_model(joints, gravity, armature)),
        tcp_frame_(model_.addFrame(pin::Frame("tcp", static_cast<pin::JointIndex>(tcp_joint), 0,
                                              se3_from(tcp_placement), pin::OP_FRAME))),
        data_(model_),
        n_(n_arm),
        K_(K),
        D_(D),
        h_(step / substeps),
        substeps_(substeps),
        ideal_(ideal) {
    if (n_ + 6 != model_.nv || n_ + 7 != model_.nq)
      throw std::invalid_argument("the last joint must be the sensor's free-flyer");
    q_ = pin::neutral(model_);
    v_ = VectorXd::Zero(model_.nv);
    ff_joint_ = static_cast<pin::JointIndex>(model_.njoints - 1);
    fext_.assign(model_.njoints, pin::Force::Zero());
    tau_ = VectorXd::Zero(model_.nv);
    J_ = pin::Data::Matrix6x::Zero(6, model_.nv);
    Jd_.setZero();
    step_deflection_.setZero();
    tip_pose7_.setZero();
    contact_wrench_world_.setZero();
    q_next_ = q_;
    kp_ = kd_ = ki_ = VectorXd::Zero(n_);

    contact_.kind = parse_kind(item<std::string>(contact, "kind"));
    contact_.k = item<double>(contact, "k");
    contact_.c = item<double>(contact, "c");
    contact_.mu = item<double>(contact, "mu");
    contact_.kt = item<double>(contact, "kt");
    contact_.ct = item<double>(contact, "ct");
    contact_.backlash = item<double>(contact, "backlash");
    contact_.b2 = contact_.backlash * contact_.backlash;
    contact_.k_wall = item<double>(contact, "k_wall");
    contact_.hole_depth = item<double>(contact, "hole_depth");
    contact_.k_tilt = item<double>(contact, "k_tilt");
    contact_.c_tilt = item<double>(contact, "c_tilt");
    contact_.face_radius = item<double>(contact, "face_radius");
    if (!contact["step"].is_none()) {
      const py::dict s = contact["step"].cast<py::dict>();
      contact_.step.enabled = true;
      contact_.step.height = item<double>(s, "height");
      contact_.step.start = item<double>(s, "start");
      contact_.step.width = item<double>(s, "width");
      contact_.step.axis = item<int>(s, "axis");
    }

    object_.R = item<Matrix3d>(object, "R");
    object_.Rt = object_.R.transpose();
    object_.origin0 = item<Vector3d>(object, "origin0");
    const Vector3d c = item<Vector3d>(object, "velocity_object");
    object_.cx = c[0];
    object_.cy = c[1];
    object_.cz = c[2];
    object_.quaternion = item<Eigen::Vector4d>(object, "quaternion");
    if (!object["profile"].is_none()) {
      const py::dict p = object["profile"].cast<py::dict>();
      object_.profile.enabled = true;
      object_.profile.start = item<double>(p, "start");
      object_.profile.ramp = item<double>(p, "ramp");
      object_.profile.stop_and_go = item<bool>(p, "stop_and_go");
      object_.profile.run = item<double>(p, "run");
      object_.profile.cycle = item<double>(p, "cycle");
      object_.profile.per_cycle = item<double>(p, "per_cycle");
    }
    if (!object["stiffness"].is_none()) {
      object_.compliant = true;
      object_.stiffness = item<double>(object, "stiffness");
      object_.damping = item<double>(object, "damping");
      object_.mass = item<double>(object, "mass");
    }
  }

  // --- state, as numpy views of this engine's memory ---------------------------------------
  VectorXd& q() { return q_; }
  VectorXd& v() { return v_; }
  double time() const { return time_; }
  int nq() const { return static_cast<int>(model_.nq); }
  int nv() const { return static_cast<int>(model_.nv); }
  const Vector6d& step_deflection() const { return step_deflection_; }
  const Eigen::Matrix<double, 7, 1>& tip_pose7() const { return tip_pose7_; }
  const Vector6d& contact_wrench_world() const { return contact_wrench_world_; }
  bool in_contact() const { return contact_.in_contact; }
  double normal_force() const { return contact_.normal_force; }
  double penetration() const { return contact_.penetration; }

  Eigen::Matrix<double, 7, 1> object_pose7() const {
    Eigen::Matrix<double, 7, 1> out;
    out.head<3>() = object_.position();
    out.tail<4>() = object_.quaternion;
    return out;
  }

  Vector6d deflection() const {
    const pin::SE3 T = free_flyer();
    Vector6d d;
    d.head<3>() = T.translation();
    d.tail<3>() = pin::log3(T.rotation());
    return d;
  }

  // Divergence check at an interface instant: −1 fine, −2 state not finite, else the first
  // axis (x .. γ) whose deflection at the last step's beginning exceeds `limit`.
  int check(const Vector6d& limit) const {
    if (!std::isfinite(q_.sum() + v_.sum())) return -2;  // NaN and ∞ propagate
    for (int k = 0; k < 6; ++k)
      if (std::abs(step_deflection_[k]) > limit[k]) return k;
    return -1;
  }

  // Ground-truth joint-space quantities for the tests: aba of the rebuilt model.
  VectorXd aba(const VectorXd& q, const VectorXd& v, const VectorXd& tau) {
    return pin::aba(model_, data_, q, v, tau);
  }

  double energy() {
    const double kinetic = pin::computeKineticEnergy(model_, data_, q_, v_);
    const double potential = pin::computePotentialEnergy(model_, data_, q_);
    const Vector6d delta = deflection();
    const double spring = 0.5 * delta.dot(K_ * delta);
    pin::framesForwardKinematics(model_, data_, q_);
    const pin::SE3& tip = data_.oMf[tcp_frame_];
    return kinetic + potential + spring +
           contact_.energy(tip.translation(), tip.rotation(), object_) + object_.energy();
  }

  // --- the servo of the robot, run inside `advance` ----------------------------------------
  void bind_servo(const VectorXd& kp, const VectorXd& kd, const VectorXd& ki, Array integral,
                  double servo_step) {
    if (kp.size() != n_ || kd.size() != n_ || ki.size() != n_ || integral.ndim() != 1 ||
        integral.shape(0) != n_)
      throw std::invalid_argument("servo gains and integral need one value per arm joint");
    kp_ = kp;
    kd_ = kd;
    ki_ = ki;
    integral_array_ = std::move(integral);
    servo_step_ = servo_step;
  }

  // Record arrays (rows = plant steps): written by `advance` at each step's beginning.
  void bind_record(Array joint_position, Array joint_velocity, Array joint_effort,
                   Array deflection, Array tcp_pose, Array contact_wrench, py::object object_pose) {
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

  // One plant step. arm_motion (ideal mode only): rows (q, v, a) of the arm at the step's end.
  void step(const VectorXd& tau_arm, const std::optional<RowMatrix>& arm_motion) {
    if (tau_arm.size() != n_) throw std::invalid_argument("tau_arm needs one value per joint");
    const double* motion = nullptr;
    if (arm_motion) {
      if (arm_motion->rows() != 3 || arm_motion->cols() != n_)
        throw std::invalid_argument("arm_motion has shape (3, n_arm)");
      motion = arm_motion->data();
    }
    for (int k = 0; k < substeps_; ++k) substep(tau_arm.data(), motion, k == 0);
  }

  // `count` servo + plant steps from the beginning of an interface period, recording rows
  // first .. first + count − 1. command_torque (≥ count, n): kp q_cmd + kd q̇_cmd + τ_ff per
  // step; plan (≥ count + 1, 3, n): the interpolated command rows (q, q̇, q̈).
  void advance(py::ssize_t first, py::ssize_t count, const Array& command_torque,
               const Array& plan) {
    if (!recording_) throw std::logic_error("bind_record before advance");
    if (!ideal_ && integral_array_.size() == 0) throw std::logic_error("bind_servo first");
    if (command_torque.ndim() != 2 || command_torque.shape(0) < count ||
        command_torque.shape(1) != n_)
      throw std::invalid_argument("command_torque has shape (steps, n_arm)");
    if (plan.ndim() != 3 || plan.shape(0) < count + 1 || plan.shape(1) != 3 ||
        plan.shape(2) != n_)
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
      if (op != nullptr) Eigen::Map<Eigen::Matrix<double, 7, 1>>(op + 7 * j) = object_pose7();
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
      for (int k = 0; k < substeps_; ++k) substep(tau.data(), motion, k == 0);
      Eigen::Map<VectorXd>(ep + n_ * j, n_) = tau;
      Eigen::Map<Vector6d>(dp + 6 * j) = step_deflection_;
      Eigen::Map<Eigen::Matrix<double, 7, 1>>(tp + 7 * j) = tip_pose7_;
      Eigen::Map<Vector6d>(wp + 6 * j) = contact_wrench_world_;
    }
  }

 private:
  pin::SE3 free_flyer() const {
    const double* x = q_.data() + n_;
    const Eigen::Quaterniond quat(x[6], x[3], x[4], x[5]);
    return pin::SE3(quat.toRotationMatrix(), Vector3d(x[0], x[1], x[2]));
  }

  void substep(const double* tau_arm, const double* arm_motion, bool observe) {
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
    const Vector6d w = K_ * delta + D_ * (Jd_ * v_.tail<6>());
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

  pin::Model model_;
  pin::FrameIndex tcp_frame_;
  pin::Data data_;
  int n_;
  Matrix6d K_, D_;
  double h_;
  int substeps_;
  bool ideal_;
  ObjectState object_;
  Contact contact_;
  VectorXd q_, v_, tau_, q_next_;
  double time_ = 0.0;
  pin::Data::Matrix6x J_;
  pin::JointIndex ff_joint_ = 0;  // the sensor's free-flyer: the tool body
  PINOCCHIO_ALIGNED_STD_VECTOR(pin::Force) fext_;
  Matrix6d Jd_;
  Vector6d step_deflection_, contact_wrench_world_;
  Eigen::Matrix<double, 7, 1> tip_pose7_;
  // servo
  VectorXd kp_, kd_, ki_;
  Array integral_array_;
  double servo_step_ = 0.0;
  // record
  bool recording_ = false, record_object_ = false;
  Array joint_position_, joint_velocity_, joint_effort_, deflection_, tcp_pose_,
      contact_wrench_, object_pose_;
};

// The numerics of the robot's own controller (fcctl/robot/inner_loop.py): what it does at each
// interface tick with the knots of its active segment.
class Robot {
 public:
  // arm: the robot's kinematic model; payload: arm + housing + tool as one rigid body (its
  // nominal dynamic model); joint, T_j_a: the nominal tcp in the last joint's frame.
  Robot(const py::list& arm, const Vector3d& arm_gravity, const py::list& payload,
        const Vector3d& payload_gravity, const VectorXd& payload_armature, int joint,
        const Eigen::Matrix4d& T_j_a, const VectorXd& kp, const VectorXd& kd, bool feedforward,
        double period, double step, int steps, const VectorXd& q0)
      : arm_(build_model(arm, arm_gravity, VectorXd::Zero(static_cast<int>(q0.size())))),
        arm_data_(arm_),
        payload_(build_model(payload, payload_gravity, payload_armature)),
        payload_data_(payload_),
        joint_(static_cast<pin::JointIndex>(joint)),
        T_j_a_(se3_from(T_j_a)),
        T_a_j_action_(T_j_a_.inverse().toActionMatrix()),
        kp_(kp),
        kd_(kd),
        feedforward_(feedforward),
        period_(period),
        steps_(steps),
        n_(static_cast<int>(q0.size())) {
    if (arm_.nq != n_ || arm_.nv != n_ || payload_.nv != n_)
      throw std::invalid_argument("the arm models must have one coordinate per joint");
    if (kp.size() != n_ || kd.size() != n_)
      throw std::invalid_argument("servo gains need one value per joint");
    J_ = pin::Data::Matrix6x::Zero(6, n_);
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

  // Views of the plan of the current interface period.
  RowMatrix& coeffs() { return coeffs_; }
  double* plan_data() { return plan_.data(); }
  RowMatrix& feedforward() { return feedforward_torque_; }
  RowMatrix& command_torque() { return command_torque_; }
  int steps() const { return steps_; }
  int n() const { return n_; }

  // ArmKinematics.inverse: damped least squares on the tcp-local error.
  std::pair<bool, VectorXd> inverse(const Eigen::Matrix4d& target, const VectorXd& q_seed,
                                    double tol, int max_iter) {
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

  // Joint velocity at knot `at` along the segment: the central difference of the Cartesian
  // knots before, at, after (before = at at the first knot) over `span`, through the local
  // tcp Jacobian at q_i.
  VectorXd knot_velocity(const VectorXd& q_i, const Eigen::Matrix4d& before,
                         const Eigen::Matrix4d& at, const Eigen::Matrix4d& after, double span,
                         bool first) {
    if (n_ != 6) throw std::invalid_argument("knot velocities need a 6-joint arm");
    const pin::SE3 B = se3_from(before), A = se3_from(at), C = se3_from(after);
    Vector6d twist = pin::log6(A.actInv(C)).toVector();
    if (!first) twist += pin::log6(B.actInv(A)).toVector();
    const Eigen::Matrix<double, 6, Eigen::Dynamic> J_a = tcp_jacobian_local(q_i);
    return Matrix6d(J_a).partialPivLu().solve(twist / span);
  }

  // Plan the next period from the command at s after the last plan to the knot target.
  void replan(double s, const VectorXd& target, const VectorXd& v_target,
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

 private:
  pin::SE3 tcp_pose(const VectorXd& q) {
    pin::forwardKinematics(arm_, arm_data_, q);
    return arm_data_.oMi[joint_] * T_j_a_;
  }

  Eigen::Matrix<double, 6, Eigen::Dynamic> tcp_jacobian_local(const VectorXd& q) {
    J_.setZero();
    pin::computeJointJacobian(arm_, arm_data_, q, joint_, J_);  // local joint frame
    return T_a_j_action_ * J_;
  }

  VectorXd rnea_row(int k) {
    const double* row = plan_.data() + 3 * n_ * k;
    return pin::rnea(payload_, payload_data_, Eigen::Map<const VectorXd>(row, n_),
                     Eigen::Map<const VectorXd>(row + n_, n_),
                     Eigen::Map<const VectorXd>(row + 2 * n_, n_));
  }

  void fill_plan() {
    Eigen::Map<RowMatrix> plan(plan_.data(), (steps_ + 1) * 3, n_);
    plan.noalias() = basis_ * coeffs_;
  }

  pin::Model arm_;
  pin::Data arm_data_;
  pin::Model payload_;
  pin::Data payload_data_;
  pin::JointIndex joint_;
  pin::SE3 T_j_a_;
  Matrix6d T_a_j_action_;
  VectorXd kp_, kd_;
  bool feedforward_;
  double period_;
  int steps_, n_;
  pin::Data::Matrix6x J_;
  RowMatrix coeffs_, basis_, feedforward_torque_, command_torque_;
  VectorXd plan_;  // (steps + 1, 3, n), row-major
};

// --- §4.1 point-surface detection (fcctl/control/detection.py) ------------------------------

// As `PointSurfaceDetector.update`, operation for operation (scalars in the same order, so that
// both give the same numbers to the last bit where the compiler keeps IEEE semantics): the
// controller runs it every cycle of contact, and in Python its scalar arithmetic was a tenth of
// a whole simulation. See the Python class for the meaning of each step.
class Detector {
 public:
  Detector(const Matrix3d& G, const Vector3d& threshold, double torque_gain, double phi1,
           double initial_std, double process_variance, double measurement_variance,
           bool orientation_check, double uncertain_low, double uncertain_high,
           double deviation_low, double deviation_high)
      : G_(G),
        threshold_(threshold),
        torque_gain_(torque_gain),
        phi1_(phi1),
        p_(initial_std * initial_std),
        q_(process_variance),
        r_(measurement_variance),
        orientation_check_(orientation_check),
        uncertain_{uncertain_low, uncertain_high},
        deviation_{deviation_low, deviation_high} {
    filtered_.setZero();
    x_.setZero();
  }

  // (δ, condition 1, condition 2, φ0, |ᵃφ_a' − φ0|, surface estimate, its σ)
  py::tuple update(const Vector6d& wrench, const Vector3d& translation, const Vector3d& rotation,
                   const Vector3d& reference) {
    Vector3d phi0;
    for (int i = 0; i < 3; ++i)
      phi0[i] = G_(i, 0) * translation[0] + G_(i, 1) * translation[1] + G_(i, 2) * translation[2];
    const double ex = rotation[0] - phi0[0], ey = rotation[1] - phi0[1],
                 ez = rotation[2] - phi0[2];
    const double error = std::sqrt(ex * ex + ey * ey + ez * ez);
    double torque_ratio = 0.0, change = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double m = wrench[3 + i];
      filtered_[i] = filtered_[i] + torque_gain_ * (m - filtered_[i]);
      const double ratio = std::abs(filtered_[i]) / threshold_[i];
      const double previous = has_last_ ? last_[i] : m;
      const double step = std::abs(m - previous) / threshold_[i];
      if (i == 0 || ratio > torque_ratio) torque_ratio = ratio;
      if (i == 0 || step > change) change = step;
      last_[i] = m;
    }
    has_last_ = true;
    const double no_torque = 1.0 - ramp(torque_ratio, 1.0, 2.0);
    const double condition_torque = error < phi1_ ? no_torque : 0.0;
    const double quasi_static = 1.0 - ramp(change, 0.5, 1.0);
    p_ += q_;
    const double full_contact = ramp(torque_ratio, 2.0, 4.0) * quasi_static;
    if (full_contact > 0.0) {
      const double gain = p_ / (p_ + r_ / full_contact);
      for (int i = 0; i < 3; ++i) x_[i] = x_[i] + gain * (reference[i] - x_[i]);
      p_ *= 1.0 - gain;
    }
    const double std_dev = std::sqrt(p_);
    double deviation = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double d = std::abs(x_[i] - reference[i]);
      if (i == 0 || d > deviation) deviation = d;
    }
    double condition_orientation = 1.0;
    if (orientation_check_)
      condition_orientation = std::max(ramp(std_dev, uncertain_[0], uncertain_[1]),
                                       ramp(deviation, deviation_[0], deviation_[1]));
    return py::make_tuple(condition_torque * condition_orientation, condition_torque,
                          condition_orientation, phi0, error, x_, std_dev);
  }

 private:
  static double ramp(double value, double low, double high) {
    return std::min(1.0, std::max(0.0, (value - low) / (high - low)));
  }

  Matrix3d G_;
  Vector3d threshold_;
  double torque_gain_, phi1_, p_, q_, r_;
  bool orientation_check_;
  double uncertain_[2], deviation_[2];
  Vector3d filtered_, x_, last_ = Vector3d::Zero();
  bool has_last_ = false;
};

PYBIND11_MODULE(_sim, m) {
  m.doc() = "Compiled simulation kernels of fcctl: plant and robot (see fcctl/_sim.cpp).";
  py::class_<Plant>(m, "Plant")
      .def(py::init<const py::list&, const Vector3d&, const VectorXd&, int,
                    const Eigen::Matrix4d&, int, const Matrix6d&, const Matrix6d&, double, int,
                    bool, const py::dict&, const py::dict&>(),
           py::arg("joints"), py::arg("gravity"), py::arg("armature"), py::arg("tcp_joint"),
           py::arg("tcp_placement"), py::arg("n_arm"), py::arg("K"), py::arg("D"),
           py::arg("step"), py::arg("substeps"), py::arg("ideal"), py::arg("contact"),
           py::arg("object"))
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
      .def("bind_servo", &Plant::bind_servo, py::arg("kp"), py::arg("kd"), py::arg("ki"),
           py::arg("integral").noconvert(), py::arg("servo_step"))
      .def("bind_record", &Plant::bind_record, py::arg("joint_position").noconvert(),
           py::arg("joint_velocity").noconvert(), py::arg("joint_effort").noconvert(),
           py::arg("deflection").noconvert(), py::arg("tcp_pose").noconvert(),
           py::arg("contact_wrench").noconvert(), py::arg("object_pose"))
      .def("step", &Plant::step, py::arg("tau_arm"), py::arg("arm_motion") = py::none())
      .def("advance", &Plant::advance, py::arg("first"), py::arg("count"),
           py::arg("command_torque"), py::arg("plan"));

  py::class_<Robot>(m, "Robot")
      .def(py::init<const py::list&, const Vector3d&, const py::list&, const Vector3d&,
                    const VectorXd&, int, const Eigen::Matrix4d&, const VectorXd&,
                    const VectorXd&, bool, double, double, int, const VectorXd&>(),
           py::arg("arm"), py::arg("arm_gravity"), py::arg("payload"),
           py::arg("payload_gravity"), py::arg("payload_armature"), py::arg("joint"),
           py::arg("T_j_a"), py::arg("kp"), py::arg("kd"), py::arg("feedforward"),
           py::arg("period"), py::arg("step"), py::arg("steps"), py::arg("q0"))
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
                               return view(r.plan_data(), {r.steps() + 1, 3, r.n()}, self);
                             })
      .def("inverse", &Robot::inverse, py::arg("target"), py::arg("q_seed"), py::arg("tol"),
           py::arg("max_iter"))
      .def("knot_velocity", &Robot::knot_velocity, py::arg("q_i"), py::arg("before"),
           py::arg("at"), py::arg("after"), py::arg("span"), py::arg("first"))
      .def("replan", &Robot::replan, py::arg("s"), py::arg("target"), py::arg("v_target"),
           py::arg("tau_contact"));

  py::class_<Detector>(m, "Detector")
      .def(py::init<const Matrix3d&, const Vector3d&, double, double, double, double, double,
                    bool, double, double, double, double>(),
           py::arg("G"), py::arg("threshold"), py::arg("torque_gain"), py::arg("phi1"),
           py::arg("initial_std"), py::arg("process_variance"), py::arg("measurement_variance"),
           py::arg("orientation_check"), py::arg("uncertain_low"), py::arg("uncertain_high"),
           py::arg("deviation_low"), py::arg("deviation_high"))
      .def("update", &Detector::update, py::arg("wrench"), py::arg("translation"),
           py::arg("rotation"), py::arg("reference"));
}
