#pragma once
// Samples for identification (docs/model.md §4 log CSV, §5): read from a log, with θ̇ and θ̈ either as
// logged or estimated by a Savitzky–Golay differentiator, and the time window selected.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "delta/savitzky_golay.hpp"

namespace delta {

enum class DerivativeSource {
  logged,     // the log's dtheta1..3, ddtheta1..3 columns, paired with tau as logged
  estimated,  // Savitzky–Golay from theta; tau filtered with the same smoothing filter
};

/// How well a log's own dtheta/ddtheta columns agree with the Savitzky–Golay derivatives of its
/// theta (docs/identification.md): a log whose derivative columns do not belong to its angles
/// would give a confident, wrong fit.
struct DerivativeAgreement {
  bool checked = false;  // false: too few or unevenly spaced samples to estimate (see reason)
  std::string reason;
  Eigen::Vector2d rms_difference = Eigen::Vector2d::Zero();  // logged − estimated: [rad/s], [rad/s²]
  Eigen::Vector2d allowed = Eigen::Vector2d::Zero();         // what noise and smoothing explain
  Eigen::Vector2d logged_rms = Eigen::Vector2d::Zero();      // of the logged columns
  double theta_noise_rad = 0;                                // estimated from theta's roughness
  bool agree() const { return !checked || (rms_difference.array() <= allowed.array()).all(); }
};

/// One line: which logged derivative disagrees, by how much, and what is allowed.
std::string derivative_disagreement(const DerivativeAgreement& check);

struct IdentificationSamples {
  std::string source;  // file name, for messages and the report
  std::vector<double> t;                 // [s]
  std::vector<Eigen::Vector3d> theta;    // [rad]
  std::vector<Eigen::Vector3d> dtheta;   // [rad/s]
  std::vector<Eigen::Vector3d> ddtheta;  // [rad/s²]
  std::vector<Eigen::Vector3d> tau;      // [N·m]
  std::vector<long> lines;               // line in the file of each sample
  DerivativeSource derivatives = DerivativeSource::logged;
  SavitzkyGolaySettings differentiator;  // used when derivatives == estimated
  double sample_period_s = 0;            // mean spacing of the samples read
  double cutoff_hz = 0;                  // the differentiator's -3 dB frequency, if estimated
  DerivativeAgreement logged_check;      // when derivatives == logged
  /// |θ − θ_d| of each sample [rad] (the logged angles against theta1_d..3), when the log has
  /// the desired angles (a delta-sim run's log does); empty otherwise.
  std::vector<double> tracking_error;

  std::size_t size() const { return t.size(); }
  /// The samples with t >= from (the same samples, derivatives and all: no re-differentiation).
  IdentificationSamples from(double from_s) const;
  /// These samples followed by `other`'s (a pooled fit over several logs; time restarts).
  void append(const IdentificationSamples& other);
  void reserve(std::size_t n);
  void push_back(double time, const Eigen::Vector3d& theta_k, const Eigen::Vector3d& dtheta_k,
                 const Eigen::Vector3d& ddtheta_k, const Eigen::Vector3d& tau_k, long line);
};

struct LogReadOptions {
  std::optional<double> from_s;  // keep samples with t >= from (after differentiation)
  std::optional<double> to_s;    // keep samples with t <= to
  bool estimate_derivatives = false;  // even when the log has dtheta/ddtheta columns
  SavitzkyGolaySettings differentiator;
  long minimum_samples = 20;  // fewer in the window is an InputError
  bool strict = false;        // logged derivatives that disagree with theta: InputError, not a warning
};

/// A log that starts far from its desired motion (a run started off the trajectory): its first
/// torques are the controller's transient, not the steady motion the split test is about.
struct StartupTransient {
  double peak_rad = 0;      // largest |θ − θ_d| before it settles
  double settled_rad = 0;   // largest |θ − θ_d| over the last half of the samples
  double settles_at_s = 0;  // from then on |θ − θ_d| <= 2 settled_rad
  double suggested_from_s = 0;  // settles_at_s rounded up to 2 significant digits
};
/// The start-up transient of samples with a tracking error, if there is a large one: the error
/// peaks at more than 10 times its settled level and settles after the first sample. The error
/// settles, by this definition, within the first half of the samples.
std::optional<StartupTransient> find_startup_transient(const IdentificationSamples& samples);

/// Reads a log CSV: header-named columns in any order, extra columns ignored; needs t,
/// theta1..3, tau1..3. When any of dtheta1..3 / ddtheta1..3 is missing (or
/// estimate_derivatives), θ̇ and θ̈ come from the Savitzky–Golay differentiator, which needs
/// uniform sampling, and the torque is put on the same footing: τ at t_k is taken as
/// (τ_{k-1} + τ_k)/2 (τ_k is held over [t_k, t_{k+1})) and smoothed by the same filter.
/// The M samples at each end that have no centred window are dropped.
/// Throws InputError naming file:line and column for NaN/inf, non-increasing or unevenly
/// spaced time, missing columns, or too few samples in the window.
IdentificationSamples read_identification_log(const std::filesystem::path& file,
                                              const LogReadOptions& options);

struct CsvTable;
/// The same from a table read by read_csv with identification_log_columns().
IdentificationSamples identification_samples(const CsvTable& table, const LogReadOptions& options);
/// {required, optional} columns of an identification log (optional: the derivatives, and the
/// desired angles theta1_d..3 for the tracking error).
std::pair<std::vector<std::string>, std::vector<std::string>> identification_log_columns();

}  // namespace delta
