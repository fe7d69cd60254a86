#include "delta/identify/linear_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <ceres/ceres.h>
#include <glog/logging.h>

#include "delta/errors.hpp"

namespace delta {

namespace {

// Ceres reports through glog onto stderr (warnings about residual blocks, "Terminating: ...");
// delta-sim says what went wrong itself, in one line. Only a fatal glog message would still show.
void silence_ceres_logging() {
  FLAGS_minloglevel = google::GLOG_FATAL;
  FLAGS_stderrthreshold = google::GLOG_FATAL;
  FLAGS_logtostderr = false;
}

// r = A_k x − b_k, ∂r/∂x = A_k: the rows live in the problem's design matrix.
class LinearBlock final : public ceres::CostFunction {
 public:
  LinearBlock(const double* rows, const double* target, int row_count, int parameters)
      : rows_(rows), target_(target) {
    set_num_residuals(row_count);
    mutable_parameter_block_sizes()->push_back(parameters);
  }

  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    const int rows = num_residuals();
    const int p = parameter_block_sizes()[0];
    const Eigen::Map<const RowMajorMatrix> a(rows_, rows, p);
    const Eigen::Map<const Eigen::VectorXd> parameters(x[0], p);
    Eigen::Map<Eigen::VectorXd>(residuals, rows) =
        a * parameters - Eigen::Map<const Eigen::VectorXd>(target_, rows);
    if (jacobians && jacobians[0]) Eigen::Map<RowMajorMatrix>(jacobians[0], rows, p) = a;
    return true;
  }

 private:
  const double* rows_;
  const double* target_;
};

std::unique_ptr<ceres::LossFunction> make_loss(const LossSettings& loss) {
  switch (loss.type) {
    case LossSettings::Type::huber:
      return std::make_unique<ceres::HuberLoss>(loss.scale);
    case LossSettings::Type::cauchy:
      return std::make_unique<ceres::CauchyLoss>(loss.scale);
    case LossSettings::Type::none:
      break;
  }
  return nullptr;
}

// The bounded least-squares optimum from the normal equations by an active-set loop (bounds
// that bind are fixed, and released again when the gradient pulls them inside), used as Ceres'
// start: Ceres' projected steps converge slowly onto an active bound from far away.
Eigen::VectorXd bounded_normal_solution(const LinearProblem& problem) {
  const long p = problem.design.cols();
  const Eigen::MatrixXd gram = problem.design.transpose() * problem.design;
  const Eigen::VectorXd moment = problem.design.transpose() * problem.target;
  std::vector<bool> fixed(static_cast<std::size_t>(p), false);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p);
  for (int pass = 0; pass < 4 * p + 4; ++pass) {
    std::vector<long> free;
    for (long j = 0; j < p; ++j) {
      if (fixed[static_cast<std::size_t>(j)]) {
        x[j] = problem.lower[j];
      } else {
        free.push_back(j);
      }
    }
    // Solve for the free parameters with the fixed ones at their bounds.
    const long f = static_cast<long>(free.size());
    Eigen::MatrixXd g(f, f);
    Eigen::VectorXd rhs(f);
    for (long a = 0; a < f; ++a) {
      rhs[a] = moment[free[a]];
      for (long j = 0; j < p; ++j) {
        if (fixed[static_cast<std::size_t>(j)]) rhs[a] -= gram(free[a], j) * x[j];
      }
      for (long b = 0; b < f; ++b) g(a, b) = gram(free[a], free[b]);
    }
    const Eigen::LDLT<Eigen::MatrixXd> normal(g);
    const Eigen::VectorXd solved = normal.solve(rhs);
    if (normal.info() != Eigen::Success || !solved.allFinite()) return Eigen::VectorXd::Zero(p);
    bool violated = false;
    for (long a = 0; a < f; ++a) {
      x[free[a]] = solved[a];
      if (solved[a] < problem.lower[free[a]]) {
        fixed[static_cast<std::size_t>(free[a])] = true;
        violated = true;
      }
    }
    if (violated) continue;
    // KKT: a fixed parameter stays fixed only if the cost grows when it leaves its bound.
    const Eigen::VectorXd gradient = gram * x - moment;
    long release = -1;
    for (long j = 0; j < p; ++j) {
      if (fixed[static_cast<std::size_t>(j)] && gradient[j] < 0 && (release < 0 || gradient[j] < gradient[release])) {
        release = j;
      }
    }
    if (release < 0) break;
    fixed[static_cast<std::size_t>(release)] = false;
  }
  return x;
}

}  // namespace

