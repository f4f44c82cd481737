#include "oat/estimation/msckf.h"

#include <cmath>

#include "oat/common/error.h"

namespace oat::estimation {
namespace {

double PixelSigma(const sensor::Calibration& calibration, const MsckfOptions& options) {
  const double sigma = calibration.pixel_noise * options.pixel_noise_scale;
  if (!(sigma > 0.0)) {
    ThrowFieldError("camera.pixel_noise", calibration.pixel_noise,
                    "the MSCKF needs a positive pixel σ to weight its measurements");
  }
  return sigma;
}

const MsckfOptions& Validated(const sensor::Calibration& calibration, const MsckfOptions& options) {
  calibration.Validate();
  options.Validate();
  return options;
}

}  // namespace

void MsckfOptions::Validate() const {
  if (max_clones < 2) ThrowFieldError("max_clones", max_clones, "must be >= 2");
  CheckPositive("pixel_noise_scale", pixel_noise_scale);
  prior.Validate("prior");
  propagation.Validate("propagation");
  update.Validate("update");
  if (update.min_track_clones > max_clones) {
    ThrowFieldError("update.min_track_clones", update.min_track_clones,
                    "must be <= max_clones (" + std::to_string(max_clones) + ")");
  }
}

std::string MsckfSummary::BriefReport() const {
  return "MSCKF: " + std::to_string(frames_processed) + " frames (" +
         std::to_string(frames_skipped) + " skipped), " + std::to_string(features_updated) +
         " features used, rejected: " + std::to_string(features_rejected_chi2) + " by chi2, " +
         std::to_string(features_rejected_triangulation) + " by triangulation, " +
         std::to_string(features_too_short) + " too short; " + std::to_string(updates) +
         " updates (" + std::to_string(updates_rejected) + " refused), " +
         std::to_string(imu_gaps) + " IMU gaps, " + std::to_string(warnings.size()) + " warnings";
}

Msckf::Msckf(const sensor::Calibration& calibration, const MsckfOptions& options,
             const InitialState& initial)
    : options_(Validated(calibration, options)),
      state_(initial, options.prior, calibration.prior_std_p_IC, calibration.prior_std_q_IC,
             options.calibrate_extrinsics),
      propagator_(calibration, options.propagation, options.first_estimates_jacobians),
      updater_(calibration, options.update, options.first_estimates_jacobians,
               PixelSigma(calibration, options)) {
  if (!state_.IsFinite()) throw Error("MSCKF: the initial state is not finite");
}

void Msckf::AddImu(const sensor::ImuSample& sample) {
  propagator_.AddImu(sample);
  ProcessReadyFrames(false);
}

void Msckf::AddFrame(const sensor::FeatureFrame& frame) {
  const std::string where =
      "feature frame " + std::to_string(frames_added_) + " (t = " + ToString(frame.t) + ")";
  if (!std::isfinite(frame.t)) ThrowFieldError(where + ": t", frame.t, "must be a finite number");
  if (!(frame.t > last_frame_t_)) {
    throw Error(where + ": timestamps out of order: t = " + ToString(frame.t) +
                " must be greater than the previous frame's t = " + ToString(last_frame_t_));
  }
  for (std::size_t i = 0; i < frame.observations.size(); ++i) {
    const sensor::FeatureObservation& o = frame.observations[i];
    const std::string obs = where + ": observation " + std::to_string(i) + " (landmark " +
                            std::to_string(o.landmark_id) + ")";
    if (o.camera != 0 && o.camera != 1)
      ThrowFieldError(obs + ": camera", o.camera, "must be 0 or 1");
    if (!std::isfinite(o.pixel.x()))
      ThrowFieldError(obs + ": u", o.pixel.x(), "must be a finite number");
    if (!std::isfinite(o.pixel.y()))
      ThrowFieldError(obs + ": v", o.pixel.y(), "must be a finite number");
  }
  ++frames_added_;
  last_frame_t_ = frame.t;
  if (frame.t < state_.t) {
    ++summary_.frames_skipped;
    return;
  }
  pending_.push_back(frame);
  ProcessReadyFrames(false);
}

void Msckf::Finish() { ProcessReadyFrames(true); }

void Msckf::ProcessReadyFrames(bool finishing) {
  while (pending_begin_ < pending_.size()) {
    const sensor::FeatureFrame& frame = pending_[pending_begin_];
    if (!(finishing || frame.t <= state_.t || propagator_.Covers(frame.t))) break;
    propagator_.PropagateTo(frame.t, &state_);
    ProcessFrame(frame);
    ++pending_begin_;
  }
  if (pending_begin_ == pending_.size()) {
    pending_.clear();
    pending_begin_ = 0;
  }
}

void Msckf::ProcessFrame(const sensor::FeatureFrame& frame) {
  const std::uint64_t index = next_frame_++;
  state_.AugmentClone(index);
  for (const sensor::FeatureObservation& o : frame.observations) {
    FeatureTrack& track = tracks_[o.landmark_id];
    track.id = o.landmark_id;
    bool duplicate = false;
    for (auto it = track.observations.rbegin();
         it != track.observations.rend() && it->frame == index; ++it) {
      duplicate = duplicate || it->camera == o.camera;
    }
    if (duplicate) {
      ++summary_.duplicate_observations;
      if (summary_.warnings.size() < kMaxWarnings) {
        summary_.warnings.push_back("frame at t = " + ToString(frame.t) + ": landmark " +
                                    std::to_string(o.landmark_id) + " twice in camera " +
                                    std::to_string(o.camera) + "; kept the first");
      }
      continue;
    }
    track.observations.push_back({index, o.camera, o.pixel});
    ++summary_.observations;
  }
  // Tracks to use now: ended ones, and all seen in the oldest clone of a full window.
  const bool full = state_.num_clones() > options_.max_clones;
  const std::uint64_t oldest = state_.clones.front().frame;
  selected_.clear();
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    const std::vector<TrackObservation>& obs = it->second.observations;
    const bool lost = obs.empty() || obs.back().frame != index;
    const bool in_oldest = full && !obs.empty() && obs.front().frame == oldest;
    if (lost || in_oldest) {
      selected_.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  if (!selected_.empty()) {
    std::vector<const FeatureTrack*> tracks;
    tracks.reserve(selected_.size());
    for (const FeatureTrack& t : selected_) tracks.push_back(&t);
    const UpdateStats stats = updater_.Update(tracks, &state_);
    summary_.features_updated += stats.features_used;
    summary_.features_rejected_chi2 += stats.rejected_chi2;
    summary_.features_rejected_triangulation += stats.rejected_triangulation;
    summary_.features_too_short += stats.rejected_too_short;
    summary_.updates += stats.applied ? 1 : 0;
    if (stats.rejected_nonfinite) {
      ++summary_.updates_rejected;
      if (summary_.warnings.size() < kMaxWarnings) {
        summary_.warnings.push_back("frame at t = " + ToString(frame.t) +
                                    ": update refused (non-finite or negative variance)");
      }
    }
  }
  if (full) state_.MarginalizeOldestClone();
  ++summary_.frames_processed;
  estimates_.push_back(state_.Estimate());
}

MsckfSummary Msckf::summary() const {
  MsckfSummary s = summary_;
  const PropagationStats& p = propagator_.stats();
  s.imu_samples = p.imu_samples;
  s.imu_gaps = p.gaps;
  s.longest_imu_gap = p.longest_gap;
  s.extrapolations = p.extrapolations;
  s.warnings.insert(s.warnings.begin(), p.warnings.begin(), p.warnings.end());
  return s;
}

std::vector<EstimateSample> RunMsckf(const sensor::Dataset& dataset, const MsckfOptions& options,
                                     const InitialState& initial, MsckfSummary* summary) {
  if (dataset.calibration.mode != sensor::SensorMode::kStereo) {
    throw Error("RunMsckf: the dataset's sensor is '" +
                sensor::SensorModeName(dataset.calibration.mode) +
                "', the MSCKF needs 'stereo' (use RunPoseEkf for pose data)");
  }
  if (dataset.imu.empty()) throw Error("RunMsckf: the dataset has no IMU samples");
  Msckf filter(dataset.calibration, options, initial);
  std::size_t i = 0, k = 0;
  while (i < dataset.imu.size() || k < dataset.frames.size()) {
    if (k == dataset.frames.size() ||
        (i < dataset.imu.size() && dataset.imu[i].t <= dataset.frames[k].t)) {
      filter.AddImu(dataset.imu[i++]);
    } else {
      filter.AddFrame(dataset.frames[k++]);
    }
  }
  filter.Finish();
  if (summary != nullptr) *summary = filter.summary();
  return filter.estimates();
}

}  // namespace oat::estimation
