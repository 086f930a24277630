// The configuration sections the compiled plant reads, as C++ structs generated from one list
// of fields per section. Each struct mirrors a pydantic model of fcctl/config/models.py with
// the same field names, and `read` fills it from that model object itself, attribute by
// attribute: Python hands over `config.contact` as it is, with no dictionary in between.
//
// Adding a parameter the C++ plant uses: the field in fcctl/config/models.py, its line in the
// list below, and its use in the physics (here and in the Python twin, which reads the same
// pydantic field). Fields the kernels do not use need no line here.
#pragma once

#include "common.hpp"

#include <optional>
#include <stdexcept>
#include <string>

namespace fcctl::config {

inline void read(py::handle value, double& out) { out = value.cast<double>(); }
inline void read(py::handle value, int& out) { out = value.cast<int>(); }
inline void read(py::handle value, std::string& out) { out = value.cast<std::string>(); }

template <typename T>
void read(py::handle value, std::optional<T>& out) {  // a field that may be None
  if (value.is_none()) {
    out.reset();
    return;
  }
  T inner{};
  read(value, inner);
  out = std::move(inner);
}

inline py::object field(py::handle section, const char* name) {
  if (!py::hasattr(section, name))
    throw std::invalid_argument(std::string("configuration section ") +
                                py::str(py::type::of(section)).cast<std::string>() +
                                " has no field '" + name + "'");
  return section.attr(name);
}

// FIELDS(X) lists X(type, name) per field; SECTION(Name, FIELDS) declares the struct and its
// reader.
#define FCCTL_MEMBER(type, name) type name{};
#define FCCTL_READ(type, name) read(field(section, #name), out.name);
#define FCCTL_SECTION(Name, FIELDS)                  \
  struct Name {                                      \
    FIELDS(FCCTL_MEMBER)                             \
  };                                                 \
  inline void read(py::handle section, Name& out) { \
    FIELDS(FCCTL_READ)                               \
  }

// PlantConfig
#define FCCTL_PLANT_FIELDS(X) \
  X(double, step)             \
  X(int, substeps)
FCCTL_SECTION(Plant, FCCTL_PLANT_FIELDS)

// FrictionConfig
#define FCCTL_FRICTION_FIELDS(X) \
  X(double, coefficient)         \
  X(double, stick_stiffness)     \
  X(double, stick_damping)
FCCTL_SECTION(Friction, FCCTL_FRICTION_FIELDS)

// ConveyorConfig (its velocity reaches the kernels in object coordinates, see ObjectFrame)
#define FCCTL_CONVEYOR_FIELDS(X) \
  X(std::string, profile)        \
  X(double, start)               \
  X(double, ramp_duration)       \
  X(double, run_duration)        \
  X(double, stop_duration)
FCCTL_SECTION(Conveyor, FCCTL_CONVEYOR_FIELDS)

// ObjectConfig
#define FCCTL_OBJECT_FIELDS(X)      \
  X(std::optional<double>, stiffness) \
  X(double, damping)                \
  X(double, mass)                   \
  X(std::optional<Conveyor>, conveyor)
FCCTL_SECTION(Object, FCCTL_OBJECT_FIELDS)

// SurfaceStepConfig
#define FCCTL_SURFACE_STEP_FIELDS(X) \
  X(double, height)                  \
  X(double, position)                \
  X(double, width)                   \
  X(std::string, axis)
FCCTL_SECTION(SurfaceStep, FCCTL_SURFACE_STEP_FIELDS)

// ContactConfig
#define FCCTL_CONTACT_FIELDS(X)   \
  X(std::string, type)            \
  X(double, stiffness)            \
  X(double, damping)              \
  X(Friction, friction)           \
  X(double, backlash)             \
  X(double, lateral_stiffness)    \
  X(double, hole_depth)           \
  X(double, tilt_stiffness)       \
  X(double, tilt_damping)         \
  X(double, face_radius)          \
  X(Object, object)               \
  X(std::optional<SurfaceStep>, surface_step)
FCCTL_SECTION(Contact, FCCTL_CONTACT_FIELDS)

// fcctl.plant.contact.ObjectState: the object frame at the start, computed once in Python
// (rotation, origin, conveyor velocity in object coordinates, quaternion of the frame).
inline void read(py::handle value, Matrix3d& out) { out = value.cast<Matrix3d>(); }
inline void read(py::handle value, Vector3d& out) { out = value.cast<Vector3d>(); }
inline void read(py::handle value, Eigen::Vector4d& out) { out = value.cast<Eigen::Vector4d>(); }
#define FCCTL_OBJECT_FRAME_FIELDS(X) \
  X(Matrix3d, R)                     \
  X(Vector3d, origin0)               \
  X(double, cx)                      \
  X(double, cy)                      \
  X(double, cz)                      \
  X(Eigen::Vector4d, quaternion)
FCCTL_SECTION(ObjectFrame, FCCTL_OBJECT_FRAME_FIELDS)

#undef FCCTL_SECTION
#undef FCCTL_READ
#undef FCCTL_MEMBER

}  // namespace fcctl::config
