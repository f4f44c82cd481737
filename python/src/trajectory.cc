// oat.Trajectory (a flat-output B-spline: control points, sampling, files, random draws) and
// the observability metrics of one (oat.Objective, oat.metric, oat.predicted_std).

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/yaml.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/acceleration_cost.h"
#include "oat/trajectory/random_trajectory.h"
#include "oat/trajectory/sampling.h"
#include "oat/trajectory/trajectory_io.h"
#include "python/src/options.h"

namespace oat::python {

using Trajectory = FlatTrajectory<double>;

namespace {

// Whether `array` (from py::array::ensure, null if the value was no array) holds real numbers:
// floats or integers, not bools, strings, complex numbers or objects.
bool IsRealArray(const py::array& array) {
  if (!array) return false;
  const char kind = array.dtype().kind();
  return kind == 'f' || kind == 'i' || kind == 'u';
}

}  // namespace

Eigen::Matrix4Xd ControlPointsArg(py::handle value, const std::string& field) {
  const py::array raw = py::array::ensure(value);
  if (!IsRealArray(raw)) {
    throw Error(field + ": expected an (N, 4) array of numbers, got " +
                std::string(py::repr(py::type::of(value))));
  }
  const auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (array.ndim() != 2 || array.shape(1) != 4) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < array.ndim(); ++i) {
      shape += (i ? ", " : "") + std::to_string(array.shape(i));
    }
    throw Error(field + ": expected shape (N, 4) (x, y, z, yaw per control point), got " + shape +
                (array.ndim() == 1 ? ",)" : ")"));
  }
  const auto n = static_cast<Eigen::Index>(array.shape(0));
  Eigen::Matrix4Xd points(4, n);
  const auto view = array.unchecked<2>();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) points(k, i) = view(i, k);
  }
  return points;
}

py::array_t<double> ControlPointsArray(const Eigen::Matrix4Xd& points) {
  py::array_t<double> out({static_cast<py::ssize_t>(points.cols()), py::ssize_t{4}});
  auto view = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    for (int k = 0; k < 4; ++k) view(i, k) = points(k, i);
  }
  return out;
}

std::string PathArg(py::handle value, const std::string& field) {
  if (!PyUnicode_Check(value.ptr()) && !py::hasattr(value, "__fspath__")) {
    throw Error(field + ": expected a path (str or os.PathLike), got " +
                std::string(py::repr(py::type::of(value))));
  }
  const std::string path = py::str(py::module_::import("os").attr("fspath")(value));
  if (path.empty()) throw Error(field + ": expected a path, got ''");
  CheckPathText(path, field);  // a NUL byte would cut the path short in C's file functions
  return path;
}

namespace {

// Python's bool is an int (True == 1) and numpy's bool_ converts to one: neither is a number
// here, as a YAML reader refuses `order: true`.
bool IsBool(py::handle value) {
  return PyBool_Check(value.ptr()) ||
         std::string(py::str(py::type::of(value).attr("__name__"))) == "bool_";
}

[[noreturn]] void BadNumber(py::handle value, const std::string& field, const char* expected) {
  throw Error(field + " = " + std::string(py::repr(value)) + ": expected " + expected + ", got a " +
              std::string(py::str(py::type::of(value).attr("__name__"))));
}

}  // namespace

int IntArg(py::handle value, const std::string& field) {
  PyObject* object = value.ptr();
  if (IsBool(value) || PyFloat_Check(object) || !PyIndex_Check(object)) {
    BadNumber(value, field, "an integer");
  }
  const auto index = py::reinterpret_steal<py::object>(PyNumber_Index(object));
  if (!index) throw py::error_already_set();
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
  if (overflow != 0 || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw Error(field + " = " + std::string(py::str(index)) + ": out of range for an integer");
  }
  return static_cast<int>(v);
}

double FloatArg(py::handle value, const std::string& field) {
  PyObject* object = value.ptr();
  if (IsBool(value) || PyUnicode_Check(object) ||
      !(PyFloat_Check(object) || PyIndex_Check(object) || PyNumber_Check(object))) {
    BadNumber(value, field, "a number");
  }
  const double v = PyFloat_AsDouble(object);
  if (v == -1.0 && PyErr_Occurred()) throw py::error_already_set();
  return v;
}

