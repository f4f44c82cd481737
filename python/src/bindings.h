#pragma once

// Shared pieces of the Python module `oat` (python/src/module.cc): the conversions between
// Python objects and YAML nodes that every options class is built on, numpy helpers, and
// the functions that bind each part of the library. docs/python.md describes the module.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "oat/common/archive.h"

namespace oat::python {

namespace py = pybind11;

/// A record's fields as a dict, from its field list (oat/common/archive.h): the keys its
/// file has, and the fields it leaves out of the file (NotInFile) too. Numbers are float or
/// int, enums their names, 3-vectors numpy arrays, nested records dicts, an unset optional
/// None.
class DictWriter {
 public:
  template <typename T, typename... C>
  void Visit(std::string_view name, T* value, const C&...) {
    dict_[py::str(std::string(name))] = Value(*value);
  }
  template <typename F>
  void Group(std::string_view name, F&& fill) {
    DictWriter nested;
    fill(&nested);
    dict_[py::str(std::string(name))] = nested.dict();
  }
  const py::dict& dict() const { return dict_; }

 private:
  template <typename T>
  static py::object Value(const T& value) {
    if constexpr (Serializable<T>) {
      DictWriter nested;
      const_cast<T&>(value).Serialize(&nested);
      return nested.dict();
    } else if constexpr (NamedEnum<T>) {
      return py::str(std::string(EnumName(value)));
    } else if constexpr (requires { value.has_value(); }) {
      return value ? Value(*value) : py::none();
    } else {
      return py::cast(value);
    }
  }
  py::dict dict_;
};

template <Serializable T>
py::dict RecordDict(const T& record) {
  DictWriter writer;
  const_cast<T&>(record).Serialize(&writer);
  return writer.dict();
}

/// A Python value as a YAML node, for the strict readers of oat/common/yaml_archive.h: None,
/// bool, int, float (numpy scalars too), str, a mapping, a sequence or numpy array, or an
/// options object of this module (its fields). Anything else throws oat::Error naming `field`.
YAML::Node ToYamlNode(py::handle value, const std::string& field);

/// A YAML node as Python values: maps as dict, sequences as list, scalars as bool, int,
/// float, None or str (in that order of trial; the writers emit numbers exactly).
py::object FromYamlNode(const YAML::Node& node);

/// `base` with `overrides`' keys merged in, map into map; any other node replaces.
YAML::Node MergeYaml(const YAML::Node& base, const YAML::Node& overrides);

/// A read-only numpy view of `count` records of `stride` bytes, each holding `shape` doubles
/// (`shape` empty: one double) starting `offset` bytes into the record at `data`; `owner`
/// keeps the memory alive.
py::array RecordView(const void* data, size_t count, size_t stride, size_t offset,
                     std::vector<py::ssize_t> shape, py::handle owner);

/// An (N, 4) array of control points (x, y, z, yaw per row) as OAT's 4 x N matrix; oat::Error
/// naming `field` for another shape or type.
Eigen::Matrix4Xd ControlPointsArg(py::handle value, const std::string& field);
/// OAT's 4 x N control points as an (N, 4) array.
py::array_t<double> ControlPointsArray(const Eigen::Matrix4Xd& points);
/// A str or os.PathLike as a path; oat::Error naming `field` for anything else or ''.
std::string PathArg(py::handle value, const std::string& field);
/// An int argument (numpy integers too); oat::Error naming `field` for a bool (Python's is
/// an int, but `order=True` is no order), a float or anything else.
int IntArg(py::handle value, const std::string& field);
/// A float argument (ints and numpy numbers too); oat::Error naming `field` for a bool, a str
/// or anything else.
double FloatArg(py::handle value, const std::string& field);
/// types.SimpleNamespace(**fields).
py::object Namespace(const py::dict& fields);

void BindOptions(py::module_& m);
void BindTrajectory(py::module_& m);
void BindObservability(py::module_& m);
void BindPlanning(py::module_& m);
void BindSensing(py::module_& m);
void BindExperiment(py::module_& m);

}  // namespace oat::python
