#pragma once

/// The bounds every input is held to, so that an absurd value gets an error naming its field
/// instead of a hang, a memory blow-up or a silently wrong result (docs/file_formats.md,
/// "Limits"). The physical bounds are far beyond any flight OAT plans or flies (the paper's
/// is 5.5 s long); the memory bounds are derived from one budget, kMemoryBudget per command,
/// and the costs measured here (each given beside its bound); the message gives the
/// estimate:
///
///     rate = 1e+07: 5.5e+07 samples over 5.5 s (about 110 GB); the limit is 1e+06 (...)

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "oat/common/error.h"

namespace oat::limits {

// ---- the budget ----
/// [bytes] What one command may hold in memory: the largest input it reads, or the largest
/// result it builds, takes at most about this much; three commands at once fit an 8 GB
/// machine. A one-hour flight fits at up to 138 landmarks per frame (kMaxMeasurements); at the
/// default 400 (1.8 GB simulated) it is refused before it flies, naming the bound.
inline constexpr double kMemoryBudget = 2e9;

// ---- physical bounds of a trajectory (FlatTrajectory) ----
inline constexpr double kMaxDuration = 3600.0;     ///< [s] a trajectory's, a flight's length
inline constexpr double kMinKnotSpacing = 1e-3;    ///< [s]
inline constexpr double kMaxKnotSpacing = 3600.0;  ///< [s]
/// [s] |t0|: Unix time stamps (1.7e9 s) are fine; at 1e10 s a double still resolves 2e-6 s,
/// well below the finest sample period (the 1 ms physics step).
inline constexpr double kMaxAbsTime = 1e10;
inline constexpr double kMaxPosition = 1e5;  ///< [m] |x|, |y|, |z| of a control point
inline constexpr double kMaxYaw = 1e5;       ///< [rad] |yaw| of a control point
/// A trajectory file of this many control points is at most kMaxTrajectoryFileBytes (rows of
/// four shortest-form doubles are at most ~110 bytes) and 5e5 YAML nodes (~250 MB loaded).
inline constexpr int kMaxControlPoints = 100000;

// ---- YAML files (yaml::Parse) ----
/// [bytes] yaml-cpp's memory per loaded node, measured (YAML::Load, yaml-cpp 0.7): 470–570
/// bytes, whatever the text; per byte of text that is 130 MB per MB for a trajectory of
/// short numbers and up to 240 MB per MB for a flow sequence of digits ("[0,0,…]"). Loading
/// takes 1.2–3 s per MB on one core.
inline constexpr double kYamlBytesPerNode = 500.0;
/// Nodes of one YAML document, every alias counted as the nodes it repeats (a reader walks it
/// that often): 1e6 nodes are about 500 MB, a quarter of the budget; a trajectory of
/// kMaxControlPoints has 5e5.
inline constexpr double kMaxYamlNodes = 1e6;
/// Nesting levels of one YAML document (a configuration has 5; yaml-cpp's own guard, 2000
/// levels, reports only "bad file").
inline constexpr int kMaxYamlDepth = 64;
/// [bytes] The size of each kind of YAML file, checked before it is read: with the node bound
/// above, none takes more than about 500 MB, and a command's configuration, trajectory and
/// calibration together fit half the budget. A configuration (the shipped ones are under
/// 10 kB), a calibration.yaml (its free-form metadata included) and a run record (the
/// resolved configuration) are at most 1 MB (≤ 240 MB loaded); a trajectory file holds
/// kMaxControlPoints rows of ~110 bytes.
inline constexpr double kMaxConfigFileBytes = 1e6;
inline constexpr double kMaxCalibrationFileBytes = 1e6;
inline constexpr double kMaxRunRecordBytes = 1e6;
inline constexpr double kMaxTrajectoryFileBytes = 12e6;

// ---- work bounds ----
/// [bytes] One sample of a sampled trajectory as `trajectory sample` holds it: the
/// TrajectorySample (192 bytes), its CSV row (~410 bytes), the text's copies and growth;
/// measured: 1510 bytes per sample (maximum resident size at --rate 5e4 and 2e5 over 5.5 s).
inline constexpr double kBytesPerSample = 2000.0;
/// Samples of a sampled trajectory (`trajectory sample --rate`, `experiment.sample_rate`):
/// kMemoryBudget / kBytesPerSample.
inline constexpr double kMaxTrajectorySamples = kMemoryBudget / kBytesPerSample;
/// Samples of one measured series (the IMU of a flight, the rows of imu.csv and
/// ground_truth.csv): the simulator holds ~760 bytes per IMU sample (the sample, its
/// ground-truth row and their text), 1.5 GB at the bound; a one-hour flight at 400 Hz is
/// 1.44e6.
inline constexpr double kMaxSamples = 2e6;
inline constexpr double kMaxWindows = 1e5;  ///< observability windows of one metric

// ---- sensor datasets (oat/sensor/dataset.h) ----
/// [bytes] A dataset's CSV files together, checked before any is read: `oat estimate` was
/// measured at 3.65 times the size of its features.csv (253 MB: 925 MB resident; the text,
/// the parsed rows and the filter's tracks), so a quarter of the budget.
inline constexpr double kMaxDatasetBytes = kMemoryBudget / 4.0;
/// Stereo feature observations of a flight: what kMaxDatasetBytes holds at ~50 bytes a row of
/// features.csv, so that every dataset the simulator writes can be read (a one-hour flight at
/// 138 landmarks per frame, two cameras, 10 Hz).
inline constexpr double kMaxMeasurements = kMaxDatasetBytes / 50.0;
/// [bytes] An estimates CSV (oat/estimation/estimate_io.h), checked before it is read: a row
/// is ~6 kB of text (275 columns) and 3.6 kB parsed; one estimate per camera frame of a
/// one-hour flight at 10 Hz is ~220 MB. A quarter of the budget, text and rows together
/// about 40 %.
inline constexpr double kMaxEstimatesFileBytes = kMemoryBudget / 4.0;
/// A dataset's rows may exceed what its declared rates give over its time span by this factor
/// (clock jitter of a real log), and never more than the rate gives over kMaxDuration.
inline constexpr double kRowsPerRateSlack = 1.1;
inline constexpr int kMaxLandmarksPerFrame = 100000;
inline constexpr double kMaxRuns = 1e5;  ///< runs of one experiment (trials × methods × levels)
inline constexpr int kMaxJobs = 1024;    ///< worker threads asked for
/// Threads actually used: at most this many per hardware thread (more only add switching).
inline constexpr int kJobsPerCore = 4;

/// "about 8.8 GB" for a byte count.
inline std::string ApproximateBytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB"};
  int unit = 0;
  while (bytes >= 1000.0 && unit < 5) {
    bytes /= 1000.0;
    ++unit;
  }
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), "about %.*g %s", bytes < 100.0 ? 2 : 3, bytes, units[unit]);
  return buffer;
}

