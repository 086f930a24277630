// The configuration sections the compiled plant reads, as C++ structs with the fields of the
// pydantic models of fcctl/config/ (plant.py, contact.py), and `read`, which fills a struct from
// the model object itself, attribute by attribute: Python hands over `config.contact` as it is,
// with no dictionary in between. A field missing at run time is an error that names it.
//
// The field lists are not written by hand: fcctl/csrc/generate_config.py reads the models'
// source at build time and writes them into config_fields.hpp (build directory, not in the
// repository); its docstring has the type mapping, and its SECTIONS the sections. Adding a
// parameter the C++ plant uses therefore touches 3 places: the pydantic field, its use in the
// C++ physics, its use in the Python twin (fcctl/plant/), which reads the same pydantic field.
#pragma once

#include "common.hpp"
#include "config_fields.hpp"  // generated: FCCTL_CONFIG_SECTIONS and the field lists

#include <optional>
#include <stdexcept>
#include <string>

namespace fcctl::config {

inline void read(py::handle value, double& out) { out = value.cast<double>(); }
inline void read(py::handle value, int& out) { out = value.cast<int>(); }
inline void read(py::handle value, bool& out) { out = value.cast<bool>(); }
inline void read(py::handle value, std::string& out) { out = value.cast<std::string>(); }
inline void read(py::handle value, Vector3d& out) { out = value.cast<Vector3d>(); }
inline void read(py::handle value, Vector6d& out) { out = value.cast<Vector6d>(); }
inline void read(py::handle value, Matrix3d& out) { out = value.cast<Matrix3d>(); }
inline void read(py::handle value, Eigen::Vector4d& out) { out = value.cast<Eigen::Vector4d>(); }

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

// One struct per section, from the lists that fcctl/csrc/generate_config.py writes at build time
// into config_fields.hpp (in the build's temporary directory, see setup.py).
FCCTL_CONFIG_SECTIONS(FCCTL_SECTION)

// fcctl.plant.contact.ObjectState: the object frame at the start, computed once in Python
// (rotation, origin, conveyor velocity in object coordinates, quaternion of the frame). Not a
// configuration section, so its list is written here.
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