py::object Namespace(const py::dict& fields) {
  return py::module_::import("types").attr("SimpleNamespace")(**fields);
}

namespace {

// A number or 1-D array of real numbers (not None, strings or complex numbers).
std::vector<double> TimesArg(py::handle times) {
  const py::array raw = py::array::ensure(times);
  if (!IsRealArray(raw) || raw.ndim() > 1) {
    throw Error("times: expected a number or a 1-D array of times [s], got " +
                std::string(py::repr(times)).substr(0, 80));
  }
  const auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  return std::vector<double>(array.data(), array.data() + array.size());
}

// The samples as numpy arrays, one row a time.
py::object SamplesObject(const std::vector<TrajectorySample>& samples) {
  const auto n = static_cast<py::ssize_t>(samples.size());
  py::array_t<double> t(n), thrust(n);
  py::array_t<double> position({n, py::ssize_t{3}}), velocity({n, py::ssize_t{3}}),
      acceleration({n, py::ssize_t{3}}), jerk({n, py::ssize_t{3}}), omega({n, py::ssize_t{3}}),
      alpha({n, py::ssize_t{3}}), specific_force({n, py::ssize_t{3}}),
      quaternion({n, py::ssize_t{4}});
  auto put3 = [](py::array_t<double>& a, py::ssize_t i, const Eigen::Vector3d& v) {
    auto view = a.mutable_unchecked<2>();
    for (int k = 0; k < 3; ++k) view(i, k) = v(k);
  };
  for (py::ssize_t i = 0; i < n; ++i) {
    const TrajectorySample& s = samples[static_cast<size_t>(i)];
    t.mutable_at(i) = s.t;
    thrust.mutable_at(i) = s.state.thrust;
    put3(position, i, s.state.p_WI);
    put3(velocity, i, s.state.v_W);
    put3(acceleration, i, s.state.a_W);
    put3(jerk, i, s.state.j_W);
    put3(omega, i, s.state.omega_I);
    put3(alpha, i, s.state.alpha_I);
    put3(specific_force, i, s.state.a_m);
    for (int k = 0; k < 4; ++k) quaternion.mutable_at(i, k) = s.state.q_WI.coeffs()(k);
  }
  py::dict fields;
  fields["t"] = t;
  fields["position"] = position;
  fields["quaternion"] = quaternion;
  fields["velocity"] = velocity;
  fields["acceleration"] = acceleration;
  fields["jerk"] = jerk;
  fields["angular_velocity"] = omega;
  fields["angular_acceleration"] = alpha;
  fields["specific_force"] = specific_force;
  fields["thrust"] = thrust;
  return Namespace(fields);
}

const char* kSamplesDoc =
    "A types.SimpleNamespace of numpy arrays, one row per time: t [s], position p_WI [m], "
    "quaternion q_WI (x, y, z, w; signs kept continuous), velocity v_W [m/s], acceleration "
    "a_W [m/s^2], jerk [m/s^3], angular_velocity omega_I [rad/s] (the ideal gyroscope), "
    "angular_acceleration [rad/s^2], specific_force a_m in I [m/s^2] (the ideal "
    "accelerometer) and thrust per unit mass [m/s^2].";

struct ObjectiveArgs {
  ObservabilityOptions options;
  sensor::Calibration rig;
  sensor::PriorStdDevs prior;
};

ObjectiveArgs ReadObjectiveArgs(py::handle observability, py::handle rig, py::handle prior,
                                const py::dict& fields) {
  return {ToOptions<ObservabilityOptions>(observability, fields),
          ToOptions<sensor::Calibration>(rig), ToOptions<sensor::PriorStdDevs>(prior)};
}

// `control_points`, or the layout's own for None; they must be as many as the layout's.
Eigen::Matrix4Xd PointsOr(const Trajectory& layout, py::handle control_points) {
  if (control_points.is_none()) return layout.control_points();
  Eigen::Matrix4Xd points = ControlPointsArg(control_points, "control_points");
  if (points.cols() != layout.num_control_points()) {
    throw Error("control_points: " + std::to_string(points.cols()) +
                " rows; the objective's trajectory has " +
                std::to_string(layout.num_control_points()));
  }
  return points;
}

py::array_t<double> Cube(const std::vector<Eigen::MatrixXd>& matrices) {
  const auto n = static_cast<py::ssize_t>(matrices.size());
  const py::ssize_t rows = n > 0 ? matrices[0].rows() : 21, cols = n > 0 ? matrices[0].cols() : 21;
  py::array_t<double> out({n, rows, cols});
  auto view = out.mutable_unchecked<3>();
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t r = 0; r < rows; ++r) {
      for (py::ssize_t c = 0; c < cols; ++c) view(i, r, c) = matrices[static_cast<size_t>(i)](r, c);
    }
  }
  return out;
}

