#include "common.hpp"

#include <stdexcept>
#include <utility>

namespace fcctl {

namespace {

template <typename T>
T item(const py::dict& d, const char* key) {
  if (!d.contains(key)) throw std::invalid_argument(std::string("missing key '") + key + "'");
  return d[key].cast<T>();
}

JointModel joint_model(const std::string& kind, const Vector3d& axis) {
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

}  // namespace

pin::SE3 se3_from(const Eigen::Matrix4d& H) {
  return pin::SE3(Matrix3d(H.topLeftCorner<3, 3>()), Vector3d(H.topRightCorner<3, 1>()));
}

Vector7d pose7(const pin::SE3& T) {
  Vector7d out;
  out.head<3>() = T.translation();
  const Eigen::Quaterniond quat(T.rotation());
  out.tail<4>() = quat.coeffs();  // (x, y, z, w)
  return out;
}

Model build_model(const py::list& joints, const Vector3d& gravity, const VectorXd& armature) {
  Model model;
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

py::array view(double* data, std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(double);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = stride;
    stride *= shape[k];
  }
  return py::array(py::dtype::of<double>(), std::move(shape), std::move(strides), data, owner);
}

}  // namespace fcctl
