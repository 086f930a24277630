// The ground-truth plant (`Plant`): the same physics as `fcctl.plant.multibody.PythonEngine`,
// step for step, with the robot's joint servo, so that one call advances a whole interface
// period. Contact, object motion and the conveyor's and surface step's shapes are those of
// fcctl/plant/contact.py and fcctl/plant/profiles.py; tests/plant/test_engines.py compares
// both implementations step by step. Keep each pair in step when changing either side.
//
// Conventions as in the Python engine: q, v are the plant model's configuration and velocity
// (arm joints first, then the free-flyer of the sensor deflection ˢT_s'); the sensor wrench is
// τ = −J_δᵀ (K δ + D J_δ ν) with δ = (p, log₃ R), J_δ = diag(R, Jlog₃(R)); contact wrenches act
// at the tcp frame, world-aligned; integration is semi-implicit Euler at h = step / substeps.
#pragma once

#include "common.hpp"
#include "config.hpp"

#include <optional>
#include <utility>

namespace fcctl {

// fcctl/plant/profiles.py: ConveyorProfile
struct ConveyorProfile {
  explicit ConveyorProfile(const config::Conveyor& config);
  double speed(double t) const;
  double distance(double t) const;

  config::Conveyor cfg;
  bool stop_and_go;
  double cycle, per_cycle;
};

// fcctl/plant/profiles.py: SurfaceStep
struct SurfaceStep {
  explicit SurfaceStep(const config::SurfaceStep& config);
  std::pair<double, double> height_and_slope(double u) const;

  config::SurfaceStep cfg;
  int axis;
};

// fcctl/plant/contact.py: ObjectState
struct ObjectState {
  ObjectState(const config::Object& config, const config::ObjectFrame& frame);
  Vector3d offset() const;
  Vector3d offset_velocity() const;
  Vector3d position() const { return origin0 + R * offset(); }
  void advance(double normal_force, double h);
  double energy() const;

  config::Object cfg;
  std::optional<ConveyorProfile> profile;
  Matrix3d R, Rt;
  Vector3d origin0;
  double cx, cy, cz;           // conveyor velocity, object coordinates [m/s]
  Eigen::Vector4d quaternion;  // (x, y, z, w); the contact frame does not turn
  double x = 0.0, xd = 0.0, time = 0.0;
};

// fcctl/plant/contact.py: Contact
struct Contact {
  enum class Kind { none, point_surface, form_fit, full };

  explicit Contact(const config::Contact& config);
  // Contact wrench on the tool at its tip into `wrench`; true if one acts.
  bool update(const pin::SE3& tip, const Model& model, Data& data,
              pin::FrameIndex frame, const ObjectState& obj);
  double energy(const Vector3d& p_tip, const Matrix3d& R_tip, const ObjectState& obj) const;

  config::Contact cfg;
  Kind kind;
  double b2;  // backlash²
  std::optional<SurfaceStep> step;
  double anchor[2] = {0.0, 0.0};
  double anchor_torsion = 0.0;
  bool in_contact = false;
  double penetration = 0.0;
  double normal_force = 0.0;
  Vector6d wrench = Vector6d::Zero();

 private:
  void friction(double rx, double ry, double vx, double vy, double fn, double& fx, double& fy);
  void wall_force(double rx, double ry, double vx, double vy, double& wx, double& wy) const;
  Vector3d face(const Matrix3d& R_rel, const Vector3d& w_rel, double fn);
};

class Plant {
 public:
  Plant(const py::list& joints, const Vector3d& gravity, const VectorXd& armature,
        int tcp_joint, const Eigen::Matrix4d& tcp_placement, int n_arm, const Matrix6d& K,
        const Matrix6d& D, py::handle plant, bool ideal, py::handle contact,
        py::handle object_frame, const Vector6d& prestress);

  // --- state, as numpy views of this engine's memory ---------------------------------------
  VectorXd& q() { return q_; }
  VectorXd& v() { return v_; }
  double time() const { return time_; }
  int nq() const { return static_cast<int>(model_.nq); }
  int nv() const { return static_cast<int>(model_.nv); }
  const Vector6d& step_deflection() const { return step_deflection_; }
  const Vector7d& tip_pose7() const { return tip_pose7_; }
  const Vector6d& contact_wrench_world() const { return contact_wrench_world_; }
  bool in_contact() const { return contact_.in_contact; }
  double normal_force() const { return contact_.normal_force; }
  double penetration() const { return contact_.penetration; }
  Vector7d object_pose7() const;
  Vector6d deflection() const;

  // Divergence check at an interface instant: −1 fine, −2 state not finite, else the first
  // axis (x .. γ) whose deflection at the last step's beginning exceeds `limit`.
  int check(const Vector6d& limit) const;
  // Ground-truth joint-space quantities for the tests: aba of the rebuilt model.
  VectorXd aba(const VectorXd& q, const VectorXd& v, const VectorXd& tau);
  double energy();

  // The robot's servo (fcctl.robot.inner_loop.JointServo), run inside `advance`: its gains,
  // step and integral are read from it; the integral is updated in place.
  void bind_servo(py::handle servo);
  // Record arrays (rows = plant steps): written by `advance` at each step's beginning.
  void bind_record(Array joint_position, Array joint_velocity, Array joint_effort,
                   Array deflection, Array tcp_pose, Array contact_wrench, py::object object_pose);
  // One plant step. arm_motion (ideal mode only): rows (q, v, a) of the arm at the step's end.
  void step(const VectorXd& tau_arm, const std::optional<RowMatrix>& arm_motion);
  // `count` servo + plant steps from the beginning of an interface period, recording rows
  // first .. first + count − 1. command_torque (≥ count, n): kp q_cmd + kd q̇_cmd + τ_ff per
  // step; plan (≥ count + 1, 3, n): the interpolated command rows (q, q̇, q̈).
  void advance(py::ssize_t first, py::ssize_t count, const Array& command_torque,
               const Array& plan);

 private:
  pin::SE3 free_flyer() const;
  void substep(const double* tau_arm, const double* arm_motion, bool observe);

  Model model_;
  pin::FrameIndex tcp_frame_;
  Data data_;
  int n_;
  Matrix6d K_, D_;
  Vector6d prestress_;  // the springs' wrench on the moving flange at zero deflection
  config::Plant cfg_;
  double h_;
  bool ideal_;
  ObjectState object_;
  Contact contact_;
  VectorXd q_, v_, tau_, q_next_;
  double time_ = 0.0;
  Data::Matrix6x J_;
  pin::JointIndex ff_joint_ = 0;  // the sensor's free-flyer: the tool body
  PINOCCHIO_ALIGNED_STD_VECTOR(pin::Force) fext_;
  Matrix6d Jd_;
  Vector6d step_deflection_, contact_wrench_world_;
  Vector7d tip_pose7_;
  // servo
  VectorXd kp_, kd_, ki_;
  Array integral_array_;
  double servo_step_ = 0.0;
  // record
  bool recording_ = false, record_object_ = false;
  Array joint_position_, joint_velocity_, joint_effort_, deflection_, tcp_pose_,
      contact_wrench_, object_pose_;
};

}  // namespace fcctl
