#include "oat/estimation/msckf.h"

#include <cmath>
#include <string>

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

}  // namespace

void MsckfOptions::Validate() const {
  if (max_clones < 2) ThrowFieldError("max_clones", max_clones, "must be >= 2");
  if (max_clones > kMaxClones) {
    ThrowFieldError("max_clones", max_clones,
                    "must be at most " + std::to_string(kMaxClones) +
                        ": the state is 21 + 6 max_clones wide and each frame's update costs its "
                        "square or more (" +
                        std::to_string(kMaxClones) +
                        " clones: " + std::to_string(21 + 6 * kMaxClones) +
                        " wide, 50 times the 11-clone default's cost per frame)");
  }
  CheckPositive("pixel_noise_scale", pixel_noise_scale);
  if (blur_aware) blur_aware->Validate("blur_aware");
  prior.Validate("prior");
  propagation.Validate("propagation");
  update.Validate("update");
  if (update.min_track_clones > max_clones) {
    ThrowFieldError("update.min_track_clones", update.min_track_clones,
                    "must be <= max_clones (" + std::to_string(max_clones) + ")");
  }
}

std::string MsckfSummary::BriefReport() const {
  return "MSCKF: " + std::to_string(measurements_processed) + " frames (" +
         std::to_string(measurements_skipped) + " skipped), " + std::to_string(features_updated) +
         " features used, rejected: " + std::to_string(features_rejected_chi2) + " by chi2, " +
         std::to_string(features_rejected_triangulation) + " by triangulation, " +
         std::to_string(features_too_short) + " too short; " +
         (blurred_observations > 0
              ? std::to_string(blurred_observations) + " observations left out as blurred; "
              : std::string()) +
         BriefCounts();
}

StereoFrameUpdater::StereoFrameUpdater(const sensor::Calibration& calibration,
                                       const MsckfOptions& options)
    : max_clones_(options.max_clones),
      first_estimates_jacobians_(options.first_estimates_jacobians),
      line_time_(options.RollingShutter() ? calibration.LineTime() : 0.0),
      front_end_(calibration, PixelSigma(calibration, options),
                 options.blur_aware.value_or(BlurAwareOptions{})),
      updater_(calibration, options.update, options.first_estimates_jacobians) {}

void StereoFrameUpdater::Check(const sensor::FeatureFrame& frame, const std::string& where) const {
  CheckFeatureFrame(frame, where);
}

void CheckFeatureFrame(const sensor::FeatureFrame& frame, const std::string& where) {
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
}

void StereoFrameUpdater::Update(const sensor::FeatureFrame& frame, State* state,
                                MsckfSummary* summary) {
  const std::uint64_t index = next_frame_++;
  const Eigen::Vector3d omega_I = gyro_ - state->imu.b_g;  // at the frame's capture time
  state->AugmentClone(index, omega_I);
  const Eigen::Vector3d omega_C = front_end_.blur_aware()
                                      ? Eigen::Vector3d(state->T_IC.q.conjugate() * omega_I)
                                      : Eigen::Vector3d::Zero();
  IdealObservation ideal;
  for (const sensor::FeatureObservation& o : frame.observations) {
    FeatureTrack& track = tracks_[o.landmark_id];
    track.id = o.landmark_id;
    bool duplicate = false;
    for (auto it = track.observations.rbegin();
         it != track.observations.rend() && it->frame == index; ++it) {
      duplicate = duplicate || it->camera == o.camera;
    }
    if (duplicate) {
      ++summary->duplicate_observations;
      summary->Warn("frame at t = " + ToString(frame.t) + ": landmark " +
                    std::to_string(o.landmark_id) + " twice in camera " + std::to_string(o.camera) +
                    "; kept the first");
      continue;
    }
    bool kept = false;
    try {
      kept = front_end_.Ideal(o.camera, o.pixel, omega_C, &ideal);
    } catch (const Error& e) {  // a pixel the lens model cannot undistort
      throw Error("frame at t = " + ToString(frame.t) + ": landmark " +
                  std::to_string(o.landmark_id) + " in camera " + std::to_string(o.camera) + ": " +
                  e.what());
    }
    if (!kept) {
      ++summary->blurred_observations;
      continue;
    }
    // The row is the measured (distorted) pixel's v: the sensor row that exposed it.
    track.observations.push_back({index, o.camera, ideal.pixel, 1.0 / ideal.sigma, ideal.whitening,
                                  o.pixel.y() * line_time_});
    ++summary->observations;
  }
  // Tracks to use now: ended ones, and all seen in the oldest clone of a full window.
  const bool full = state->num_clones() > max_clones_;
  const std::uint64_t oldest = state->clones.front().frame;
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
    const UpdateStats stats = updater_.Update(tracks, state);
    summary->features_updated += stats.features_used;
    summary->features_rejected_chi2 += stats.rejected_chi2;
    summary->features_rejected_triangulation += stats.rejected_triangulation;
    summary->features_too_short += stats.rejected_too_short;
    summary->updates += stats.applied ? 1 : 0;
    if (stats.rejected_nonfinite) {
      ++summary->updates_rejected;
      summary->Warn("frame at t = " + ToString(frame.t) +
                    ": update refused (non-finite or negative variance)");
    }
  }
  if (full) state->MarginalizeOldestClone();
}

template class FilterDriver<StereoFrameUpdater>;

std::vector<EstimateSample> RunMsckf(const sensor::Dataset& dataset, const MsckfOptions& options,
                                     const InitialState& initial, MsckfSummary* summary,
                                     const FilterProgress& progress) {
  CheckDatasetFor(dataset, sensor::SensorMode::kStereo, "MSCKF", "RunMsckf",
                  "use RunPoseEkf for pose data");
  sensor::CheckModelledCameras(dataset.calibration, "the MSCKF");
  if (options.RollingShutter()) CheckRollingShutter(dataset.calibration, "the MSCKF");
  return RunFilter<Msckf>(dataset, options, initial, dataset.frames, summary, progress);
}

}  // namespace oat::estimation
