#pragma once
// Parameter covariance of a linear least-squares fit that stays honest when the residuals are
// correlated in time (filtered derivatives, model error): the Newey–West heteroscedasticity- and
// autocorrelation-consistent (HAC) sandwich with a Bartlett kernel (docs/identification.md,
// "Intervals"). The ordinary covariance σ̂² (AᵀA)⁻¹ assumes independent residuals.
#include <Eigen/Core>

#include "delta/identify/linear_fit.hpp"

namespace delta {

/// Cov(x̂) = H⁻¹ S H⁻¹ · n_eff/(n_eff − p) (newey_west_sandwich), with, over the n samples k (blocks of `rows_per_block` rows),
///   H = Σ_k w_k A_kᵀ A_k,  g_k = w_k A_kᵀ r_k,  S = Σ_{|l| <= lag} (1 − |l|/(lag + 1)) Σ_k g_k g_{k+l}ᵀ,
/// r the residuals b − A x̂ and w_k = ρ'(|r_k|²) the robust loss's weight (1 without one). A
/// sample's joints share one score g_k, so correlation between joints is covered too. lag = 0
/// is White's heteroscedasticity-consistent covariance. Returns NaNs when H is singular.
Eigen::MatrixXd newey_west_covariance(const RowMajorMatrix& design, const Eigen::VectorXd& residual,
                                      int rows_per_block, long lag, const LossSettings& loss = {});

/// n_eff = n / max_i(S_ii / S0_ii) (at most n): how many independent errors n samples hold, from
/// the meat S and its lag-0 part S0 = Σ_k g_k g_kᵀ.
double effective_samples(const Eigen::MatrixXd& meat, const Eigen::MatrixXd& white_meat, long samples);

/// H⁻¹ S H⁻¹ · n_eff/(n_eff − p), widened by the fixed-b critical value at this lag, from the bread
/// H, the meat S and its lag-0 part S0 (newey_west_covariance's, or NeweyWestAccumulator's); NaNs
/// when H is singular. With independent errors n_eff = n: the usual n/(n − p).
Eigen::MatrixXd newey_west_sandwich(const Eigen::MatrixXd& bread, const Eigen::MatrixXd& meat, const Eigen::MatrixXd& white_meat,
                                    long samples, long lag);

/// The first-order autocorrelation of each component of the scores g_k, added in order, and the
/// bandwidth Andrews (1991) chooses from it for the Bartlett kernel: each component fitted as an
/// AR(1), ρ̂ = Σ g_k g_{k−1} / Σ g_{k−1}² (|ρ̂| at most 0.97), α = 4ρ̂² / (1 − ρ̂²)²,
/// S = 1.1447 (α n)^(1/3) (the AR(1) plug-in rule for one series), the largest over the components.
class ScoreAutocorrelation {
 public:
  explicit ScoreAutocorrelation(int parameters);
  void add(const Eigen::Ref<const Eigen::VectorXd>& score);
  /// S [samples], Bartlett weights 1 − l/S; 0 for fewer than 3 scores or uncorrelated ones.
  double bandwidth() const;

 private:
  Eigen::VectorXd previous_, lagged_product_, lagged_square_;  // g_{k−1}, Σ g_k g_{k−1}, Σ g_{k−1}²
  long count_ = 0;
};

/// The scores g_k = w_k A_kᵀ r_k of newey_west_covariance's fit, into `autocorrelation`.
void add_scores(const RowMajorMatrix& design, const Eigen::VectorXd& residual, int rows_per_block,
                const LossSettings& loss, ScoreAutocorrelation& autocorrelation);

/// The bandwidth [samples] the fits use: the largest of the Newey–West (1994) rule
/// ⌈4 (n/100)^(2/9)⌉, the data's own (Andrews' `plug_in` S: lag S − 1, since lag L weighs
/// 1 − l/(L+1); only when correlation_samples is 0) and `correlation_samples` (how far apart two
/// samples still share an error: for derivatives from a Savitzky–Golay window of 2M+1 samples,
/// 2M); at most n/4.
long newey_west_lag(long samples, long correlation_samples, double plug_in = 0);

}  // namespace delta
