#include "oat/planning/ipopt_solver.h"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "oat/common/error.h"

namespace oat {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class PlanningTnlp : public Ipopt::TNLP {
 public:
  PlanningTnlp(const PlanningProblem& problem, const Eigen::VectorXd& x0, bool exact_hessian,
               double constraint_tolerance, const SolverProgress& progress)
      : progress_(progress),
        problem_(problem),
        x0_(x0),
        exact_hessian_(exact_hessian),
        constraint_tolerance_(constraint_tolerance),
        hessian_(problem.QuadraticHessian()) {
    // The acceleration costs couple only nearby control points on the same axis: keep the
    // structural non-zeros of the lower triangle (of the budget row's Hessian too).
    if (exact_hessian_) {
      if (problem_.has_budget()) {
        Eigen::VectorXd g;
        const int n = problem_.num_variables();
        budget_hessian_.resize(n, n);
        for (int j = 0; j < n; ++j) {  // the row is quadratic: its Hessian column by column
          problem_.BudgetConstraint(Eigen::VectorXd::Unit(n, j), &g);
          budget_hessian_.col(j) = g;
        }
      } else {
        budget_hessian_ = Eigen::MatrixXd::Zero(hessian_.rows(), hessian_.cols());
      }
      for (Index c = 0; c < hessian_.cols(); ++c) {
        for (Index r = c; r < hessian_.rows(); ++r) {
          if (hessian_(r, c) != 0.0 || budget_hessian_(r, c) != 0.0)
            hessian_entries_.push_back({r, c});
        }
      }
    }
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = problem_.num_variables();
    m = problem_.num_constraints();
    // The budget row is dense.
    nnz_jac_g = static_cast<Index>(problem_.constraint_matrix().nonZeros()) +
                (problem_.has_budget() ? n : 0);
    nnz_h_lag = static_cast<Index>(hessian_entries_.size());
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    const double big = 1e19;  // Ipopt's nlp_upper_bound_inf default
    for (Index i = 0; i < n; ++i) {
      x_l[i] = std::max(problem_.lower_bounds()(i), -big);
      x_u[i] = std::min(problem_.upper_bounds()(i), big);
    }
    const Index linear = problem_.num_linear_constraints();
    for (Index j = 0; j < linear; ++j) {
      g_l[j] = problem_.constraint_lower()(j);
      g_u[j] = problem_.constraint_upper()(j);
    }
    if (m > linear) {  // J_knot / B ≤ 1
      g_l[linear] = -big;
      g_u[linear] = 1.0;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (!init_x || init_z || init_lambda) return false;
    for (Index i = 0; i < n; ++i) x[i] = x0_(i);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    ++evaluations_;
    try {
      obj_value = problem_.Objective(xv);
    } catch (const Error&) {
      ++failed_;
      return false;
    }
    if (!std::isfinite(obj_value)) {
      ++failed_;
      return false;
    }
    if (obj_value < best_value_ && problem_.MaxViolation(xv) <= constraint_tolerance_) {
      best_value_ = obj_value;
      best_x_ = xv;
    }
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    Eigen::VectorXd g;
    try {
      problem_.Objective(xv, &g);
    } catch (const Error&) {
      ++failed_;
      return false;
    }
    if (!g.allFinite()) {
      ++failed_;
      return false;
    }
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = g;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x, n);
    const Index linear = problem_.num_linear_constraints();
    Eigen::Map<Eigen::VectorXd>(g, linear) = problem_.constraint_matrix() * xv;
    if (m > linear) g[linear] = problem_.BudgetConstraint(xv);
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    const auto& A = problem_.constraint_matrix();
    if (problem_.has_budget()) {  // the dense budget row after the linear ones
      const Index row = problem_.num_linear_constraints();
      const Index offset = static_cast<Index>(A.nonZeros());
      if (values == nullptr) {
        for (Index j = 0; j < n; ++j) {
          iRow[offset + j] = row;
          jCol[offset + j] = j;
        }
      } else {
        Eigen::VectorXd g;
        problem_.BudgetConstraint(Eigen::Map<const Eigen::VectorXd>(x, n), &g);
        Eigen::Map<Eigen::VectorXd>(values + offset, n) = g;
      }
    }
    Index k = 0;
    for (int row = 0; row < A.outerSize(); ++row) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, row); it; ++it, ++k) {
        if (values == nullptr) {
          iRow[k] = row;
          jCol[k] = static_cast<Index>(it.col());
        } else {
          values[k] = it.value();
        }
      }
    }
    return true;
  }

  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index m, const Number* lambda, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    (void)n;
    if (!exact_hessian_) return false;
    const double budget_factor = (values != nullptr && m > problem_.num_linear_constraints())
                                     ? lambda[problem_.num_linear_constraints()]
                                     : 0.0;
    for (size_t k = 0; k < hessian_entries_.size(); ++k) {
      const auto [r, c] = hessian_entries_[k];
      if (values == nullptr) {
        iRow[k] = r;
        jCol[k] = c;
      } else {
        // The motion constraints are linear; the budget row is quadratic.
        values[k] = obj_factor * hessian_(r, c) + budget_factor * budget_hessian_(r, c);
      }
    }
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number objective, Number violation,
                             Number, Number, Number, Number, Number, Number, Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (progress_) progress_(iter, objective, violation);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    final_x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }

  const Eigen::VectorXd& final_x() const { return final_x_; }
  const Eigen::VectorXd& best_x() const { return best_x_; }
  bool has_best() const { return best_x_.size() > 0; }
  int iterations() const { return iterations_; }
  int evaluations() const { return evaluations_; }
  int failed() const { return failed_; }

 private:
  SolverProgress progress_;
  const PlanningProblem& problem_;
  Eigen::VectorXd x0_;
  bool exact_hessian_;
  double constraint_tolerance_;
  Eigen::MatrixXd hessian_, budget_hessian_;
  std::vector<std::pair<Index, Index>> hessian_entries_;
  Eigen::VectorXd final_x_, best_x_;
  double best_value_ = std::numeric_limits<double>::infinity();
  int iterations_ = 0, evaluations_ = 0, failed_ = 0;
};

