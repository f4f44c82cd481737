// The Python module oat._oat, which the package oat (python/package/oat/__init__.py) re-exports:
// the library's trajectories, metrics, planners, simulator, estimators and studies, with
// numpy arrays in and out (docs/python.md).

#include "oat/common/error.h"
#include "oat/common/version.h"
#include "python/src/bindings.h"

PYBIND11_MODULE(_oat, m) {
  namespace py = pybind11;
  m.doc() =
      "OAT, Observability-Aware Trajectories: plan trajectories that make the IMU-camera "
      "extrinsics observable, and measure in closed-loop simulation how much they help "
      "(docs/python.md).";
  m.attr("__version__") = oat::kVersion;
  // Every library error (a bad option, an unreadable file, an infeasible plan) is an
  // oat.Error, a ValueError, with the library's message; the field is named in it.
  py::register_exception<oat::Error>(m, "Error", PyExc_ValueError);
  oat::python::BindOptions(m);
  oat::python::BindTrajectory(m);
  oat::python::BindObservability(m);
  oat::python::BindPlanning(m);
  oat::python::BindSensing(m);
  oat::python::BindExperiment(m);
}
