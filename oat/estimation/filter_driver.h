#pragma once

/// The filter driver shared by the MSCKF and the pose EKF (OpenVINS' VioManager): it owns
/// the state, the IMU propagator, the queue of exteroceptive measurements and their time
/// order, checks every value fed, and hands each measurement, once the state is propagated
/// to its time, to the filter's updater. docs/estimation.md ("Filter driver") has the
/// picture.
///
///     FilterDriver<PoseUpdater> filter(calibration, options, initial);   // = PoseEkf
///     filter.AddImu(sample);              // any interleaving, each stream in time order
///     filter.AddMeasurement(pose);
///     filter.Finish();                    // the measurements after the last IMU sample
///     const PoseEkfSummary summary = filter.summary();
///
/// Streaming rules, the same for every updater: AddImu and AddMeasurement may be interleaved
/// freely, but each stream must be in strictly increasing time (Error otherwise). A
/// measurement is processed as soon as IMU samples reach its time; Finish() processes the
/// rest by holding the last sample. Measurements before the initial time are skipped
/// (counted). Every value fed is checked — the time here, the rest by the updater's Check —
/// and a bad one throws Error naming it.
///
/// Camera time (an updater whose options declare CalibratesTimeOffset(), the MSCKF): a
/// frame stamped t was taken at IMU time t + t_d (the rig's camera.timeshift_cam_imu,
/// docs/math.md §10), so it is processed there, at t + t̂_d with the state's current t̂_d
/// (the rig's value when held fixed; exactly t when it is 0): it waits in the queue until
/// the IMU reaches that time, and the state's time, the clone and the estimate are there.
/// With t_d estimated, t̂_d moves between frames; a frame whose t + t̂_d is not after the
/// time of the frame before it (t̂_d fell by more than the frames' spacing) is skipped,
/// counted and warned about rather than clamped to the filter's time: the filter cannot go
/// back, and a clamped frame would give a second clone and estimate at one time. At the
/// end of the data, a frame whose stamp the IMU covers but whose t + t̂_d it does not (the
/// offset carried it past the last sample) is skipped and warned about too.
///
/// An updater (the MeasurementUpdater concept below) is a class that names its options,
/// measurement and summary types, checks a measurement's values, and updates the state with
/// one measurement at the state's time. Two exist: StereoFrameUpdater (msckf.h) and
/// PoseUpdater (pose_ekf.h).

#include <cmath>
#include <concepts>
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "oat/common/error.h"
#include "oat/estimation/estimate.h"
#include "oat/estimation/propagator.h"
#include "oat/estimation/state.h"
#include "oat/sensor/calibration.h"
#include "oat/sensor/dataset.h"
#include "oat/sensor/measurements.h"

namespace oat::estimation {

/// Called as a filter takes each measurement: its time and the last measurement's [s], for a
/// command's progress line. It must not throw.
using FilterProgress = std::function<void(double t, double t_end)>;

/// What every filter run reports; a filter's summary extends it with its updater's counts.
struct FilterSummary {
  long imu_samples = 0;
  long measurements_processed = 0;
  /// Before the initial time, or (camera frames) behind the filter's time as t̂_d moved.
  long measurements_skipped = 0;
  long updates = 0;           ///< EKF updates applied
  long updates_rejected = 0;  ///< EKF updates refused (non-finite or negative variance)
  long imu_gaps = 0;
  double longest_imu_gap = 0.0;  ///< [s]
  long extrapolations = 0;       ///< measurements reached by holding the last IMU sample
  std::vector<std::string> warnings;