SolverStatus MapStatus(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return SolverStatus::kConverged;
    case Ipopt::Solved_To_Acceptable_Level:
    case Ipopt::Feasible_Point_Found:
      return SolverStatus::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return SolverStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
      return SolverStatus::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolverStatus::kTimeLimit;
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Diverging_Iterates:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
      return SolverStatus::kNumericalTrouble;
    default:
      return SolverStatus::kError;
  }
}

std::string IpoptStatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    default:
      return "Ipopt_Error_" + std::to_string(static_cast<int>(s));
  }
}

}  // namespace

std::string_view SolverStatusName(SolverStatus status) { return EnumName(status); }

std::string SolverSummary::BriefReport() const {
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s after %d iterations: objective %.6g -> %.6g, max violation %.2g, %.3f s%s",
                std::string(SolverStatusName(status)).c_str(), iterations, objective_initial,
                objective_final, max_violation, wall_time,
                returned_best_feasible ? " (best feasible iterate)" : "");
  return line;
}

Eigen::VectorXd SolveWithIpopt(const PlanningProblem& problem, const Eigen::VectorXd& x0,
                               const SolverOptions& options, SolverSummary* summary,
                               const SolverProgress& progress) {
  try {
    options.Validate();
  } catch (const Error& e) {
    throw Error(std::string("solver options: ") + e.what());
  }
  if (x0.size() != problem.num_variables()) {
    ThrowFieldError("initial point (size)", x0.size(),
                    "expected " + std::to_string(problem.num_variables()));
  }
  if (!x0.allFinite()) throw Error("initial point: must be finite numbers");
  const auto begin = std::chrono::steady_clock::now();
  SolverSummary s;
  Eigen::VectorXd g0;  // for the objective scaling
  s.objective_initial = problem.Objective(x0, options.scale_objective ? &g0 : nullptr);

  const bool exact = options.exact_hessian_if_quadratic && problem.IsQuadratic();
  Ipopt::SmartPtr<PlanningTnlp> tnlp =
      new PlanningTnlp(problem, x0, exact, options.constraint_tolerance, progress);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto* o = app->Options().operator->();
  o->SetStringValue("sb", "yes");
  o->SetIntegerValue("print_level", options.print_level);
  o->SetNumericValue("tol", options.tolerance);
  o->SetNumericValue("acceptable_tol", options.acceptable_tolerance);
  o->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  // An "acceptable" stop must still satisfy the motion constraints (Ipopt's default 1e-2
  // would accept visible violations).
  o->SetNumericValue("acceptable_constr_viol_tol", 1e-6);
  o->SetIntegerValue("max_iter", options.max_iterations);
  o->SetNumericValue("max_cpu_time", options.max_cpu_time);
  o->SetStringValue("jac_c_constant", "yes");
  // The budget row, an inequality, is quadratic.
  o->SetStringValue("jac_d_constant", problem.has_budget() ? "no" : "yes");
  if (exact) {
    if (!problem.has_budget()) o->SetStringValue("hessian_constant", "yes");
  } else {
    o->SetStringValue("hessian_approximation", "limited-memory");
    o->SetIntegerValue("limited_memory_max_history", options.lbfgs_memory);
  }
  if (options.derivative_test) {
    o->SetStringValue("derivative_test", "first-order");
    o->SetNumericValue("derivative_test_tol", 1e-4);
    o->SetNumericValue("derivative_test_perturbation", options.derivative_test_perturbation);
  }
  if (options.scale_objective) {
    const double g_max = g0.cwiseAbs().maxCoeff();
    if (std::isfinite(g_max) && g_max > 0.0) {
      o->SetNumericValue("obj_scaling_factor", std::clamp(1.0 / g_max, 1e-8, 1e8));
      o->SetStringValue("nlp_scaling_method", "none");
    }
  }
  if (!options.output_file.empty()) {
    // Ipopt's Initialize fails without saying why when it cannot open the file.
    if (std::FILE* f = std::fopen(options.output_file.c_str(), "a")) {
      std::fclose(f);
    } else {
      throw Error("solver options: output_file = '" + options.output_file +
                  "': cannot be written (" + std::strerror(errno) + ")");
    }
    o->SetStringValue("output_file", options.output_file);
    o->SetIntegerValue("file_print_level", std::max(options.print_level, 5));
  }
  Ipopt::ApplicationReturnStatus status = app->Initialize();
  if (status != Ipopt::Solve_Succeeded) {
    throw Error("Ipopt failed to initialise (" + std::string(IpoptStatusName(status)) + ")");
  }
  status = app->OptimizeTNLP(Ipopt::GetRawPtr(tnlp));

  s.status = MapStatus(status);
  s.ipopt_status = IpoptStatusName(status);
  s.iterations = tnlp->iterations();
  s.evaluations = tnlp->evaluations();
  s.failed_evaluations = tnlp->failed();
  Eigen::VectorXd x = tnlp->final_x().size() == x0.size() ? tnlp->final_x() : x0;
  // f(v), or NaN where it is not finite or cannot be evaluated.
  const auto objective = [&](const Eigen::VectorXd& v) {
    try {
      return problem.Objective(v);
    } catch (const Error&) {
      return std::numeric_limits<double>::quiet_NaN();
    }
  };
  // A converged solution is Ipopt's own (its violation is within Ipopt's tolerances and
  // reported); otherwise the best feasible point seen replaces the last iterate.
  s.objective_final = objective(x);
  if ((!s.Succeeded() || !std::isfinite(s.objective_final)) && tnlp->has_best()) {
    x = tnlp->best_x();
    s.returned_best_feasible = true;
    s.objective_final = objective(x);
  }
  s.max_violation = problem.MaxViolation(x);
  s.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (summary != nullptr) *summary = s;
  return x;
}

}  // namespace oat
