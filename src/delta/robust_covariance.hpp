#pragma once
// Parameter covariance of a linear least-squares fit that stays honest when the residuals are
// correlated in time (filtered derivatives, model error): the Newey–West heteroscedasticity- and
// autocorrelation-consistent (HAC) sandwich with a Bartlett kernel (docs/identification.md,
// "Intervals"). The ordinary covariance σ̂² (AᵀA)⁻¹ assumes independent residuals.
#include <Eigen/Core>

#include "delta/linear_fit.hpp"

namespace delta {

/// Cov(x̂) = H⁻¹ S H⁻¹ · n/(n − p), with, over the n samples k (blocks of `rows_per_block` rows),
///   H = Σ_k w_k A_kᵀ A_k,  g_k = w_k A_kᵀ r_k,  S = Σ_{|l| <= lag} (1 − |l|/(lag + 1)) Σ_k g_k g_{k+l}ᵀ,
/// r the residuals b − A x̂ and w_k = ρ'(|r_k|²) the robust loss's weight (1 without one). A
/// sample's joints share one score g_k, so correlation between joints is covered too. lag = 0
/// is White's heteroscedasticity-consistent covariance. Returns NaNs when H is singular.
Eigen::MatrixXd newey_west_covariance(const RowMajorMatrix& design, const Eigen::VectorXd& residual,
                                      int rows_per_block, long lag, const LossSettings& loss = {});

/// H⁻¹ S H⁻¹ · n/(n − p), widened by the fixed-b critical value at this lag, from the bread H and
/// the meat S (newey_west_covariance's, or NeweyWestAccumulator's); NaNs when H is singular.
Eigen::MatrixXd newey_west_sandwich(const Eigen::MatrixXd& bread, const Eigen::MatrixXd& meat, long samples, long lag);

/// The bandwidth [samples] the fits use: the Newey–West (1994) rule ⌈4 (n/100)^(2/9)⌉, at least
/// `correlation_samples` (how far apart two samples still share an error: for derivatives from a
/// Savitzky–Golay window of 2M+1 samples, 2M), and at most n/4.
long newey_west_lag(long samples, long correlation_samples);

}  // namespace delta
