#pragma once

/// Ipopt behind a thin adapter: solves a PlanningProblem from a starting point. No Ipopt
/// type appears here; users never include Ipopt headers.
///
/// Ipopt runs with the problem's exact gradient and constant sparse constraint Jacobian,
/// the exact (constant) Hessian when the cost is quadratic (MMA) and a limited-memory
/// BFGS Hessian otherwise. Every objective evaluation at a point that satisfies all bounds
/// and constraints (within constraint_tolerance) is remembered; when Ipopt stops without
/// converging (or converges to a point where the cost is not finite), the best such point
/// is returned rather than Ipopt's last iterate.

#include <Eigen/Core>
#include <functional>
#include <string>

#include "oat/common/archive.h"
#include "oat/planning/planning_problem.h"

namespace oat {

enum class SolverStatus {
  kConverged,         ///< optimal to `tolerance`
  kAcceptable,        ///< optimal to `acceptable_tolerance`
  kInfeasible,        ///< Ipopt detected local infeasibility
  kIterationLimit,    ///< max_iterations reached
  kTimeLimit,         ///< max_cpu_time reached
  kNumericalTrouble,  ///< NaN/inf in evaluations, restoration or step computation failed
  kError,             ///< invalid problem, option, or an internal error
};
std::string_view SolverStatusName(SolverStatus status);

}  // namespace oat

template <>
struct oat::EnumNames<oat::SolverStatus> {
  static constexpr std::array<std::pair<SolverStatus, std::string_view>, 7> kValues{
      {{SolverStatus::kConverged, "converged"},
       {SolverStatus::kAcceptable, "acceptable"},
       {SolverStatus::kInfeasible, "infeasible"},
       {SolverStatus::kIterationLimit, "iteration_limit"},
       {SolverStatus::kTimeLimit, "time_limit"},
       {SolverStatus::kNumericalTrouble, "numerical_trouble"},
       {SolverStatus::kError, "error"}}};
};

namespace oat {

struct SolverOptions {
  /// Ipopt's convergence tolerance (tol).
  double tolerance = 1e-6;
  /// Tolerance for "solved to an acceptable level" (acceptable_tol).
  double acceptable_tolerance = 1e-4;
  /// Constraint violation accepted in a solution and in the best feasible point [m, m/s, …].
  double constraint_tolerance = 1e-8;
  /// Iteration limit (max_iter).
  int max_iterations = 300;
  /// CPU-time limit [s] (max_cpu_time).
  double max_cpu_time = 60.0;
  /// Memory of the limited-memory Hessian approximation (limited_memory_max_history).
  int lbfgs_memory = 6;
  /// Use the exact Hessian when the cost is quadratic (it is then constant).
  bool exact_hessian_if_quadratic = true;
  /// Ipopt's print level, 0 (silent) … 12; 5 prints one line per iteration.
  int print_level = 0;
  /// Run Ipopt's first-order derivative checker before solving.
  bool derivative_test = false;
  /// Its relative forward-difference step (derivative_test_perturbation).
  double derivative_test_perturbation = 1e-8;
  /// Scale the objective so that its initial gradient has unit max-norm (Ipopt then
  /// measures optimality on a problem of unit scale; metrics such as E²LOG's tr(p_IC)
  /// vary by parts in 10⁵ over the feasible set and would otherwise stop at once).
  bool scale_objective = true;
  /// If not empty, Ipopt also writes its log (at print_level ≥ 5) to this file.
  std::string output_file;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("tolerance", &tolerance, Positive());
    a->Visit("acceptable_tolerance", &acceptable_tolerance, Positive());
    a->Visit("constraint_tolerance", &constraint_tolerance, Positive());
    a->Visit("max_iterations", &max_iterations, NonNegative());
    a->Visit("max_cpu_time", &max_cpu_time, Positive());
    a->Visit("lbfgs_memory", &lbfgs_memory, AtLeast{1});
    a->Visit("exact_hessian_if_quadratic", &exact_hessian_if_quadratic);
    a->Visit("print_level", &print_level, InRange{0, 12});
    a->Visit("derivative_test", &derivative_test);
    a->Visit("derivative_test_perturbation", &derivative_test_perturbation, Positive());
    a->Visit("scale_objective", &scale_objective);
    a->Visit("output_file", &output_file);
  }
  /// Throws Error naming the first invalid field.
  void Validate() const { ValidateFields(*this); }
};

struct SolverSummary {
  SolverStatus status = SolverStatus::kError;
  std::string ipopt_status;  ///< Ipopt's own return status
  int iterations = 0;
  int evaluations = 0;                  ///< objective evaluations
  int failed_evaluations = 0;           ///< evaluations that gave NaN/inf or threw
  double objective_initial = 0;         ///< f(x0)
  double objective_final = 0;           ///< f(returned x)
  double max_violation = 0;             ///< largest bound/constraint violation of the returned x
  bool returned_best_feasible = false;  ///< Ipopt's last iterate was replaced by it
  double wall_time = 0;                 ///< [s]

  /// The record a plan's files and Python show (PlanResult::Serialize). The wall time is
  /// not in the file, so that a seed gives the same bytes.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("status", &status);
    a->Visit("ipopt_status", &ipopt_status);
    a->Visit("iterations", &iterations);
    a->Visit("evaluations", &evaluations);
    a->Visit("failed_evaluations", &failed_evaluations);
    a->Visit("objective_initial", &objective_initial);
    a->Visit("objective_final", &objective_final);
    a->Visit("max_violation", &max_violation);
    a->Visit("returned_best_feasible", &returned_best_feasible);
    a->Visit("wall_time", &wall_time, NotInFile());
  }

  bool Succeeded() const {
    return status == SolverStatus::kConverged || status == SolverStatus::kAcceptable;
  }
  /// One line: status, iterations, objective before → after, violation, time.
  std::string BriefReport() const;
};

/// Called after each Ipopt iteration: its number, the (scaled) objective and the primal
/// infeasibility, for a command's progress line. It must not throw.
using SolverProgress = std::function<void(int iteration, double objective, double violation)>;

/// Solves `problem` from x0 (any point; it need not be feasible). Throws Error for invalid
/// options, a wrong-sized or non-finite x0; solver trouble is reported in the summary.
Eigen::VectorXd SolveWithIpopt(const PlanningProblem& problem, const Eigen::VectorXd& x0,
                               const SolverOptions& options, SolverSummary* summary,
                               const SolverProgress& progress = {});

}  // namespace oat