  /// Keeps `message` unless kMaxWarnings are kept already (later ones are only counted
  /// where they arise).
  void Warn(std::string message);
  /// "U updates (R refused), G IMU gaps, W warnings": the end of every BriefReport.
  std::string BriefCounts() const;
};

/// What the driver needs of an updater U (see the header comment):
///
/// - U::Options with the state's `prior`, `calibrate_extrinsics`, the `propagation`
///   options and Validate(); U::Measurement with its time `t`; U::Summary derived from
///   FilterSummary; U::kFilterName ("MSCKF") and U::kMeasurementName ("feature frame")
///   for messages;
/// - a constructor from the calibration and the options (both already validated);
/// - first_estimates_jacobians(): whether the propagation uses first estimates;
/// - Check(z, where): throws Error naming a bad value of z, prefixed by `where`;
/// - Update(z, state, summary): processes z with the state propagated to its time (z.t, or
///   z.t + t̂_d for camera frames: header comment), counting in *summary (updates,
///   rejections, warnings);
/// - optionally SetGyro(ω): given the gyroscope reading at the measurement's time
///   (Propagator::GyroAt) before each Update;
/// - optionally Options::CalibratesTimeOffset(): the measurements are camera frames, stamped
///   on the camera's clock; the driver applies the rig's time offset (header comment) and,
///   if it returns true, the state estimates it.
template <typename U>
concept MeasurementUpdater = std::derived_from<typename U::Summary, FilterSummary> &&
    std::constructible_from<U, const sensor::Calibration&, const typename U::Options&> &&
    requires(U& updater, const U& const_updater, const typename U::Options& options,
             const typename U::Measurement& z, const std::string& where, State* state,
             typename U::Summary* summary) {
  { U::kFilterName } -> std::convertible_to<std::string_view>;
  { U::kMeasurementName } -> std::convertible_to<std::string_view>;
  { options.prior } -> std::convertible_to<PriorStdDevs>;
  { options.calibrate_extrinsics } -> std::convertible_to<bool>;
  { options.propagation } -> std::convertible_to<PropagatorOptions>;
  options.Validate();
  { z.t } -> std::convertible_to<double>;
  { const_updater.first_estimates_jacobians() } -> std::convertible_to<bool>;
  const_updater.Check(z, where);
  updater.Update(z, state, summary);
};

template <MeasurementUpdater Updater>
class FilterDriver {
 public:
  using Options = typename Updater::Options;
  using Measurement = typename Updater::Measurement;
  using Summary = typename Updater::Summary;

  /// Throws Error for an invalid calibration or options (in that order), for what the
  /// updater refuses (a non-positive noise σ), or a non-finite initial state.
  FilterDriver(const sensor::Calibration& calibration, const Options& options,
               const InitialState& initial);

  /// Buffers a sample (Error for a non-finite value or a time not after the previous
  /// sample's) and processes the measurements it reaches.
  void AddImu(const sensor::ImuSample& sample);
  /// Checks the measurement (Error for a non-finite or non-increasing time, or what the
  /// updater's Check refuses); skips it if it is before the initial time (its capture time
  /// z.t + t̂_d, for camera frames), else queues it and processes what the IMU reaches.
  void AddMeasurement(const Measurement& z);
  /// Processes the measurements still waiting for IMU data.
  void Finish();
  /// Feeds `imu` and `measurements` merged in time order (an IMU sample before a measurement
  /// at the same time), then Finish(). `progress` sees each measurement's time and the last's.
  void Run(const std::vector<sensor::ImuSample>& imu, const std::vector<Measurement>& measurements,
           const FilterProgress& progress = {});

  /// One estimate per processed measurement, in time order, after its update.
  const std::vector<EstimateSample>& estimates() const { return estimates_; }
  const State& state() const { return state_; }
  /// The updater's and the driver's counts with the propagator's; its warnings first.
  Summary summary() const;

 private:
  void ProcessReady(bool finishing);
  /// The IMU time at which z is processed: z.t + t̂_d (z.t for a filter without a time
  /// offset, whose state's t_d stays 0).
  double ProcessingTime(const Measurement& z) const { return z.t + state_.t_d; }

