#pragma once
// Samples for identification (docs/model.md §4 log CSV, §5): read from a log, with θ̇ and θ̈ either as
// logged or estimated by a Savitzky–Golay differentiator, and the time window selected.
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "delta/identify/recording.hpp"
#include "delta/identify/savitzky_golay.hpp"

namespace delta {

struct CsvTable;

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

/// How a log's time stamps were read when its derivatives are estimated (docs/identification.md,
/// "Time stamps: jitter and gaps"): the stamps are taken as the ticks of a clock of one period
/// with jitter, and a spacing of two or more periods is a gap. The differentiator works on the
/// period's grid, within each segment between gaps, never across one.
struct SamplingSurvey {
  bool surveyed = false;          // false: derivatives as logged (no differentiation)
  double period_s = 0;            // the grid: stamped span over its periods, missing ones counted
  double jitter_rms_s = 0;        // stamps minus the grid [s]
  double jitter_max_s = 0;        // largest |stamp − grid| [s]
  long gaps = 0;                  // spacings of two periods or more
  long missing_samples = 0;       // the samples the gaps lack
  long segments = 1;              // stretches between gaps, differentiated apart
  long rows = 0;                  // rows read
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
  /// How long each logged torque was applied [s] (the control period); empty: one row spacing
  /// (a row per control tick). Pairs the torque with the Savitzky–Golay derivatives: the
  /// applied torque at t_k is the logged one of half a hold earlier, interpolated between rows.
  /// At most two row spacings.
  std::optional<double> torque_hold_s;
  /// A recording in a lab's own columns and units (identify --recording): read through the map.
  std::shared_ptr<const RecordingMap> recording;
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

/// One sample as a pass over a log gives it.
struct IdentificationSample {
  double t = 0;  // [s]
  long line = 0;  // in the file
  Eigen::Vector3d theta, dtheta, ddtheta, tau;  // [rad], [rad/s], [rad/s²], [N·m]
  double tracking_error = 0;  // |θ − θ_d| [rad], when the log has theta1_d..3
};

/// A log read for identification in constant memory whatever its length: parsed and checked
/// once (its numbers kept in a RowSpool), its samples derived again, derivatives and all, on each
/// pass (for_each). The same samples, bit for bit, as read_identification_log holds in memory.
class IdentificationLog {
 public:
  /// Reads and checks the file; the InputErrors of read_identification_log.
  IdentificationLog(const std::filesystem::path& file, const LogReadOptions& options);
  /// The same from rows already read (a CsvTable).
  IdentificationLog(const CsvTable& table, const LogReadOptions& options);
  ~IdentificationLog();
  IdentificationLog(IdentificationLog&&) noexcept;
  IdentificationLog& operator=(IdentificationLog&&) noexcept;

  const std::string& source() const { return source_; }
  DerivativeSource derivatives() const { return derivatives_; }
  const SavitzkyGolaySettings& differentiator() const { return differentiator_; }
  double sample_period_s() const { return sample_period_s_; }
  double cutoff_hz() const { return cutoff_hz_; }
  /// How long each torque row was applied [s] (LogReadOptions::torque_hold_s, else the row spacing).
  double torque_hold_s() const { return options_.torque_hold_s.value_or(sample_period_s_); }
  const DerivativeAgreement& logged_check() const { return logged_check_; }
  const SamplingSurvey& sampling() const { return sampling_; }
  /// What reading found doubtful but not wrong (a recording's fractional counts, huge currents).
  const std::vector<std::string>& warnings() const { return warnings_; }
  bool has_tracking_error() const { return error_ >= 0; }
  long size() const { return samples_; }  // samples in the window
  double t_from() const { return t_from_; }  // [s], first and last sample in the window
  double t_to() const { return t_to_; }

  /// Calls visit(samples, count) on consecutive blocks of the window's samples with t >= from,
  /// in order. Blocks hold at most kBlock samples.
  void for_each(const std::function<void(const IdentificationSample* samples, long count)>& visit,
                double from = -std::numeric_limits<double>::infinity()) const;
  static constexpr long kBlock = 1024;

  /// find_startup_transient over this log's samples.
  std::optional<StartupTransient> startup_transient() const;
  /// The samples in memory (plots, tests), from `from`.
  IdentificationSamples collect(double from = -std::numeric_limits<double>::infinity()) const;

 private:
  struct Rows;
  void read(const std::string& source, const std::vector<std::string>& names,
            const std::function<bool(const double*& values, long& line)>& next, const LogReadOptions& options);
  void survey(const LogReadOptions& options);
  void find_grid(double first_period_s);  // sampling_ and segment_starts_ from the stamps
  bool usable(long row, long segment_begin, long segment_end) const;
  std::string source_;
  LogReadOptions options_;
  std::unique_ptr<Rows> rows_;  // the spool and where each column is in it
  DerivativeSource derivatives_ = DerivativeSource::logged;
  SavitzkyGolaySettings differentiator_;
  double sample_period_s_ = 0, cutoff_hz_ = 0;
  DerivativeAgreement logged_check_;
  int error_ = -1;  // spool column of the tracking error, or -1
  long window_first_ = 0, window_last_ = 0;  // rows [first, last) are in the time window
  long first_sample_ = 0, last_sample_ = 0;  // the first usable row, one past the last
  long samples_ = 0;                          // usable rows: in the window, with a full filter window
  long half_width_ = 0;                       // the filter's M (0: derivatives as logged)
  std::vector<long> segment_starts_{0};       // first row of each segment between gaps
  SamplingSurvey sampling_;
  std::string time_name_ = "t";               // the time column as messages name it
  std::vector<std::string> warnings_;
  const RecordingRows* recording_ = nullptr;  // while a recording is read: its rows' checks
  std::vector<std::string> shown_names_;      // a recording's columns as messages name them
  double t_from_ = 0, t_to_ = 0;
  double settled_rad_ = 0;  // largest tracking error over the last half of the samples
};

/// Reads a log CSV: header-named columns in any order, extra columns ignored; needs t,
/// theta1..3, tau1..3. When any of dtheta1..3 / ddtheta1..3 is missing (or
/// estimate_derivatives), θ̇ and θ̈ come from the Savitzky–Golay differentiator on the grid of
/// the log's sample period (SamplingSurvey: jitter tolerated, gaps cut the log), and the torque is put on the same footing: τ at t_k is taken as
/// (τ_{k-1} + τ_k)/2 (τ_k is held over [t_k, t_{k+1})) and smoothed by the same filter.
/// The M samples at each end of each segment, which have no centred window, are dropped.
/// Throws InputError naming file:line and column for NaN/inf, non-increasing time or a spacing
/// that is no whole number of periods, missing columns, or too few samples in the window.
IdentificationSamples read_identification_log(const std::filesystem::path& file,
                                              const LogReadOptions& options);

/// The same from a table read by read_csv with identification_log_columns().
IdentificationSamples identification_samples(const CsvTable& table, const LogReadOptions& options);
/// {required, optional} columns of an identification log (optional: the derivatives, and the
/// desired angles theta1_d..3 for the tracking error).
std::pair<std::vector<std::string>, std::vector<std::string>> identification_log_columns();

}  // namespace delta
