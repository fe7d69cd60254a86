#pragma once
// Savitzky–Golay smoothing differentiator for uniformly sampled signals: at each sample, the
// least-squares polynomial of degree `order` through the 2M+1 samples centred on it, and that
// polynomial's value or derivative at the centre. Zero phase; the first and last M samples
// have no centred window and are not estimated.
#include <vector>

#include <Eigen/Core>

namespace delta {

struct SavitzkyGolaySettings {
  int half_width = 0;  // M [samples]; the window spans 2M+1 samples. 0: kDefaultHalfWindow_s of the log's rows
  int order = 4;       // polynomial degree, < 2M+1
};

/// The default half window [s]: M = 40 samples at 1 kHz, 20 at 500 Hz (docs/identification.md,
/// "Filter width": about 80 ms is the narrowest window that stays honest with an encoder).
inline constexpr double kDefaultHalfWindow_s = 0.04;

/// `settings` with a half width of 0 replaced by kDefaultHalfWindow_s over the row spacing
/// `sample_period_s` [s] (at least the order, so that the window can hold the polynomial).
SavitzkyGolaySettings resolved_half_width(SavitzkyGolaySettings settings, double sample_period_s);

class SavitzkyGolay {
 public:
  /// Throws InputError unless 1 <= order < 2M+1 and derivatives up to 2 are possible (order >= 2).
  explicit SavitzkyGolay(const SavitzkyGolaySettings& settings);

  int half_width() const { return settings_.half_width; }
  int order() const { return settings_.order; }

  /// Convolution weights (2M+1, oldest sample first) of the `derivative`-th derivative (0, 1
  /// or 2) at the window centre, for a sample spacing of 1.
  const Eigen::VectorXd& weights(int derivative) const { return weights_[derivative]; }

  /// The `derivative`-th derivative of x at sample `centre` (M <= centre < size - M), for a
  /// sample spacing dt [s]. `stride` steps through interleaved data.
  double apply(const double* x, long centre, int derivative, double dt, long stride = 1) const;

  /// apply() for three signals at once, derivatives 0 .. `derivatives` − 1 of each (the same
  /// numbers, summed in the same order): the window's first row at `first`, signal c at
  /// first[c], rows `stride` apart. out[3 d + c] is derivative d of signal c.
  void apply3(const double* first, long stride, int derivatives, double dt, double* out) const;

  /// Frequency [Hz] at which the smoothing (derivative 0) filter's gain first falls to 1/√2,
  /// for a sample spacing dt [s]: the differentiator's effective cut-off.
  double cutoff_hz(double dt) const;

 private:
  SavitzkyGolaySettings settings_;
  Eigen::VectorXd weights_[3];
};

}  // namespace delta