LossSettings parse_loss(const std::string& text) {
  LossSettings loss;
  if (text.empty() || text == "none") return loss;
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  if (kind == "huber") {
    loss.type = LossSettings::Type::huber;
  } else if (kind == "cauchy") {
    loss.type = LossSettings::Type::cauchy;
  } else {
    throw InputError("--loss " + text + ": expected none, huber:DELTA or cauchy:DELTA (DELTA in N*m)");
  }
  double scale = 0.0;
  std::size_t used = 0;
  try {
    if (colon != std::string::npos) scale = std::stod(text.substr(colon + 1), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (colon == std::string::npos || used != text.size() - colon - 1 || !(scale > 0.0) ||
      !std::isfinite(scale)) {
    throw InputError("--loss " + text + ": expected " + kind +
                     ":DELTA with DELTA > 0, the torque residual [N*m] beyond which the loss grows linearly");
  }
  loss.scale = scale;
  return loss;
}

std::string loss_name(const LossSettings& loss) {
  switch (loss.type) {
    case LossSettings::Type::huber:
      return "huber";
    case LossSettings::Type::cauchy:
      return "cauchy";
    case LossSettings::Type::none:
      break;
  }
  return "none";
}

namespace {

// Ceres on A x ≈ b in residual blocks of `chunk` rows, from `start`, with bounds and a loss.
LinearSolution solve_with_ceres(const RowMajorMatrix& design, const Eigen::VectorXd& target,
                                const Eigen::VectorXd& lower, const Eigen::VectorXd& start, long chunk,
                                ceres::LossFunction* loss_function) {
  const long p = design.cols();
  const long rows = design.rows();
  LinearSolution solution;
  solution.value = start.cwiseMax(lower);

  ceres::Problem::Options problem_options;
  problem_options.disable_all_safety_checks = true;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem ceres_problem(problem_options);
  double* x = solution.value.data();
  for (long first = 0; first < rows; first += chunk) {
    const long count = std::min(chunk, rows - first);
    ceres_problem.AddResidualBlock(
        new LinearBlock(design.data() + first * p, target.data() + first, static_cast<int>(count),
                        static_cast<int>(p)),
        loss_function, x);
  }
  for (long j = 0; j < p; ++j) {
    if (std::isfinite(lower[j])) ceres_problem.SetParameterLowerBound(x, static_cast<int>(j), lower[j]);
  }

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  options.initial_trust_region_radius = 1e12;  // a linear problem: start near Gauss–Newton
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-10;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  silence_ceres_logging();
  ceres::Solve(options, &ceres_problem, &summary);
  if (!summary.IsSolutionUsable()) throw RunError("Ceres failed: " + summary.BriefReport());
  solution.iterations = static_cast<int>(summary.iterations.size()) - 1;
  solution.report = summary.BriefReport();
  if (std::getenv("DELTA_DEBUG_CERES")) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());

  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = 0;  // refuse (covariance_ok = false) when rank deficient
  covariance_options.min_reciprocal_condition_number = 1e-14;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  const std::vector<std::pair<const double*, const double*>> blocks = {{x, x}};
  solution.covariance = Eigen::MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
  if (covariance.Compute(blocks, &ceres_problem)) {
    RowMajorMatrix inverse(p, p);
    covariance.GetCovarianceBlock(x, x, inverse.data());
    solution.covariance = inverse;  // (AᵀA)⁻¹; scaled by σ̂² by the caller
    solution.covariance_ok = true;
  }
  // Ceres' cost is ½ Σ ρ(|r_k|²).
  solution.residual_variance = 2.0 * summary.final_cost;
  return solution;
}

// KKT conditions of min |A x - b|² s.t. x >= lower, to a relative tolerance: zero gradient
// in the free parameters, a gradient pointing out of the box in those at their bound.
bool is_bounded_optimum(const RowMajorMatrix& a, const Eigen::VectorXd& b, const Eigen::VectorXd& lower,
                        const Eigen::VectorXd& x) {
  const Eigen::VectorXd gradient = a.transpose() * (a * x - b);
  const double scale = (a.transpose() * b).cwiseAbs().maxCoeff() + a.cwiseAbs2().colwise().sum().maxCoeff() * x.cwiseAbs().maxCoeff();
  const double tolerance = 1e-9 * scale;
  for (long j = 0; j < x.size(); ++j) {
    const bool at_bound = x[j] <= lower[j];
    if (at_bound ? gradient[j] < -tolerance : std::abs(gradient[j]) > tolerance) return false;
  }
  return true;
}

}  // namespace

LinearSolution solve_linear(const LinearProblem& problem, const LossSettings& loss) {
  const long p = problem.design.cols();
  const long rows = problem.observations > 0 ? problem.observations : problem.design.rows();
  LinearSolution solution;
  if (p == 0) return solution;
  const double degrees_of_freedom = static_cast<double>(std::max(rows - p, 1L));
  const std::unique_ptr<ceres::LossFunction> loss_function = make_loss(loss);
  if (loss_function) {
    // The loss is per sample: one residual block per sample.
    const Eigen::VectorXd start = problem.start ? *problem.start : bounded_normal_solution(problem);
    solution = solve_with_ceres(problem.design, problem.target, problem.lower, start,
                                problem.rows_per_block, loss_function.get());
    solution.residual_variance /= degrees_of_freedom;
  } else {
    // Least squares: with A = Q R (thin), |A x - b|² = |R x - Qᵀb|² + const, so Ceres solves the
    // same problem (same optimum, bounds and (AᵀA)⁻¹ = (RᵀR)⁻¹) on p rows instead of all of them.
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(problem.design);
    const RowMajorMatrix r = qr.matrixQR().topRows(p).triangularView<Eigen::Upper>();
    const Eigen::VectorXd projected = (qr.householderQ().transpose() * problem.target).head(p);
    // Ceres does the fit from x = 0 (clamped to the bounds). Its projected steps can stall on
    // an active bound, so if the result misses the optimality (KKT) conditions, it starts
    // again from the active-set solution of the normal equations.
    const Eigen::VectorXd cold = problem.start ? *problem.start : Eigen::VectorXd::Zero(p);
    solution = solve_with_ceres(r, projected, problem.lower, cold, p, nullptr);
    if (!problem.start && !is_bounded_optimum(r, projected, problem.lower, solution.value)) {
      const int cold_iterations = solution.iterations;
      LinearProblem compressed{r, projected, problem.lower, static_cast<int>(p), 0, std::nullopt};
      solution = solve_with_ceres(r, projected, problem.lower, bounded_normal_solution(compressed), p, nullptr);
      solution.iterations += cold_iterations;
      solution.restarted = true;
    }
    solution.residual_variance = (problem.design * solution.value - problem.target).squaredNorm() / degrees_of_freedom;
  }
  solution.covariance *= solution.residual_variance;
  return solution;
}

}  // namespace delta
