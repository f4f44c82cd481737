// oat.Dataset, oat.simulate, oat.estimate (the MSCKF, the pose EKF, the batch estimator) and
// oat.evaluate, in memory with numpy views of the measurements, and through the dataset,
// estimates and errors files of the CLI.

#include <optional>
#include <string>
#include <vector>

#include "oat/common/error.h"
#include "oat/common/format.h"
#include "oat/estimation/estimate_io.h"
#include "oat/estimation/estimator.h"
#include "oat/estimation/evaluation.h"
#include "oat/sensor/dataset.h"
#include "oat/sensor/kalibr.h"
#include "oat/sim/simulator.h"
#include "python/src/options.h"

namespace oat::python {

py::array RecordView(const void* data, size_t count, size_t stride, size_t offset,
                     std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> full{static_cast<py::ssize_t>(count)};
  std::vector<py::ssize_t> strides{static_cast<py::ssize_t>(stride)};
  py::ssize_t inner = sizeof(double);
  for (auto it = shape.rbegin(); it != shape.rend(); ++it) inner *= *it;
  for (const py::ssize_t n : shape) {
    full.push_back(n);
    inner /= n;
    strides.push_back(inner);
  }
  // An empty vector has no storage: numpy then gets an array of its own, of no rows.
  const auto* base = static_cast<const char*>(data);
  py::array view(py::dtype::of<double>(), full, strides,
                 count == 0 ? nullptr : reinterpret_cast<const double*>(base + offset), owner);
  view.attr("flags").attr("writeable") = false;
  return view;
}

namespace {

// The offset of member `field` in record `record`.
template <typename R, typename F>
size_t OffsetOf(const R& record, const F& field) {
  return static_cast<size_t>(reinterpret_cast<const char*>(&field) -
                             reinterpret_cast<const char*>(&record));
}

// A view of one member of every record of `records`, a std::vector owned by `owner`.
template <typename R, typename F>
py::array MemberView(const std::vector<R>& records, F R::*member, std::vector<py::ssize_t> shape,
                     py::handle owner) {
  const R probe{};
  return RecordView(records.data(), records.size(), sizeof(R), OffsetOf(probe, probe.*member),
                    std::move(shape), owner);
}

// Quaternions' (x, y, z, w) coefficients, the order Eigen stores them in.
template <typename R>
py::array QuaternionView(const std::vector<R>& records, Eigen::Quaterniond R::*member,
                         py::handle owner) {
  const R probe{};
  return RecordView(records.data(), records.size(), sizeof(R),
                    OffsetOf(probe, (probe.*member).coeffs()(0)), {4}, owner);
}

// A read-only property `name` of class `cls`: the view of one member of every record of the
// vector records(object).
template <typename Owner, typename Records, typename R, typename F>
void DefView(py::class_<Owner>& cls, const char* name, Records records, F R::*member,
             std::vector<py::ssize_t> shape, const char* doc) {
  cls.def_property_readonly(
      name,
      [records, member, shape](py::object self) {
        return MemberView(records(self.cast<const Owner&>()), member, shape, self);
      },
      doc);
}

template <typename Owner, typename Records, typename R>
void DefQuaternionView(py::class_<Owner>& cls, const char* name, Records records,
                       Eigen::Quaterniond R::*member, const char* doc) {
  cls.def_property_readonly(
      name,
      [records, member](py::object self) {
        return QuaternionView(records(self.cast<const Owner&>()), member, self);
      },
      doc);
}

struct Dataset {
  sensor::Dataset data;
  std::optional<sim::TrackingSummary> tracking;
  std::optional<sim::CameraEffectsSummary> camera_effects;
};

struct Estimates {
  std::vector<estimation::EstimateSample> samples;
  std::string estimator;  ///< msckf, pose_ekf, batch, or "file"
  std::string report;
  std::vector<std::string> warnings;
  std::optional<estimation::BatchSummary> batch;
};

struct Errors {
  estimation::Evaluation evaluation;
};

py::dict TrackingDict(const sim::TrackingSummary& t) { return RecordDict(t); }

py::dict BatchDict(const estimation::BatchSummary& s) {
  py::dict out;
  out["status"] = s.converged ? "converged" : "not_converged";
  for (const auto& [key, value] : RecordDict(s)) out[key] = value;
  return out;
}

// A Dataset object or a dataset folder's path.
const sensor::Dataset& DatasetArg(py::handle value, std::optional<sensor::Dataset>* storage) {
  if (py::isinstance<Dataset>(value)) return value.cast<const Dataset&>().data;
  if (PyUnicode_Check(value.ptr()) || py::hasattr(value, "__fspath__")) {
    const std::string path = PathArg(value, "dataset");
    py::gil_scoped_release release;
    storage->emplace(sensor::ReadDataset(path));
    return **storage;
  }
  throw Error("dataset: expected an oat.Dataset or a dataset folder's path, got " +
              std::string(py::repr(py::type::of(value))));
}

const std::vector<estimation::EstimateSample>& EstimatesArg(
    py::handle value, std::optional<std::vector<estimation::EstimateSample>>* storage) {
  if (py::isinstance<Estimates>(value)) return value.cast<const Estimates&>().samples;
  if (PyUnicode_Check(value.ptr()) || py::hasattr(value, "__fspath__")) {
    storage->emplace(estimation::ReadEstimates(PathArg(value, "estimates")));
    return **storage;
  }
  throw Error("estimates: expected an oat.Estimates or an estimates CSV's path, got " +
              std::string(py::repr(py::type::of(value))));
}

void BindDataset(py::module_& m) {
  using sensor::FeatureFrame;
  using sensor::GroundTruthSample;
  using sensor::ImuSample;
  using sensor::Landmark;
  using sensor::PoseMeasurement;
  py::class_<Dataset> cls(m, "Dataset",
                          "A recording: the IMU, stereo feature frames (or pose measurements), the "
                          "ground truth, the landmarks and the calibration, as `oat simulate` "
                          "writes them (docs/file_formats.md). Array attributes are read-only "
                          "numpy views of the recording (no copy), valid while it lives.");
  const auto imu = [](const Dataset& d) -> const auto& { return d.data.imu; };
  DefView(cls, "imu_t", imu, &ImuSample::t, {}, "IMU sample times (M,) [s].");
  DefView(cls, "gyro", imu, &ImuSample::gyro, {3}, "Gyroscope readings (M, 3) [rad/s].");
  DefView(cls, "accel", imu, &ImuSample::accel, {3}, "Accelerometer readings (M, 3) [m/s^2].");
  DefView(
      cls, "frame_t", [](const Dataset& d) -> const auto& { return d.data.frames; },
      &FeatureFrame::t, {}, "Camera frame times (F,) [s] (stereo mode).");
  cls.def_property_readonly(
         "mode", [](const Dataset& d) { return sensor::SensorModeName(d.data.calibration.mode); },
         "'stereo' or 'pose'.")
      .def_property_readonly(
          "calibration", [](const Dataset& d) { return d.data.calibration; },
          "The rig (a Calibration; T_IC_true and the estimator's initial guess T_IC_initial).")
      .def_property_readonly(
          "metadata", [](const Dataset& d) { return FromYamlNode(d.data.metadata); },
          "Provenance, as calibration.yaml's metadata: holds it: what `oat simulate` recorded "
          "for a dataset read from a folder; empty for one simulated here.")
      .def_property_readonly(
          "tracking",
          [](const Dataset& d) -> py::object {
            if (!d.tracking) return py::none();
            return TrackingDict(*d.tracking);
          },
          "How closely the simulated vehicle flew the plan (positions [m], yaw [rad], rotor "
          "speeds [rad/s]); None for a dataset read from a folder.")
      .def_property_readonly(
          "camera_effects",
          [](const Dataset& d) -> py::object {
            if (!d.camera_effects) return py::none();
            return RecordDict(*d.camera_effects);
          },
          "What the simulated camera's effects did over the flight (median and 90th-percentile "
          "smear [px], shares of tracks lost and observations mismatched, the time offset at "
          "the first frame [s]; docs/simulation.md, \"Camera effects\"); None when no effect "
          "was on, or for a dataset read from a folder (its camera_truth.csv has the frames).")
      .def_property_readonly(
          "features",
          [](const Dataset& d) {
            size_t count = 0;
            for (const FeatureFrame& f : d.data.frames) count += f.observations.size();
            const auto n = static_cast<py::ssize_t>(count);
            py::array_t<long> frame(n), camera(n);
            py::array_t<double> t(n);
            py::array_t<std::uint64_t> id(n);
            py::array_t<double> pixel({n, py::ssize_t{2}});
            py::ssize_t k = 0;
            for (size_t i = 0; i < d.data.frames.size(); ++i) {
              for (const sensor::FeatureObservation& o : d.data.frames[i].observations) {
                frame.mutable_at(k) = static_cast<long>(i);
                t.mutable_at(k) = d.data.frames[i].t;
                camera.mutable_at(k) = o.camera;
                id.mutable_at(k) = o.landmark_id;
                pixel.mutable_at(k, 0) = o.pixel.x();
                pixel.mutable_at(k, 1) = o.pixel.y();
                ++k;
              }
            }
            py::dict fields;
            fields["frame"] = frame;
            fields["t"] = t;
            fields["camera"] = camera;
            fields["landmark_id"] = id;
            fields["pixel"] = pixel;
            return Namespace(fields);
          },
          "Every feature observation, one row each (arrays, copies): frame (index into "
          "frame_t), t [s], camera (0 left, 1 right), landmark_id and pixel (u, v) [px].")
      .def_property_readonly(
          "poses",
          [](py::object self) {
            const auto& poses = self.cast<const Dataset&>().data.poses;
            py::dict fields;
            fields["t"] = MemberView(poses, &PoseMeasurement::t, {}, self);
            fields["p_WC"] = MemberView(poses, &PoseMeasurement::p_WC, {3}, self);
            fields["q_WC"] = QuaternionView(poses, &PoseMeasurement::q_WC, self);
            return Namespace(fields);
          },
          "Pose measurements (pose mode): t [s], p_WC [m], q_WC (x, y, z, w) (views).")
      .def_property_readonly(
          "ground_truth",
          [](py::object self) {
            const auto& truth = self.cast<const Dataset&>().data.ground_truth;
            py::dict fields;
            fields["t"] = MemberView(truth, &GroundTruthSample::t, {}, self);
            fields["p_WI"] = MemberView(truth, &GroundTruthSample::p_WI, {3}, self);
            fields["q_WI"] = QuaternionView(truth, &GroundTruthSample::q_WI, self);
            fields["v_W"] = MemberView(truth, &GroundTruthSample::v_W, {3}, self);
            fields["a_W"] = MemberView(truth, &GroundTruthSample::a_W, {3}, self);
            fields["omega_I"] = MemberView(truth, &GroundTruthSample::omega_I, {3}, self);
            fields["b_g"] = MemberView(truth, &GroundTruthSample::b_g, {3}, self);
            fields["b_a"] = MemberView(truth, &GroundTruthSample::b_a, {3}, self);
            return Namespace(fields);
          },
          "The ground truth (views): t [s], p_WI [m], q_WI (x, y, z, w), v_W [m/s], a_W "
          "[m/s^2], omega_I [rad/s], b_g [rad/s], b_a [m/s^2].")
      .def_property_readonly(
          "landmarks",
          [](py::object self) {
            const auto& landmarks = self.cast<const Dataset&>().data.landmarks;
            py::array_t<std::uint64_t> id(static_cast<py::ssize_t>(landmarks.size()));
            for (size_t i = 0; i < landmarks.size(); ++i) {
              id.mutable_at(static_cast<py::ssize_t>(i)) = landmarks[i].id;
            }
            py::dict fields;
            fields["id"] = id;
            fields["p_W"] = MemberView(landmarks, &Landmark::p_W, {3}, self);
            return Namespace(fields);
          },
          "The map: id (a copy) and p_W [m] (a view).")
      .def(
          "write",
          [](const Dataset& d, py::handle folder) {
            const std::string path = PathArg(folder, "folder");
            py::gil_scoped_release release;
            sensor::WriteDataset(path, d.data);
          },
          py::arg("folder"),
          "Writes the dataset folder (as one unit: an existing dataset there is replaced "
          "whole or not at all).")
      .def("__repr__", [](const Dataset& d) {
        const double t0 = d.data.imu.empty() ? 0.0 : d.data.imu.front().t;
        const double t1 = d.data.imu.empty() ? 0.0 : d.data.imu.back().t;
        return "Dataset(" + sensor::SensorModeName(d.data.calibration.mode) + ", " +
               std::to_string(d.data.imu.size()) + " IMU samples over " + ToString(t1 - t0) +
               " s, " + std::to_string(d.data.frames.size()) + " frames, " +
               std::to_string(d.data.poses.size()) + " poses, " +
               std::to_string(d.data.landmarks.size()) + " landmarks)";
      });

  m.def(
      "read_dataset",
      [](py::handle folder) {
        const std::string path = PathArg(folder, "folder");
        py::gil_scoped_release release;
        return Dataset{sensor::ReadDataset(path), std::nullopt, std::nullopt};
      },
      py::arg("folder"), "Reads a dataset folder (what `oat simulate` writes).");
  m.def(
      "simulate",
      [](const FlatTrajectory<double>& trajectory, py::handle options, py::handle rig,
         py::kwargs fields) {
        sim::SimulationOptions o = ToOptions<sim::SimulationOptions>(options, fields);
        if (!rig.is_none()) o.FlyRig(ToOptions<sensor::Calibration>(rig));
        py::gil_scoped_release release;
        sim::SimulationResult result = sim::Simulate(trajectory, o);
        return Dataset{std::move(result.dataset), result.tracking, result.camera_effects};
      },
      py::arg("trajectory"), py::arg("options") = py::none(), py::arg("rig") = py::none(),
      "Flies `trajectory` in the MuJoCo quadrotor under the geometric controller and records "
      "the sensors, as `oat simulate` does: options is a SimulationOptions or dict, keyword "
      "arguments override its fields (seed=..., sensor='pose', landmarks_per_frame=...). rig "
      "(a Calibration or dict, as `oat simulate --rig`) replaces the simulated rig: its "
      "sensors, true T_IC and prior (the camera's exposure, line time and lens stay the "
      "options' or the preset's where the rig gives none); the guess is drawn from that prior. "
      "Returns a Dataset. "
      "The GIL is released while it runs.");
}

void BindEstimates(py::module_& m) {
  using estimation::EstimateSample;
  py::class_<Estimates> cls(m, "Estimates",
                            "An estimator's output: one estimate per camera (or pose) time, with "
                            "its 22 x 22 marginal covariance in the tangent order p_WI, q_WI, v_W, "
                            "b_g, b_a, p_IC, q_IC, t_d (docs/file_formats.md). Array attributes "
                            "are read-only views.");
  const auto samples = [](const Estimates& e) -> const auto& { return e.samples; };
  DefView(cls, "t", samples, &EstimateSample::t, {}, "Times (K,) [s].");
  DefView(cls, "p_WI", samples, &EstimateSample::p_WI, {3}, "Positions (K, 3) [m].");
  DefQuaternionView(cls, "q_WI", samples, &EstimateSample::q_WI, "Attitudes (K, 4), x, y, z, w.");
  DefView(cls, "v_W", samples, &EstimateSample::v_W, {3}, "Velocities (K, 3) [m/s].");
  DefView(cls, "b_g", samples, &EstimateSample::b_g, {3}, "Gyroscope biases (K, 3) [rad/s].");
  DefView(cls, "b_a", samples, &EstimateSample::b_a, {3}, "Accelerometer biases (K, 3) [m/s^2].");
  DefView(cls, "p_IC", samples, &EstimateSample::p_IC, {3}, "Camera positions in I (K, 3) [m].");
  DefQuaternionView(cls, "q_IC", samples, &EstimateSample::q_IC,
                    "Camera attitudes in I (K, 4), x, y, z, w.");
  DefView(cls, "t_d", samples, &EstimateSample::t_d, {},
          "Camera-IMU time offsets (K,) [s]: a frame stamped t was taken at IMU time t + t_d.");
  // Eigen stores each 22 x 22 matrix column-major; it is symmetric, so its rows read the same.
  DefView(cls, "covariance", samples, &EstimateSample::covariance,
          {estimation::kEstimateDim, estimation::kEstimateDim}, "Covariances (K, 22, 22).");
  cls.def_property_readonly(
         "estimator", [](const Estimates& e) { return e.estimator; },
         "'msckf', 'pose_ekf', 'batch', or 'file' (read from a CSV).")
      .def_property_readonly(
          "report", [](const Estimates& e) { return e.report; }, "The run's one-line summary.")
      .def_property_readonly(
          "warnings", [](const Estimates& e) { return e.warnings; }, "The run's warnings.")
      .def_property_readonly(
          "batch",
          [](const Estimates& e) -> py::object {
            if (!e.batch) return py::none();
            return BatchDict(*e.batch);
          },
          "The batch solve's outcome (status, iterations, costs, times [s]); None for a "
          "filter.")
      .def("__len__", [](const Estimates& e) { return e.samples.size(); })
      .def(
          "write",
          [](const Estimates& e, py::handle path) {
            estimation::WriteEstimates(PathArg(path, "path"), e.samples);
          },
          py::arg("path"), "Writes the estimates CSV (what `oat estimate -o` writes).")
      .def("__repr__", [](const Estimates& e) {
        return "Estimates(" + e.estimator + ", " + std::to_string(e.samples.size()) + " estimates)";
      });

  m.def(
      "read_estimates",
      [](py::handle path) {
        return Estimates{
            estimation::ReadEstimates(PathArg(path, "path")), "file", "", {}, std::nullopt};
      },
      py::arg("path"), "Reads an estimates CSV.");
  m.def(
      "estimate",
      [](py::handle dataset, const std::string& estimator, py::handle options,
         bool calibrate_extrinsics, py::handle rig, py::kwargs fields) {
        estimation::EstimatorOptions o = ToOptions<estimation::EstimatorOptions>(options, fields);
        o.estimator = ParseEnum<estimation::EstimatorKind>(estimator, "estimator");
        if (!calibrate_extrinsics) {
          o.msckf.calibrate_extrinsics = false;
          o.pose_ekf.calibrate_extrinsics = false;
          o.batch.calibrate_extrinsics = false;
        }
        std::optional<sensor::Dataset> storage;
        const sensor::Dataset* data = &DatasetArg(dataset, &storage);
        std::optional<sensor::Dataset> with_rig;
        if (!rig.is_none()) {
          // As `oat estimate --rig`: the estimator's rig, the dataset's measurements.
          with_rig = *data;
          sensor::ReplaceRig(&*with_rig, ToOptions<sensor::Calibration>(rig), "rig");
          data = &*with_rig;
        }
        Estimates out;
        {
          py::gil_scoped_release release;
          estimation::EstimatorRun run = estimation::RunEstimator(*data, o);
          const bool batch = o.estimator == estimation::EstimatorKind::kBatch;
          out.estimator = batch                                     ? "batch"
                          : run.mode == sensor::SensorMode::kStereo ? "msckf"
                                                                    : "pose_ekf";
          out.samples = std::move(run.estimates);
          out.report = run.report;
          out.warnings = run.warnings;
          if (batch) out.batch = run.batch;
        }
        return out;
      },
      py::arg("dataset"), py::arg("estimator") = "filter", py::arg("options") = py::none(),
      py::arg("calibrate_extrinsics").noconvert() = true, py::arg("rig") = py::none(),
      "Runs an estimator on a Dataset or a dataset folder, as `oat estimate` does (rig, a "
      "Calibration or dict, replaces the dataset's rig as `oat estimate --rig` does): "
      "estimator='filter' (the MSCKF on stereo data, the pose EKF on pose data) or 'batch' "
      "(the Ceres batch estimator); options is an EstimatorOptions or dict, keyword "
      "arguments override its fields (max_clones=..., batch={'robust_loss': 'huber'}). "
      "calibrate_extrinsics=False fixes T_IC at its initial guess. It starts from the ground "
      "truth at the first frame with zero biases. The GIL is released while it runs.");
}

void BindEvaluation(py::module_& m) {
  using estimation::ErrorSample;
  py::class_<Errors> cls(m, "Evaluation",
                         "The errors of estimates against the ground truth: per estimate (views) "
                         "and their summary.");
  const auto samples = [](const Errors& e) -> const auto& { return e.evaluation.samples; };
  DefView(cls, "t", samples, &ErrorSample::t, {}, "Times (K,) [s].");
  DefView(cls, "position_error", samples, &ErrorSample::position_error, {3},
          "Estimated minus true p_WI (K, 3) [m].");
  DefView(cls, "orientation_error", samples, &ErrorSample::orientation_error, {},
          "Attitude error angle (K,) [rad].");
  DefView(cls, "velocity_error", samples, &ErrorSample::velocity_error, {3},
          "Estimated minus true v_W (K, 3) [m/s].");
  DefView(cls, "p_IC_error", samples, &ErrorSample::p_IC_error, {3},
          "Estimated minus true p_IC (K, 3) [m].");
  DefView(cls, "p_IC_error_norm", samples, &ErrorSample::p_IC_error_norm, {},
          "|p_IC error| (K,) [m].");
  DefView(cls, "q_IC_error", samples, &ErrorSample::q_IC_error, {},
          "Extrinsic attitude error angle (K,) [rad].");
  DefView(cls, "nees_pose", samples, &ErrorSample::nees_pose, {}, "NEES of the 6-DoF pose (K,).");
  DefView(cls, "t_d_error", samples, &ErrorSample::t_d_error, {},
          "Estimated minus true camera-IMU time offset (K,) [s].");
  cls.def_property_readonly(
         "summary",
         [](const Errors& e) {
           const estimation::EvaluationSummary& s = e.evaluation.summary;
           py::dict out = RecordDict(s);
           out["report"] = s.BriefReport();
           return out;
         },
         "samples, RMS position [m] and orientation [rad] errors, final position and T_IC "
         "errors [m, rad], sum of squared p_IC errors [m^2] (the paper's Table I), mean "
         "NEES of the pose and of T_IC, the final t_d error [s] and mean NEES of t_d (nan "
         "where t_d was not estimated), and report (one line).")
      .def_property_readonly(
          "nees_extrinsics",
          [](const Errors& e) {
            const auto& samples = e.evaluation.samples;
            py::array_t<double> out(static_cast<py::ssize_t>(samples.size()));
            for (size_t i = 0; i < samples.size(); ++i) {
              out.mutable_at(static_cast<py::ssize_t>(i)) =
                  samples[i].has_nees_extrinsics ? samples[i].nees_extrinsics : NAN;
            }
            return out;
          },
          "NEES of T_IC (K,) (a copy), NaN where T_IC was not estimated.")
      .def(
          "write",
          [](const Errors& e, py::handle path) {
            estimation::WriteErrors(PathArg(path, "path"), e.evaluation);
          },
          py::arg("path"), "Writes the errors CSV (what `oat evaluate -o` writes).")
      .def("__repr__", [](const Errors& e) {
        return "Evaluation(" + e.evaluation.summary.BriefReport() + ")";
      });

  m.def(
      "evaluate",
      [](py::handle estimates, py::handle dataset) {
        std::optional<std::vector<estimation::EstimateSample>> estimate_storage;
        const auto& samples = EstimatesArg(estimates, &estimate_storage);
        std::optional<sensor::Dataset> storage;
        const sensor::Dataset& data = DatasetArg(dataset, &storage);
        py::gil_scoped_release release;
        return Errors{estimation::EvaluateEstimates(samples, data)};
      },
      py::arg("estimates"), py::arg("dataset"),
      "Errors and NEES of estimates (an Estimates or an estimates CSV's path) against the "
      "ground truth of a dataset (a Dataset or a folder), as `oat evaluate` computes them.");
}

}  // namespace

void BindRigs(py::module_& m) {
  m.def(
      "import_kalibr",
      [](py::handle camchain, py::handle imu, py::handle base) {
        const std::string c = PathArg(camchain, "camchain");
        const std::string i = PathArg(imu, "imu");
        const sensor::Calibration b =
            base.is_none() ? sensor::Calibration{} : ToOptions<sensor::Calibration>(base);
        return sensor::ImportKalibrFiles(c, i, b);
      },
      py::arg("camchain"), py::arg("imu"), py::arg("base") = py::none(),
      "A rig (Calibration) from Kalibr's camchain (or OpenVINS's kalibr_imucam_chain.yaml) "
      "and IMU file, as `oat rig import --kalibr` reads them: T_IC = cam0's T_cam_imu^-1, as "
      "extrinsics.initial and .true; what Kalibr does not give (camera rate, pixel noise, "
      "prior sigma) from `base` (a Calibration or dict), else the defaults.");
  m.def(
      "export_kalibr",
      [](py::handle rig, const std::string& extrinsics) {
        const sensor::ExportedExtrinsics which =
            extrinsics == "initial" ? sensor::ExportedExtrinsics::kInitial
            : extrinsics == "true"
                ? sensor::ExportedExtrinsics::kTrue
                : throw Error("extrinsics = '" + extrinsics + "': expected initial or true");
        const sensor::KalibrFiles files =
            sensor::ExportKalibr(ToOptions<sensor::Calibration>(rig), which);
        return py::make_tuple(files.camchain, files.imu);
      },
      py::arg("rig"), py::arg("extrinsics") = "initial",
      "Kalibr's files of a rig, as `oat rig export --kalibr` writes them: (camchain text, imu "
      "text), with T_cam_imu = T_IC^-1 of extrinsics.initial (or 'true').");
  m.def(
      "calibrated_rig",
      [](const Estimates& estimates, py::handle rig) {
        if (estimates.samples.empty()) throw Error("calibrated_rig: the estimates are empty");
        const estimation::CalibratedRig c =
            estimation::Calibrate(ToOptions<sensor::Calibration>(rig), estimates.samples.back());
        YAML::Node origin;
        origin["estimator"] = estimates.estimator;
        py::dict out;
        out["rig"] = py::cast(c.rig);
        out["t"] = c.t;
        out["sigma_p_IC"] = Eigen::Vector3d(c.sigma_p_IC);
        out["sigma_q_IC"] = Eigen::Vector3d(c.sigma_q_IC);
        out["covariance"] = Eigen::MatrixXd(c.covariance);
        out["text"] = estimation::CalibratedRigText(c, origin);
        return Namespace(out);
      },
      py::arg("estimates"), py::arg("rig"),
      "The calibration's result as a rig, as `oat estimate --calibrated` writes it: `rig` (the "
      "one estimated with, e.g. dataset.calibration) with the last estimate's T_IC as its "
      "guess and its largest sigma per axis as the prior. A namespace of rig (a Calibration), "
      "t [s], sigma_p_IC [m], sigma_q_IC [rad], covariance (6 x 6, p_IC then q_IC) and text "
      "(the file, which --rig reads).");
}

void BindSensing(py::module_& m) {
  BindDataset(m);
  BindEstimates(m);
  BindEvaluation(m);
  BindRigs(m);
}

}  // namespace oat::python
