#pragma once

// The observability objective as implemented before issue 13, which the tests hold
// ObservabilityObjective to and the benchmarks measure it against (tests and benchmarks only:
// target oat_objective_test_reference; the library does not offer it).
//
// The same J and gradient by independent means: O_n by jets through the VI model's Lie
// derivatives (ObservabilityMatrix of oat/observability/observability_matrix.h) with all 14
// flat outputs that shape the state (p, v, a, jerk, ψ, ψ̇) as LocalJets; B_Ξ by the
// covariance-form recursion of oat/observability/information.h (StochasticInformation) and
// its adjoint (StochasticInformationAdjoint), on dense 21 × 21 transitions; the transitions'
// gradients by FlatJets through the whole flatness map. Several times slower
// (docs/benchmarks.md). The pose model only: the landmark model's references are the
// generic Taylor-mode O of StereoLandmarkModel and central differences.
//
//     const ObservabilityObjective objective(options, rig, prior, trajectory);
//     const testing::ReferenceObjective reference(options, rig, prior, trajectory);
//     EXPECT_NEAR(objective.Evaluate(c, &g), reference.Evaluate(c, &g_ref), 1e-10 * …);

#include <Eigen/Core>
#include <memory>

#include "oat/objective/trajectory_objective.h"

namespace oat::testing {

class ReferenceObjective {
 public:
  /// The arguments of ObservabilityObjective, checked as it checks them; throws Error for the
  /// landmark model too.
  ReferenceObjective(const ObservabilityOptions& options, const sensor::Calibration& rig,
                     const sensor::PriorStdDevs& prior, const FlatTrajectory<double>& layout);
  ~ReferenceObjective();

  /// J(control points); with `gradient`, also ∂J/∂(control points), 4 × N.
  double Evaluate(const Eigen::Matrix4Xd& control_points,
                  Eigen::Matrix4Xd* gradient = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oat::testing