/// Throws Error("<field> = <value>: <count> <what> (about <bytes>); the limit is <limit>
/// <what>") unless `count` ≤ `limit` (a NaN count is refused too). `bytes_each` = 0 leaves
/// out the memory estimate.
inline void CheckWorkSize(std::string_view field, std::string_view value, double count,
                          std::string_view what, double limit, double bytes_each = 0.0) {
  if (count <= limit) return;
  std::string message = std::string(field) + " = " + std::string(value) + ": ";
  char number[32];
  std::snprintf(number, sizeof(number), "%.4g", count);
  message += number;
  message += " ";
  message += what;
  if (bytes_each > 0.0 && std::isfinite(count)) {
    message += " (" + ApproximateBytes(count * bytes_each) + ")";
  }
  std::snprintf(number, sizeof(number), "%.4g", limit);
  message += "; the limit is ";
  message += number;
  message += " (docs/file_formats.md, \"Limits\")";
  throw Error(message);
}

/// Throws Error naming the field unless lo ≤ value ≤ hi (and value is finite).
inline void CheckRange(std::string_view field, double value, double lo, double hi,
                       std::string_view unit) {
  if (value >= lo && value <= hi) return;
  ThrowFieldError(field, value,
                  "must be in [" + ToString(lo) + ", " + ToString(hi) + "] " + std::string(unit) +
                      " (docs/file_formats.md, \"Limits\")");
}

}  // namespace oat::limits
