// What every translation unit of the compiled kernels shares: types, the rebuilding of
// Pinocchio models from the plain data of `fcctl.compiled.model_joints`, numpy views.
//
// The kernels are split into translation units (plant.cpp, robot.cpp, common.cpp, module.cpp)
// so that a build compiles them in parallel: Pinocchio's templates make each one slow.
#pragma once

// Pinocchio asks its models' variant for a mimic joint (boost::get), which the kernels' joint
// collection below does not hold: with the relaxed boost::get that asks answers "not a mimic"
// (a null pointer) instead of failing to compile. Before any Boost header, in every translation
// unit alike (each includes this header first).
#ifndef BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT
#define BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT
#endif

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

// The joint types the kernels accept (`joint_model` in common.cpp; fcctl.compiled.model_joints
// says which others make fcctl fall back to its Python plant). Pinocchio's algorithms dispatch
// on a boost::variant of the collection's joint types and instantiate every algorithm for each
// alternative: with Pinocchio's default collection (25 types, composite and mimic joints among
// them) that instantiation is most of the build time; with these 13 it is a fraction of it.
// The joint types are Pinocchio's own, so the arithmetic is the same as with the default.
template <typename _Scalar, int _Options>
struct KernelJointCollectionTpl {
  typedef _Scalar Scalar;
  static constexpr int Options = _Options;

  typedef pin::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef pin::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef pin::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef pin::JointModelRevoluteUnboundedTpl<Scalar, Options, 0> JointModelRUBX;
  typedef pin::JointModelRevoluteUnboundedTpl<Scalar, Options, 1> JointModelRUBY;
  typedef pin::JointModelRevoluteUnboundedTpl<Scalar, Options, 2> JointModelRUBZ;
  typedef pin::JointModelRevoluteUnboundedUnalignedTpl<Scalar, Options>
      JointModelRevoluteUnboundedUnaligned;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef pin::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef pin::JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef pin::JointModelFreeFlyerTpl<Scalar, Options> JointModelFreeFlyer;

  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelFreeFlyer,
                         JointModelRevoluteUnaligned, JointModelPX, JointModelPY, JointModelPZ,
                         JointModelPrismaticUnaligned, JointModelRUBX, JointModelRUBY,
                         JointModelRUBZ, JointModelRevoluteUnboundedUnaligned>
      JointModelVariant;

  typedef pin::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef pin::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef pin::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef pin::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef pin::JointDataRevoluteUnboundedTpl<Scalar, Options, 0> JointDataRUBX;
  typedef pin::JointDataRevoluteUnboundedTpl<Scalar, Options, 1> JointDataRUBY;
  typedef pin::JointDataRevoluteUnboundedTpl<Scalar, Options, 2> JointDataRUBZ;
  typedef pin::JointDataRevoluteUnboundedUnalignedTpl<Scalar, Options>
      JointDataRevoluteUnboundedUnaligned;
  typedef pin::JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef pin::JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef pin::JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef pin::JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef pin::JointDataFreeFlyerTpl<Scalar, Options> JointDataFreeFlyer;

  // One data type per model type, in the same order.
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataFreeFlyer,
                         JointDataRevoluteUnaligned, JointDataPX, JointDataPY, JointDataPZ,
                         JointDataPrismaticUnaligned, JointDataRUBX, JointDataRUBY,
                         JointDataRUBZ, JointDataRevoluteUnboundedUnaligned>
      JointDataVariant;
};

using Model = pin::ModelTpl<double, 0, KernelJointCollectionTpl>;
using Data = pin::DataTpl<double, 0, KernelJointCollectionTpl>;
using JointModel = pin::JointModelTpl<double, 0, KernelJointCollectionTpl>;

pin::SE3 se3_from(const Eigen::Matrix4d& H);

// (x, y, z, qx, qy, qz, qw), as pin.SE3ToXYZQUAT.
Vector7d pose7(const pin::SE3& T);

// joints: one dict per joint after the universe: kind, axis, parent, placement (4×4), mass,
// lever (3), inertia (3×3 about the centre of mass), name (fcctl.compiled.model_joints).
Model build_model(const py::list& joints, const Vector3d& gravity, const VectorXd& armature);

// A numpy view of the doubles at `data` with the given shape (C order), keeping `owner` alive.
py::array view(double* data, std::vector<py::ssize_t> shape, py::handle owner);

}  // namespace fcctl