  Updater updater_;  // before propagator_, which is built with its FEJ choice
  State state_;
  Propagator propagator_;
  std::vector<Measurement> pending_;  ///< waiting for IMU data, from pending_begin_ on
  std::size_t pending_begin_ = 0;
  long measurements_added_ = 0;
  double last_measurement_t_ = -1e300;
  std::vector<EstimateSample> estimates_;
  Summary summary_;
};

/// Throws Error unless `dataset` is of the `mode` sensor and has IMU samples, worded for
/// `caller` ("RunMsckf") running `filter_name` ("MSCKF"), with `hint` ("use RunPoseEkf for
/// pose data") for the wrong sensor.
void CheckDatasetFor(const sensor::Dataset& dataset, sensor::SensorMode mode,
                     std::string_view filter_name, std::string_view caller, std::string_view hint);

/// A filter (a FilterDriver, or a class derived from one) run over a dataset's IMU samples
/// and `measurements` (FilterDriver::Run): its estimates, and its summary in *summary.
template <typename Filter>
std::vector<EstimateSample> RunFilter(const sensor::Dataset& dataset,
                                      const typename Filter::Options& options,
                                      const InitialState& initial,
                                      const std::vector<typename Filter::Measurement>& measurements,
                                      typename Filter::Summary* summary,
                                      const FilterProgress& progress = {}) {
  Filter filter(dataset.calibration, options, initial);
  filter.Run(dataset.imu, measurements, progress);
  if (summary != nullptr) *summary = filter.summary();
  return filter.estimates();
}

// ---- implementation (instantiated once, in msckf.cc and pose_ekf.cc) ----

namespace internal {

/// `calibration` after validating it and then `options`, for the driver's initialiser list.
template <typename Options>
const sensor::Calibration& ValidatedSetup(const sensor::Calibration& calibration,
                                          const Options& options) {
  calibration.Validate();
  options.Validate();
  return calibration;
}

/// The time offset of the driver's state: the rig's, applied (and estimated if asked) for an
/// updater whose options declare CalibratesTimeOffset(); none for the others (a pose
/// sensor's stamps are the IMU's).
template <typename Options>
TimeOffsetSetup TimeOffsetOf(const sensor::Calibration& calibration, const Options& options) {
  if constexpr (requires {
                  { options.CalibratesTimeOffset() } -> std::convertible_to<bool>;
                }) {
    return {calibration.TimeOffset(), options.CalibratesTimeOffset(),
            calibration.TimeOffsetPriorStd()};
  } else {
    return {};
  }
}

}  // namespace internal

template <MeasurementUpdater Updater>
FilterDriver<Updater>::FilterDriver(const sensor::Calibration& calibration, const Options& options,
                                    const InitialState& initial)
    : updater_(internal::ValidatedSetup(calibration, options), options),
      state_(initial, options.prior, calibration.prior_std_p_IC, calibration.prior_std_q_IC,
             options.calibrate_extrinsics, internal::TimeOffsetOf(calibration, options)),
      propagator_(calibration, options.propagation, updater_.first_estimates_jacobians()) {
  if (!state_.IsFinite()) {
    throw Error(std::string(Updater::kFilterName) + ": the initial state is not finite");
  }
}

template <MeasurementUpdater Updater>
void FilterDriver<Updater>::AddImu(const sensor::ImuSample& sample) {
  propagator_.AddImu(sample);
  ProcessReady(false);
}

template <MeasurementUpdater Updater>
void FilterDriver<Updater>::AddMeasurement(const Measurement& z) {
  // Appended piecewise: GCC 12 warns falsely (-Warray-bounds) on " " + std::string(...).
  std::string where(Updater::kMeasurementName);
  where += ' ';
  where += std::to_string(measurements_added_);
  where += " (t = ";
  where += ToString(z.t);
  where += ')';
  if (!std::isfinite(z.t)) ThrowFieldError(where + ": t", z.t, "must be a finite number");
  if (!(z.t > last_measurement_t_)) {
    std::string message = where + ": timestamps out of order: t = " + ToString(z.t);
    message += " must be greater than the previous ";
    message += Updater::kMeasurementName;
    message += "'s t = " + ToString(last_measurement_t_);
    throw Error(message);
  }
  updater_.Check(z, where);
  ++measurements_added_;
  last_measurement_t_ = z.t;
  // Before the first measurement is processed, the state's time is the initial time.
  if (estimates_.empty() && ProcessingTime(z) < state_.t) {
    ++summary_.measurements_skipped;
    return;
  }
  pending_.push_back(z);
  ProcessReady(false);
}

template <MeasurementUpdater Updater>
void FilterDriver<Updater>::Finish() {
  ProcessReady(true);
}

template <MeasurementUpdater Updater>
void FilterDriver<Updater>::Run(const std::vector<sensor::ImuSample>& imu,
                                const std::vector<Measurement>& measurements,
                                const FilterProgress& progress) {
  std::size_t i = 0, k = 0;
  while (i < imu.size() || k < measurements.size()) {
    if (k == measurements.size() || (i < imu.size() && imu[i].t <= measurements[k].t)) {
      AddImu(imu[i++]);
    } else {
      AddMeasurement(measurements[k++]);
      if (progress) progress(measurements[k - 1].t, measurements.back().t);
    }
  }
  Finish();
}

template <MeasurementUpdater Updater>
void FilterDriver<Updater>::ProcessReady(bool finishing) {
  while (pending_begin_ < pending_.size()) {
    const Measurement& z = pending_[pending_begin_];
    const double t = ProcessingTime(z);  // with t̂_d as the frames before z left it
    if (!(finishing || t <= state_.t || propagator_.Covers(t))) break;
    if (!estimates_.empty() && !(t > state_.t)) {
      // t̂_d fell by more than the frames' spacing (header comment).
      ++summary_.measurements_skipped;
      std::string message(Updater::kMeasurementName);
      message += " at t = " + ToString(z.t);
      message += ": skipped, its capture time t + t_d = " + ToString(t);
      message += " s is not after the filter's time " + ToString(state_.t);
      message += " s (the estimated t_d fell by more than the frames' spacing)";
      summary_.Warn(std::move(message));
      ++pending_begin_;
      continue;
    }
    if (finishing && t > z.t && propagator_.Covers(z.t) && !propagator_.Covers(t)) {
      // The offset carried the frame past the recording's last IMU sample: its estimate would
      // be extrapolated, at a time the ground truth does not reach either.
      ++summary_.measurements_skipped;
      std::string message(Updater::kMeasurementName);
      message += " at t = " + ToString(z.t);
      message += ": skipped, its capture time t + t_d = " + ToString(t);
      message += " s is after the last IMU sample at " + ToString(propagator_.latest_time());
      message += " s";
      summary_.Warn(std::move(message));
      ++pending_begin_;
      continue;
    }
    propagator_.PropagateTo(t, &state_);
    // An updater that reads the gyroscope at the measurement's time (the blur-aware MSCKF,
    // and the MSCKF's time-offset Jacobian) declares SetGyro.
    if constexpr (requires(Updater & u) { u.SetGyro(Eigen::Vector3d()); }) {
      updater_.SetGyro(propagator_.GyroAt(t));
    }
    updater_.Update(z, &state_, &summary_);
    ++summary_.measurements_processed;
    estimates_.push_back(state_.Estimate());
    ++pending_begin_;
  }
  if (pending_begin_ == pending_.size()) {
    pending_.clear();
    pending_begin_ = 0;
  }
}

template <MeasurementUpdater Updater>
typename FilterDriver<Updater>::Summary FilterDriver<Updater>::summary() const {
  Summary s = summary_;
  const PropagationStats& p = propagator_.stats();
  s.imu_samples = p.imu_samples;
  s.imu_gaps = p.gaps;
  s.longest_imu_gap = p.longest_gap;
  s.extrapolations = p.extrapolations;
  s.warnings.insert(s.warnings.begin(), p.warnings.begin(), p.warnings.end());
  return s;
}

}  // namespace oat::estimation
