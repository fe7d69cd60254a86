#include "delta/identify/robust_covariance.hpp"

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

// The scores g_kᵀ = w_k (A_kᵀ r_k)ᵀ, one row per sample (blocks of `rows_per_block` rows), and,
// when asked, the bread H = Σ_k w_k A_kᵀ A_k.
Eigen::MatrixXd sample_scores(const RowMajorMatrix& design, const Eigen::VectorXd& residual, int rows_per_block,
                              const LossSettings& loss, Eigen::MatrixXd* bread = nullptr) {
  const long p = design.cols();
  const long n = design.rows() / rows_per_block;
  if (bread) *bread = Eigen::MatrixXd::Zero(p, p);
  Eigen::MatrixXd scores(n, p);
  for (long k = 0; k < n; ++k) {
    const auto a = design.middleRows(k * rows_per_block, rows_per_block);
    const auto r = residual.segment(k * rows_per_block, rows_per_block);
    const double w = loss_weight(loss, r.squaredNorm());
    if (bread) bread->noalias() += w * a.transpose() * a;
    scores.row(k) = w * (a.transpose() * r).transpose();
  }
  return scores;
}

}  // namespace

Eigen::MatrixXd newey_west_covariance(const RowMajorMatrix& design, const Eigen::VectorXd& residual,
                                      int rows_per_block, long lag, const LossSettings& loss) {
  const long p = design.cols();
  const long n = design.rows() / rows_per_block;
  const Eigen::MatrixXd undefined = Eigen::MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
  if (p == 0 || n <= p) return undefined;
  Eigen::MatrixXd bread;
  const Eigen::MatrixXd scores = sample_scores(design, residual, rows_per_block, loss, &bread);
  const Eigen::MatrixXd white_meat = scores.transpose() * scores;
  Eigen::MatrixXd meat = white_meat;
  lag = std::clamp(lag, 0L, n - 1);
  for (long l = 1; l <= lag; ++l) {
    const double weight = 1.0 - static_cast<double>(l) / static_cast<double>(lag + 1);
    const Eigen::MatrixXd gamma = scores.topRows(n - l).transpose() * scores.bottomRows(n - l);
    meat += weight * (gamma + gamma.transpose());
  }
  return newey_west_sandwich(bread, meat, white_meat, n, lag);
}

double effective_samples(const Eigen::MatrixXd& meat, const Eigen::MatrixXd& white_meat, long n) {
  double reach = 1.0;  // the largest S_ii / S0_ii: how many samples one independent error spans
  for (Eigen::Index i = 0; i < meat.rows(); ++i) {
    if (white_meat(i, i) > 0) reach = std::max(reach, meat(i, i) / white_meat(i, i));
  }
  return static_cast<double>(n) / reach;
}

Eigen::MatrixXd newey_west_sandwich(const Eigen::MatrixXd& bread, const Eigen::MatrixXd& meat, const Eigen::MatrixXd& white_meat,
                                    long n, long lag) {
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
  // The residuals lost p of the errors' degrees of freedom to the fit: of the n_eff independent
  // ones, not of n samples when the errors are correlated (never fewer than p + 2 counted).
  const double independent = std::max(effective_samples(meat, white_meat, n), static_cast<double>(p + 2));
  const double degrees = independent / (independent - static_cast<double>(p));
  return inverse * meat * inverse * degrees * (widen * widen);
}

ScoreAutocorrelation::ScoreAutocorrelation(int parameters)
    : previous_(Eigen::VectorXd::Zero(parameters)), lagged_product_(Eigen::VectorXd::Zero(parameters)),
      lagged_square_(Eigen::VectorXd::Zero(parameters)) {}

void ScoreAutocorrelation::add(const Eigen::Ref<const Eigen::VectorXd>& score) {
  if (count_ > 0) {
    lagged_product_.array() += score.array() * previous_.array();
    lagged_square_.array() += previous_.array().square();
  }
  previous_ = score;
  ++count_;
}

double ScoreAutocorrelation::bandwidth() const {
  if (count_ < 3) return 0.0;
  double largest = 0.0;
  for (Eigen::Index a = 0; a < lagged_square_.size(); ++a) {
    if (!(lagged_square_[a] > 0)) continue;
    // |ρ̂| truncated at 0.97, as Andrews and Monahan (1992) do: a smooth residual (model error,
    // not noise) would otherwise read as a near unit root and take the window to n/4.
    const double rho = std::clamp(lagged_product_[a] / lagged_square_[a], -0.97, 0.97);
    const double alpha = 4 * rho * rho / ((1 - rho * rho) * (1 - rho * rho));
    largest = std::max(largest, 1.1447 * std::cbrt(alpha * static_cast<double>(count_)));
  }
  return largest;
}

void add_scores(const RowMajorMatrix& design, const Eigen::VectorXd& residual, int rows_per_block,
                const LossSettings& loss, ScoreAutocorrelation& autocorrelation) {
  const Eigen::MatrixXd scores = sample_scores(design, residual, rows_per_block, loss);
  for (Eigen::Index k = 0; k < scores.rows(); ++k) autocorrelation.add(scores.row(k).transpose());
}

long newey_west_lag(long samples, long correlation_samples, double plug_in) {
  const long rule = static_cast<long>(std::ceil(4.0 * std::pow(static_cast<double>(samples) / 100.0, 2.0 / 9.0)));
  // With estimated derivatives the scores are smooth by construction, and the AR(1) rule reads
  // the filter as noise (a far wider window, and worse coverage): the filter's reach is used.
  const long data = plug_in > 1 && correlation_samples == 0 ? static_cast<long>(std::ceil(plug_in)) - 1 : 0;
  return std::clamp(std::max({rule, data, correlation_samples}), 0L, std::max(samples / 4, 0L));
}

}  // namespace delta