py::object ReportObject(const InformationReport& report) {
  py::dict fields;
  fields["metric"] = report.metric;
  fields["information"] = Eigen::MatrixXd(report.information);
  fields["selection"] = report.selection;
  fields["window_starts"] = py::array_t<double>(
      static_cast<py::ssize_t>(report.window_starts.size()), report.window_starts.data());
  fields["per_window"] = Cube(report.per_window);
  return Namespace(fields);
}

// One objective with the trajectory it was built on.
struct Objective {
  Trajectory layout;
  ObservabilityObjective objective;
};

const char* kObjectiveArgsDoc =
    "observability: ObservabilityOptions or dict (keyword arguments override its fields); "
    "rig: Calibration or dict (the sensor rig; T_IC_initial is the nominal extrinsic); prior: "
    "PriorStdDevs or dict (the stochastic method's initial covariance).";

}  // namespace

void BindTrajectory(py::module_& m) {
  py::class_<Trajectory>(m, "Trajectory",
                         "A flat-output trajectory: a uniform B-spline over (x, y, z, yaw) "
                         "[m, m, m, rad] with start time t0 [s] and knot spacing [s], and the "
                         "state and IMU input the quadrotor's flatness map gives along it "
                         "(docs/math.md §7).")
      .def(py::init([](py::handle control_points, py::handle order, py::handle knot_spacing,
                       py::handle t0) {
             return Trajectory(IntArg(order, "order"), FloatArg(t0, "t0"),
                               FloatArg(knot_spacing, "knot_spacing"),
                               ControlPointsArg(control_points, "control_points"));
           }),
           py::arg("control_points"), py::arg("order") = 5, py::arg("knot_spacing") = 0.5,
           py::arg("t0") = 0.0,
           "From an (N, 4) array of control points (x, y, z [m], yaw [rad] per row), the "
           "spline order (degree + 1), knot spacing [s] and start time [s]. Raises oat.Error "
           "outside the limits of docs/file_formats.md.")
      .def_property_readonly("order", &Trajectory::order, "Spline order (degree + 1).")
      .def_property_readonly("t0", &Trajectory::t0, "Start time [s].")
      .def_property_readonly("t_end", &Trajectory::t_end, "End time [s].")
      .def_property_readonly("duration", &Trajectory::duration, "t_end - t0 [s].")
      .def_property_readonly("knot_spacing", &Trajectory::knot_spacing, "Knot spacing [s].")
      .def_property_readonly("num_control_points", &Trajectory::num_control_points)
      .def_property_readonly(
          "control_points",
          [](const Trajectory& self) { return ControlPointsArray(self.control_points()); },
          "(N, 4) array (a copy): x, y, z [m], yaw [rad] per control point.")
      .def(
          "with_control_points",
          [](const Trajectory& self, py::handle points) {
            return Trajectory(self.order(), self.t0(), self.knot_spacing(),
                              ControlPointsArg(points, "control_points"));
          },
          py::arg("control_points"), "The same layout with other control points.")
      .def(
          "sample",
          [](const Trajectory& self, py::handle times) {
            const std::vector<double> t = TimesArg(times);
            std::vector<TrajectorySample> samples;
            {
              py::gil_scoped_release release;
              samples = SampleTrajectoryAt(self, t);
            }
            return SamplesObject(samples);
          },
          py::arg("times"),
          (std::string("The state and ideal IMU input at the given times [s], each in [t0, "
                       "t_end]. ") +
           kSamplesDoc)
              .c_str())
      .def(
          "sample_rate",
          [](const Trajectory& self, py::handle rate_hz) {
            return SamplesObject(SampleTrajectory(self, FloatArg(rate_hz, "rate_hz")));
          },
          py::arg("rate_hz"),
          "Samples at t0 + i / rate_hz [Hz] up to t_end: the rows of `oat trajectory sample "
          "--rate`.")
      .def_property_readonly(
          "acceleration_cost", &KnotAccelerationCost,
          "J_knot [m^2/s^4]: the study's acceleration cost, the sum of squared knot "
          "accelerations of x, y, z (what a planner's accel_budget bounds).")
      .def(
          "to_yaml", [](const Trajectory& self) { return TrajectoryToYaml(self); },
          "The trajectory file's text (docs/file_formats.md).")
      .def_static(
          "from_yaml", [](const std::string& text) { return ParseTrajectoryYaml(text, "<text>"); },
          py::arg("text"), "Parses a trajectory file's text.")
      .def(
          "write",
          [](const Trajectory& self, py::handle path) {
            WriteTrajectoryFile(PathArg(path, "path"), self);
          },
          py::arg("path"), "Writes the trajectory file (atomically).")
      .def("__repr__", [](const Trajectory& self) {
        return "Trajectory(order=" + std::to_string(self.order()) + ", " +
               std::to_string(self.num_control_points()) +
               " control points, knot_spacing=" + ToString(self.knot_spacing()) +
               " s, t0=" + ToString(self.t0()) + " s, duration=" + ToString(self.duration()) +
               " s)";
      });

  m.def(
      "read_trajectory", [](py::handle path) { return ReadTrajectoryFile(PathArg(path, "path")); },
      py::arg("path"),
      "Reads a trajectory file (what `oat trajectory random`, `oat optimize` write).");
  m.def(
      "write_trajectory",
      [](py::handle path, const Trajectory& trajectory) {
        WriteTrajectoryFile(PathArg(path, "path"), trajectory);
      },
      py::arg("path"), py::arg("trajectory"), "Writes a trajectory file (atomically).");
  m.def(
      "random_trajectory",
      [](py::handle options, py::kwargs fields) {
        const RandomTrajectoryOptions o = ToOptions<RandomTrajectoryOptions>(options, fields);
        py::gil_scoped_release release;
        return GenerateRandomTrajectory(o).trajectory;
      },
      py::arg("options") = py::none(),
      "A random feasible trajectory, as `oat trajectory random` draws it: options is a "
      "RandomTrajectoryOptions or dict, keyword arguments override its fields (seed=..., "
      "num_control_points=..., limits=...). The same seed gives the same trajectory.");
}

