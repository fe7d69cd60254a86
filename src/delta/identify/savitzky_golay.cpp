#include "delta/identify/savitzky_golay.hpp"

#include <algorithm>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include <Eigen/QR>

#include "delta/errors.hpp"

namespace delta {

SavitzkyGolay::SavitzkyGolay(const SavitzkyGolaySettings& settings) : settings_(settings) {
  const int m = settings.half_width;
  const int order = settings.order;
  if (m < 1 || m > 100000) {
    throw InputError("differentiator half width = " + std::to_string(m) +
                     ": expected 1 to 100000 samples");
  }
  if (order < 2 || order > 2 * m || order > 10) {
    throw InputError("differentiator order = " + std::to_string(order) +
                     ": expected 2 to min(10, 2 x half width = " + std::to_string(2 * m) + ")");
  }
  // Vandermonde matrix of the offsets scaled to [-1, 1] (keeps it well conditioned); the
  // derivative weights are rows of its pseudo-inverse times d! / M^d.
  const int size = 2 * m + 1;
  Eigen::MatrixXd vandermonde(size, order + 1);
  for (int k = 0; k < size; ++k) {
    const double s = static_cast<double>(k - m) / m;
    double power = 1.0;
    for (int j = 0; j <= order; ++j, power *= s) vandermonde(k, j) = power;
  }
  // With V P = Q R (column-pivoted QR), V+ = P R^-1 Q^T, so row d of V+ is Q R^-T P^T e_d: three
  // small triangular solves and three applications of Q, never the (2M+1)^2 pseudo-inverse (which
  // at M = 100000 would be 320 GB).
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(vandermonde);
  const int columns = order + 1;
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(columns, columns).triangularView<Eigen::Upper>();
  const double factorial[3] = {1.0, 1.0, 2.0};
  for (int d = 0; d < 3; ++d) {
    const Eigen::VectorXd permuted = qr.colsPermutation().transpose() * Eigen::VectorXd::Unit(columns, d);
    Eigen::VectorXd padded = Eigen::VectorXd::Zero(size);
    padded.head(columns) = r.transpose().triangularView<Eigen::Lower>().solve(permuted);
    weights_[d] = (qr.householderQ() * padded) * (factorial[d] / std::pow(m, d));
  }
}

double SavitzkyGolay::apply(const double* x, long centre, int derivative, double dt, long stride) const {
  const Eigen::VectorXd& w = weights_[derivative];
  const double* first = x + (centre - settings_.half_width) * stride;
  double sum = 0.0;
  for (long k = 0; k < w.size(); ++k) sum += w[k] * first[k * stride];
  return sum / std::pow(dt, derivative);
}

namespace {

// Sums of D filters over three interleaved signals, each in the order apply() sums (so the same
// numbers); D fixed at compile time keeps the 3 D sums in registers.
template <int D>
void filter3(const Eigen::VectorXd* weights, const double* first, long stride, double* sum) {
  double s[D][3] = {};
  const long taps = weights[0].size();
  const double* w[D];
  for (int d = 0; d < D; ++d) w[d] = weights[d].data();
  for (long k = 0; k < taps; ++k) {
    const double* x = first + k * stride;
    const double x0 = x[0], x1 = x[1], x2 = x[2];
    for (int d = 0; d < D; ++d) {
      const double wk = w[d][k];
      s[d][0] += wk * x0;
      s[d][1] += wk * x1;
      s[d][2] += wk * x2;
    }
  }
  for (int d = 0; d < D; ++d) {
    for (int c = 0; c < 3; ++c) sum[3 * d + c] = s[d][c];
  }
}

}  // namespace

void SavitzkyGolay::apply3(const double* first, long stride, int derivatives, double dt, double* out) const {
  double sum[9];
  switch (derivatives) {
    case 1: filter3<1>(weights_, first, stride, sum); break;
    case 2: filter3<2>(weights_, first, stride, sum); break;
    default: filter3<3>(weights_, first, stride, sum); break;
  }
  // dt^d as apply() divides by it: std::pow(dt, 2) is dt·dt, both correctly rounded.
  const double scales[3] = {1.0, dt, dt * dt};
  for (int d = 0; d < std::min(derivatives, 3); ++d) {
    const double scale = scales[d];
    for (int c = 0; c < 3; ++c) out[3 * d + c] = sum[3 * d + c] / scale;
  }
}

double SavitzkyGolay::cutoff_hz(double dt) const {
  const Eigen::VectorXd& w = weights_[0];
  const int m = settings_.half_width;
  auto gain = [&](double cycles_per_sample) {
    std::complex<double> h = 0.0;
    for (long k = 0; k < w.size(); ++k) {
      h += w[k] * std::polar(1.0, -2.0 * std::numbers::pi * cycles_per_sample * static_cast<double>(k - m));
    }
    return std::abs(h);
  };
  // Scan up from 0 to the first crossing of 1/√2, then bisect.
  const double target = std::sqrt(0.5);
  const double step = 0.5 / (4.0 * (2 * m + 1));
  double low = 0.0, high = step;
  while (high < 0.5 && gain(high) > target) {
    low = high;
    high += step;
  }
  if (high >= 0.5) return 0.5 / dt;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (low + high);
    (gain(mid) > target ? low : high) = mid;
  }
  return 0.5 * (low + high) / dt;
}

SavitzkyGolaySettings resolved_half_width(SavitzkyGolaySettings settings, double sample_period_s) {
  if (settings.half_width == 0 && sample_period_s > 0) {
    const double rows = std::round(kDefaultHalfWindow_s / sample_period_s);
    settings.half_width = static_cast<int>(std::clamp(rows, static_cast<double>(std::max(settings.order, 1)), 1e6));
  }
  return settings;
}

}  // namespace delta
