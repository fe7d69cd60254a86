#pragma once
// Bounded, optionally robust linear least squares solved with Ceres, with the parameter
// covariance from ceres::Covariance. The only translation unit that includes Ceres.
#include <optional>
#include <string>

#include <Eigen/Core>

namespace delta {

/// Robust loss on each sample's three torque residuals (docs/model.md §5, `--loss`).
struct LossSettings {
  enum class Type { none, huber, cauchy } type = Type::none;
  double scale = 0;  // δ [N·m]: residuals beyond it count less than quadratically
};

/// "none", "huber:δ" or "cauchy:δ" (δ > 0, in N·m). Throws InputError otherwise.
LossSettings parse_loss(const std::string& text);
std::string loss_name(const LossSettings& loss);

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// min_x Σ_k ρ(|A_k x − b_k|²) subject to x ≥ lower, A_k the k-th block of `rows_per_block`
/// rows (one sample: three joints).
struct LinearProblem {
  RowMajorMatrix design;      // A, (blocks·rows_per_block) × p
  Eigen::VectorXd target;     // b
  Eigen::VectorXd lower;      // p, -inf where unbounded
  int rows_per_block = 3;
  /// Rows the problem stands for, when `design` is the triangular factor of a taller problem
  /// (same optimum, covariance and residual sum of squares; the degrees of freedom need the
  /// real count). 0: design.rows(). Least squares only.
  long observations = 0;
  /// Where Ceres starts. Unset: least squares start from 0 (and, if Ceres stalls on an
  /// active bound, once more from the active-set optimum of the normal equations); with a
  /// robust loss, from that least-squares optimum. Set: only from here.
  std::optional<Eigen::VectorXd> start;
};

struct LinearSolution {
  Eigen::VectorXd value;       // x̂
  Eigen::MatrixXd covariance;  // σ̂² (AᵀA)⁻¹ at x̂ (robustified), σ̂² = RSS / (rows − p)
  bool covariance_ok = false;  // false when AᵀA is numerically singular
  double residual_variance = 0;  // σ̂² [N·m]²
  int iterations = 0;          // Ceres iterations, all starts
  bool restarted = false;      // Ceres stalled on a bound and was restarted from the active-set optimum
  std::string report;  // Ceres' one-line summary
};

/// Solves with Ceres (Levenberg–Marquardt, dense normal Cholesky, bounds). With a robust loss
/// every sample is a residual block. Without one, Ceres gets the exactly equivalent problem
/// R x ≈ Qᵀb of the thin QR A = Q R (p rows instead of all: same optimum, bounds and
/// covariance). Throws RunError if Ceres fails.
LinearSolution solve_linear(const LinearProblem& problem, const LossSettings& loss);

}  // namespace delta