void BindObservability(py::module_& m) {
  py::class_<Objective>(m, "Objective",
                        "The observability objective of trajectories with one layout (order, "
                        "knot spacing, t0, number of control points): the metric J_obs of any "
                        "control points and its gradient, as the planners evaluate them.")
      .def(py::init([](const Trajectory& trajectory, py::handle observability, py::handle rig,
                       py::handle prior, py::kwargs fields) {
             ObjectiveArgs a = ReadObjectiveArgs(observability, rig, prior, fields);
             return new Objective{trajectory,
                                  ObservabilityObjective(a.options, a.rig, a.prior, trajectory)};
           }),
           py::arg("trajectory"), py::arg("observability") = py::none(),
           py::arg("rig") = py::none(), py::arg("prior") = py::none(), kObjectiveArgsDoc)
      .def(
          "value",
          [](const Objective& self, py::handle control_points) {
            const Eigen::Matrix4Xd points = PointsOr(self.layout, control_points);
            py::gil_scoped_release release;
            return self.objective.Evaluate(points);
          },
          py::arg("control_points") = py::none(),
          "The metric of the (N, 4) control points (default: the trajectory's own). For the "
          "trace, min_eig and log_det metrics larger is more observable.")
      .def(
          "value_and_gradient",
          [](const Objective& self, py::handle control_points) {
            const Eigen::Matrix4Xd points = PointsOr(self.layout, control_points);
            Eigen::Matrix4Xd gradient;
            double value = 0.0;
            {
              py::gil_scoped_release release;
              value = self.objective.Evaluate(points, &gradient);
            }
            return py::make_tuple(value, ControlPointsArray(gradient));
          },
          py::arg("control_points") = py::none(),
          "(metric, gradient): the gradient with respect to the control points as an (N, 4) "
          "array, exact (automatic differentiation through the flatness map).")
      .def(
          "report",
          [](const Objective& self, py::handle control_points) {
            const Eigen::Matrix4Xd points = PointsOr(self.layout, control_points);
            InformationReport report;
            {
              py::gil_scoped_release release;
              report = self.objective.Report(points);
            }
            return ReportObject(report);
          },
          py::arg("control_points") = py::none(),
          "A namespace: metric, information (21 x 21: A_Xi deterministic, B_Xi stochastic; "
          "tangent order p_WI q_WI v_W b_g b_a p_IC q_IC, then t_d (22 x 22) with "
          "time_offset), selection (its indices), "
          "window_starts [s] and per_window (n, 21, 21) or (n, 22, 22): what `oat metric -o` "
          "writes.")
      .def_property_readonly("num_windows",
                             [](const Objective& self) { return self.objective.num_windows(); })
      .def_property_readonly("options",
                             [](const Objective& self) { return self.objective.options(); })
      .def_property_readonly("rig", [](const Objective& self) { return self.objective.rig(); })
      .def_property_readonly("prior", [](const Objective& self) { return self.objective.prior(); })
      .def_property_readonly("trajectory", [](const Objective& self) { return self.layout; });

  m.def(
      "metric",
      [](const Trajectory& trajectory, py::handle observability, py::handle rig, py::handle prior,
         bool gradient, py::kwargs fields) {
        ObjectiveArgs a = ReadObjectiveArgs(observability, rig, prior, fields);
        InformationReport report;
        Eigen::Matrix4Xd g;
        int windows = 0;
        {
          py::gil_scoped_release release;
          const ObservabilityObjective objective(a.options, a.rig, a.prior, trajectory);
          report = objective.Report(trajectory.control_points());
          if (gradient) objective.Evaluate(trajectory.control_points(), &g);
          windows = objective.num_windows();
        }
        py::object out = ReportObject(report);
        out.attr("value") = report.metric;
        out.attr("gradient") = gradient ? py::object(ControlPointsArray(g)) : py::none();
        out.attr("num_windows") = windows;
        return out;
      },
      py::arg("trajectory"), py::arg("observability") = py::none(), py::arg("rig") = py::none(),
      py::arg("prior") = py::none(), py::arg("gradient") = true,
      (std::string("The observability metric of a trajectory, as `oat metric` computes it: a "
                   "namespace with value, gradient ((N, 4) with respect to the control points, "
                   "or None with gradient=False), information (21 x 21, 22 x 22 with time_offset), "
                   "selection, "
                   "window_starts [s], per_window and num_windows. Keyword arguments are "
                   "ObservabilityOptions fields (method='stochastic', metric={'kind': "
                   "'log_det', 'marginal': True}, selection=['p_IC', 'q_IC'], ...). ") +
       kObjectiveArgsDoc)
          .c_str());
  m.def(
      "predicted_std",
      [](const Trajectory& trajectory, py::handle observability, py::handle rig, py::handle prior,
         py::kwargs fields) {
        ObjectiveArgs a = ReadObjectiveArgs(observability, rig, prior, fields);
        Eigen::VectorXd sigma;
        {
          py::gil_scoped_release release;
          const ObservabilityObjective objective(PredictionOptions(a.options), a.rig, a.prior,
                                                 trajectory);
          sigma = PredictedStdDevs(objective.Report(trajectory.control_points()));
        }
        return sigma;
      },
      py::arg("trajectory"), py::arg("observability") = py::none(), py::arg("rig") = py::none(),
      py::arg("prior") = py::none(),
      "The predicted posterior standard deviations of the selection after the trajectory "
      "(`oat metric --predict`): three per selected block, in m, rad, m/s, rad/s, m/s^2.");
}

}  // namespace oat::python
