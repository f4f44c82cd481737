#pragma once

/// The paper's Table I figures (§VI-B; docs/math.md §11):
///
///   acceleration cost   J = Σ_i ‖a_i‖²,  a_i = (p_{i+1} − 2 p_i + p_{i−1}) / Δt²,
///                       the finite-difference acceleration of the position at the spline's
///                       knots t_i = t0 + iΔt (interior knots i = 1 … K−1);
///   normalised cost     J / max_m mean_trials J(m): the most expensive method averages 1;
///   sum of squared error  Σ_k ‖p̂_IC(t_k) − p_IC‖² over the estimates at the camera rate [m²];
///   cost × error        normalised cost × sum of squared error.
///
/// The table averages each over the trials: a method's normalised cost is the mean of its
/// trials' normalised costs, its error at a level the mean of its trials' sums, and the
/// product the product of those two means (as the paper's numbers are: 0.20 × 4.50 = 0.90).

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "oat/experiment/records.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/acceleration_cost.h"  // KnotAccelerationCost
#include "oat/trajectory/flat_trajectory.h"

namespace oat::experiment {

/// The names of the observability metrics recorded for every trajectory of a study, in
/// order: "<information>_<block>_<kind>" with information e2log (deterministic) or
/// stochastic, block subblock or marginal, kind trace, min_eig or log_det (12 in all).
const std::vector<std::string>& TrajectoryMetricNames();

/// Their values for `trajectory` (NaN where one cannot be evaluated, e.g. log_det of a
/// singular selection, with the first such error's message in `first_error`), each with
/// `base`'s order, window, selection and noise weighting, for the rig's nominal extrinsics:
/// what the study correlates with the error reached. A run whose metrics are not all finite
/// fails (RunExperiment), naming the metric and that error.
std::vector<double> TrajectoryMetrics(const ObservabilityOptions& base,
                                      const FlatTrajectory<double>& trajectory,
                                      const sensor::Calibration& rig,
                                      const sensor::PriorStdDevs& prior,
                                      std::string* first_error = nullptr);

/// The landmark model's predicted posterior σ of p_IC (x, y, z) [m] and θ_IC (x, y, z) [rad]
/// after `trajectory` (docs/math.md §13): PredictionOptions of `base` (its order, window and
/// landmark grid) with model landmarks, N = `landmarks` per frame and the camera's depth range
/// [min_depth, max_depth], for the rig's nominal extrinsics. With `time_offset` (an estimator
/// that calibrates t_d) the model has t_d as a nuisance with the prior σ
/// rig.TimeOffsetPriorStd() (§13.6), and σ(t_d) [s] is returned too; without, the model is
/// the 21-state one whatever `base.time_offset` says, and t_d is absent. `error` is left
/// empty; throws Error where the prediction cannot be evaluated.
PredictedSigma PredictedExtrinsicStdDevs(const ObservabilityOptions& base,
                                         const FlatTrajectory<double>& trajectory,
                                         const sensor::Calibration& rig,
                                         const sensor::PriorStdDevs& prior, int landmarks,
                                         double min_depth, double max_depth, bool time_offset);

double SumSquaredError(const std::vector<Eigen::Vector3d>& errors);

/// Fills normalized_cost and cost_x_error of the ok rows: the reference is the largest,
/// over methods, of the mean acceleration cost over that method's ok (trial) rows.
void NormalizeCosts(std::vector<RunStatus>* rows);

struct TableRow {
  std::string method, label;
  double normalized_cost = 0.0;      ///< mean over trials
  std::vector<double> sse;           ///< per level, mean over trials (NaN if no ok run)
  std::vector<double> cost_x_error;  ///< per level: normalized_cost × sse
  std::vector<int> trials;           ///< ok runs per level
};

/// Table I: one row per method (in `methods` order), one column per landmark level.
std::vector<TableRow> BuildTable(const std::vector<RunStatus>& rows,
                                 const std::vector<std::pair<std::string, std::string>>& methods,
                                 const std::vector<int>& levels);

/// The table in the paper's layout as Markdown, the best value of each column in bold
/// (lowest cost, error and product).
std::string TableMarkdown(const std::vector<TableRow>& table, const std::vector<int>& levels);

}  // namespace oat::experiment
