#include "delta/robust_covariance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

namespace delta {

namespace {

// ρ'(s) of the robust loss at a block's squared residual norm s (Ceres' definitions).
double loss_weight(const LossSettings& loss, double s) {
  const double d2 = loss.scale * loss.scale;
  switch (loss.type) {
    case LossSettings::Type::none: return 1.0;
    case LossSettings::Type::huber: return s <= d2 ? 1.0 : loss.scale / std::sqrt(s);
    case LossSettings::Type::cauchy: return 1.0 / (1.0 + s / d2);
  }
  return 1.0;
}

}  // namespace

Eigen::MatrixXd newey_west_covariance(const RowMajorMatrix& design, const Eigen::VectorXd& residual,
                                      int rows_per_block, long lag, const LossSettings& loss) {
  const long p = design.cols();
  const long n = design.rows() / rows_per_block;
  const Eigen::MatrixXd undefined = Eigen::MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
  if (p == 0 || n <= p) return undefined;
  Eigen::MatrixXd bread = Eigen::MatrixXd::Zero(p, p);
  Eigen::MatrixXd scores(n, p);  // g_kᵀ, one row per sample
  for (long k = 0; k < n; ++k) {
    const auto a = design.middleRows(k * rows_per_block, rows_per_block);
    const auto r = residual.segment(k * rows_per_block, rows_per_block);
    const double w = loss_weight(loss, r.squaredNorm());
    bread.noalias() += w * a.transpose() * a;
    scores.row(k) = w * (a.transpose() * r).transpose();
  }
  Eigen::MatrixXd meat = scores.transpose() * scores;
  lag = std::clamp(lag, 0L, n - 1);
  for (long l = 1; l <= lag; ++l) {
    const double weight = 1.0 - static_cast<double>(l) / static_cast<double>(lag + 1);
    const Eigen::MatrixXd gamma = scores.topRows(n - l).transpose() * scores.bottomRows(n - l);
    meat += weight * (gamma + gamma.transpose());
  }
  return newey_west_sandwich(bread, meat, n, lag);
}

Eigen::MatrixXd newey_west_sandwich(const Eigen::MatrixXd& bread, const Eigen::MatrixXd& meat, long n, long lag) {
  const long p = bread.rows();
  const Eigen::MatrixXd undefined = Eigen::MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
  if (p == 0 || n <= p) return undefined;
  const Eigen::LDLT<Eigen::MatrixXd> factor(bread);
  if (factor.info() != Eigen::Success || !(factor.vectorD().minCoeff() > 0)) return undefined;
  const Eigen::MatrixXd inverse = factor.solve(Eigen::MatrixXd::Identity(p, p));
  // Fixed-b: with the bandwidth a fraction b of the samples, the t statistic's 95 % point is
  // c(b) (Kiefer & Vogelsang 2005, Bartlett kernel), not 1.96: the variance is scaled so that
  // ±1.96 std is the honest interval.
  const double b = static_cast<double>(lag + 1) / static_cast<double>(n);
  const double critical = 1.96 + 2.9694 * b + 0.4160 * b * b - 0.5324 * b * b * b;
  const double widen = critical / 1.96;
  return inverse * meat * inverse * (static_cast<double>(n) / static_cast<double>(n - p)) * (widen * widen);
}

long newey_west_lag(long samples, long correlation_samples) {
  const long rule = static_cast<long>(std::ceil(4.0 * std::pow(static_cast<double>(samples) / 100.0, 2.0 / 9.0)));
  return std::clamp(std::max(rule, correlation_samples), 0L, std::max(samples / 4, 0L));
}

}  // namespace delta
