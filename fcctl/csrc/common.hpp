// What every translation unit of the compiled kernels shares: types, the rebuilding of
// Pinocchio models from the plain data of `fcctl.compiled.model_joints`, numpy views.
//
// The kernels are split into translation units (plant.cpp, robot.cpp, common.cpp, module.cpp)
// so that a build compiles them in parallel: Pinocchio's templates make each one slow.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <pinocchio/multibody.hpp>

#include <string>
#include <vector>

namespace fcctl {

namespace py = pybind11;
namespace pin = pinocchio;

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector7d = Eigen::Matrix<double, 7, 1>;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Array = py::array_t<double, py::array::c_style>;

pin::SE3 se3_from(const Eigen::Matrix4d& H);

// (x, y, z, qx, qy, qz, qw), as pin.SE3ToXYZQUAT.
Vector7d pose7(const pin::SE3& T);

// joints: one dict per joint after the universe: kind, axis, parent, placement (4×4), mass,
// lever (3), inertia (3×3 about the centre of mass), name (fcctl.compiled.model_joints).
pin::Model build_model(const py::list& joints, const Vector3d& gravity, const VectorXd& armature);

// A numpy view of the doubles at `data` with the given shape (C order), keeping `owner` alive.
py::array view(double* data, std::vector<py::ssize_t> shape, py::handle owner);

}  // namespace fcctl
