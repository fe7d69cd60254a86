#include "delta/identify/identification_data.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "delta/io/csv.hpp"
#include "delta/io/escape.hpp"
#include "delta/errors.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/identify/row_spool.hpp"

namespace delta {

namespace {

const std::vector<std::string> kRequired = {"t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3"};
const std::vector<std::string> kDerivatives = {"dtheta1", "dtheta2", "dtheta3",
                                               "ddtheta1", "ddtheta2", "ddtheta3"};
const std::vector<std::string> kDesired = {"theta1_d", "theta2_d", "theta3_d"};

// Relative deviation from the mean spacing beyond which logged derivatives are not checked
// against the differentiator's (the check's filter assumes even spacing).
constexpr double kSpacingTolerance = 1e-3;
// Stamps are a clock's ticks with jitter: each spacing within this fraction of a period of a
// whole number of periods (one: the next sample; more: a gap), else the log is refused.
constexpr double kMaxJitterPeriods = 0.25;
// Spacings whose median is the period a log's stamps are first measured against.
constexpr std::size_t kPeriodSpacings = 64;
// A spacing of more than this many times the first one (11.6 days at 1 kHz) is a damaged stamp, not a gap.
constexpr double kMaxGapSpacings = 1e9;

bool in_window(double t, const LogReadOptions& options) {
  return (!options.from_s || t >= *options.from_s) && (!options.to_s || t <= *options.to_s);
}

// Bounds no real log reaches; beyond them a value is corrupt, and squared in the fit it would
// overflow (a cost of inf, a covariance of NaN) far from where the cause is.
struct PlausibleBound {
  const char* prefix;
  double limit;
  const char* unit;
};
constexpr PlausibleBound kPlausible[] = {
    {"theta", 1e3, "rad"}, {"dtheta", 1e5, "rad/s"}, {"ddtheta", 1e8, "rad/s^2"}, {"tau", 1e6, "N*m"}};

// The rows of a log as the spool keeps them: t, theta1..3, tau1..3, then dtheta1..3 and
// ddtheta1..3 when the derivatives are taken as logged, then |theta − theta_d| when the log has
// theta1_d..3. Line numbers are kept apart (LineNumbers): they are one more than the row
// before's, but for blank lines.
constexpr int kTime = 0, kTheta = 1, kTau = 4, kLogged = 7;

// The last rows of a stream, contiguous in memory, for centred filters: row k (counting from 0
// in the order pushed) is at row(k) for the newest `keep` + 1 rows at least.
class RowWindow {
 public:
  RowWindow(int width, long keep)
      : width_(width), keep_(keep), capacity_(keep + 256), buffer_(static_cast<std::size_t>(capacity_ * width)) {}
  double* push() {
    if (filled_ == capacity_) {
      std::copy(buffer_.end() - keep_ * width_, buffer_.end(), buffer_.begin());
      base_ += capacity_ - keep_;
      filled_ = keep_;
    }
    ++count_;
    return buffer_.data() + (filled_++) * width_;
  }
  const double* row(long k) const { return buffer_.data() + (k - base_) * width_; }
  long count() const { return count_; }

 private:
  int width_;
  long keep_, capacity_;
  std::vector<double> buffer_;
  long base_ = 0, filled_ = 0, count_ = 0;
};

// The segment of row k, for k that do not decrease: [begin, end) between gaps.
class SegmentCursor {
 public:
  SegmentCursor(const std::vector<long>& starts, long rows) : starts_(starts), rows_(rows) {}
  std::pair<long, long> at(long k) {
    while (next_ < starts_.size() && starts_[next_] <= k) ++next_;
    return {starts_[next_ - 1], next_ < starts_.size() ? starts_[next_] : rows_};
  }

 private:
  const std::vector<long>& starts_;
  long rows_;
  std::size_t next_ = 0;
};

// The start-up transient rule in two passes over the tracking errors (docs/identification.md):
// the first finds the settled level over the last half, the second where the error last exceeds
// twice that level and the peak before.
struct TransientScan {
  long samples = 0;
  double settled = 0;
  long last_exceed = -1;
  double running_peak = 0, peak = 0, settles_at = 0;
  bool want_time = false;
  void first(long i, double error) {
    if (i >= samples / 2) settled = std::max(settled, error);
  }
  void second(long i, double error, double t) {
    if (want_time) {
      settles_at = t;
      want_time = false;
    }
    running_peak = std::max(running_peak, error);
    if (error > 2 * settled) {
      last_exceed = i;
      peak = running_peak;
      want_time = true;
    }
  }
  std::optional<StartupTransient> result() const {
    if (last_exceed < 0 || !(peak > 10 * settled)) return std::nullopt;
    StartupTransient transient;
    transient.settled_rad = settled;
    transient.peak_rad = peak;
    transient.settles_at_s = settles_at;
    // Rounded up to 2 significant digits, so that --from lands after the transient.
    const double t = transient.settles_at_s;
    const double unit = t > 0 ? std::pow(10.0, std::floor(std::log10(t)) - 1) : 1.0;
    transient.suggested_from_s = t > 0 ? std::ceil(t / unit - 1e-9) * unit : t;
    return transient;
  }
};
constexpr long kTransientMinimumSamples = 20;

}  // namespace

void IdentificationSamples::reserve(std::size_t n) {
  t.reserve(n);
  theta.reserve(n);
  dtheta.reserve(n);
  ddtheta.reserve(n);
  tau.reserve(n);
  lines.reserve(n);
}

void IdentificationSamples::push_back(double time, const Eigen::Vector3d& theta_k,
                                      const Eigen::Vector3d& dtheta_k,
                                      const Eigen::Vector3d& ddtheta_k,
                                      const Eigen::Vector3d& tau_k, long line) {
  t.push_back(time);
  theta.push_back(theta_k);
  dtheta.push_back(dtheta_k);
  ddtheta.push_back(ddtheta_k);
  tau.push_back(tau_k);
  lines.push_back(line);
}

IdentificationSamples IdentificationSamples::from(double from_s) const {
  IdentificationSamples kept = *this;
  const auto first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), from_s) - t.begin());
  const auto cut = [first](auto& values) {
    if (!values.empty()) values.erase(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(first));
  };
  cut(kept.t);
  cut(kept.theta);
  cut(kept.dtheta);
  cut(kept.ddtheta);
  cut(kept.tau);
  cut(kept.lines);
  cut(kept.tracking_error);
  return kept;
}

std::optional<StartupTransient> find_startup_transient(const IdentificationSamples& samples) {
  const std::vector<double>& error = samples.tracking_error;
  const long n = static_cast<long>(error.size());
  if (n < kTransientMinimumSamples || n != static_cast<long>(samples.size())) return std::nullopt;
  TransientScan scan;
  scan.samples = n;
  for (long i = 0; i < n; ++i) scan.first(i, error[static_cast<std::size_t>(i)]);
  // The settled sample is within the first half (the last half is within the band).
  for (long i = 0; i < n; ++i) scan.second(i, error[static_cast<std::size_t>(i)], samples.t[static_cast<std::size_t>(i)]);
  return scan.result();
}

std::pair<std::vector<std::string>, std::vector<std::string>> identification_log_columns() {
  std::vector<std::string> optional = kDerivatives;
  optional.insert(optional.end(), kDesired.begin(), kDesired.end());
  return {kRequired, optional};
}


std::string derivative_disagreement(const DerivativeAgreement& check) {
  std::ostringstream text;
  text.precision(3);
  text << "the logged derivative columns disagree with the derivatives of theta:";
  const char* names[] = {"dtheta", "ddtheta"};
  const char* units[] = {"rad/s", "rad/s^2"};
  for (int d = 0; d < 2; ++d) {
    if (check.rms_difference[d] <= check.allowed[d]) continue;
    text << " " << names[d] << " differs by " << check.rms_difference[d] << " " << units[d] << " rms (noise and smoothing explain "
         << check.allowed[d] << "; the column's rms is " << check.logged_rms[d] << ")";
  }
  return text.str();
}

// The line of each row: one more than the row before's, but where recorded (the first row, and
// rows after blank lines).
class LineNumbers {
 public:
  void add(long row, long line) {
    if (jumps_.empty() || line != last_ + 1) jumps_.emplace_back(row, line);
    last_ = line;
  }
  // Lines of the rows in order.
  class Cursor {
   public:
    explicit Cursor(const LineNumbers& lines) : jumps_(lines.jumps_) {}
    long next() {
      if (jump_ < jumps_.size() && jumps_[jump_].first == row_) line_ = jumps_[jump_++].second - 1;
      ++row_;
      return ++line_;
    }

   private:
    const std::vector<std::pair<long, long>>& jumps_;
    std::size_t jump_ = 0;
    long row_ = 0, line_ = 0;
  };

 private:
  std::vector<std::pair<long, long>> jumps_;  // (row, line)
  long last_ = 0;
};

struct IdentificationLog::Rows {
  RowSpool spool;
  int width;
  LineNumbers lines;
  Rows(int width_, const std::string& source) : spool(width_, source), width(width_) {}
};

IdentificationLog::IdentificationLog(const std::filesystem::path& file, const LogReadOptions& options) {
  if (options.from_s && options.to_s && !(*options.from_s < *options.to_s)) {
    throw InputError("--from " + format_number(*options.from_s) + " must be less than --to " +
                     format_number(*options.to_s));
  }
  if (options.recording) {  // the lab's columns, converted row by row into t, theta, tau in SI
    const RecordingMap& map = *options.recording;
    CsvRowReader reader(file, recording_columns(map));
    const std::vector<std::string> names{"t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3"};
    // Messages name the recording's columns, with what each became.
    const std::vector<std::string> columns = recording_columns(map);
    std::size_t c = 0;
    // (A header is someone else's text: shown escaped, as every name in a message.)
    time_name_ = map.time_column.empty() ? "t (from time.rate_hz)" : visible_text(columns[c++]) + " (as t [s])";
    shown_names_.push_back(time_name_);
    for (std::size_t k = 1; k < names.size(); ++k) shown_names_.push_back(visible_text(columns[c++]) + " (as " + names[k] + ")");
    std::vector<std::string> shown_columns;
    for (const std::string& column : columns) shown_columns.push_back(visible_text(column));
    RecordingRows recording(map, reader.source(), shown_columns);
    recording_ = &recording;
    long rows = 0;
    read(reader.source(), names, [&](const double*& values, long& line) {
      if (!reader.next()) return false;
      line = reader.line();
      values = recording.convert(reader.values(), rows++, line).data();
      return true;
    }, options);
    recording_ = nullptr;
    warnings_.insert(warnings_.end(), recording.warnings().begin(), recording.warnings().end());
    return;
  }
  const auto [required, optional] = identification_log_columns();
  CsvRowReader reader(file, required, optional);
  read(reader.source(), reader.names(), [&reader](const double*& values, long& line) {
    if (!reader.next()) return false;
    values = reader.values();
    line = reader.line();
    return true;
  }, options);
}

IdentificationLog::IdentificationLog(const CsvTable& table, const LogReadOptions& options) {
  std::vector<double> values(table.names.size());
  std::size_t row = 0;
  read(table.source, table.names, [&](const double*& out, long& line) {
    if (row == table.rows()) return false;
    for (std::size_t c = 0; c < values.size(); ++c) values[c] = table.data[c][row];
    out = values.data();
    line = table.lines[row++];
    return true;
  }, options);
}

IdentificationLog::~IdentificationLog() = default;
IdentificationLog::IdentificationLog(IdentificationLog&&) noexcept = default;
IdentificationLog& IdentificationLog::operator=(IdentificationLog&&) noexcept = default;

namespace {

// Every value of a row within its column's plausible bound (none: no bound), else InputError.
void require_plausible(const std::string& source, long line, const std::vector<std::string>& names, const double* values,
                       const std::vector<const PlausibleBound*>& bound_of) {
  for (std::size_t c = 0; c < names.size(); ++c) {
    const PlausibleBound* bound = bound_of[c];
    if (bound == nullptr || std::abs(values[c]) <= bound->limit) continue;
    std::ostringstream message;
    message << source << ":" << line << ": column " << names[c] << " = " << values[c] << ": beyond any physical value (|"
            << bound->prefix << "| <= " << bound->limit << " " << bound->unit << "); is the log corrupt?";
    throw InputError(message.str());
  }
}

// The torque hold [s] against the row spacing [s]: more than 0, at most two rows.
void require_torque_hold(const std::string& source, double hold_s, double row_spacing_s) {
  if (hold_s > 0 && hold_s <= 2 * row_spacing_s * (1 + 1e-6)) return;
  std::ostringstream message;
  message << source << ": the torque hold (--torque-hold, by default the config's controller.period) = " << hold_s
          << " s: expected more than 0 and at most twice the log's row spacing (" << 2 * row_spacing_s << " s; rows every "
          << row_spacing_s << " s)";
  throw InputError(message.str());
}

}  // namespace

void IdentificationLog::read(const std::string& source, const std::vector<std::string>& names,
                             const std::function<bool(const double*& values, long& line)>& next,
                             const LogReadOptions& options) {
  source_ = source;
  options_ = options;
  differentiator_ = options.differentiator;
  const auto find = [&names](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  };
  bool logged = !options.estimate_derivatives;
  for (const std::string& name : kDerivatives) logged = logged && find(name) >= 0;
  const bool desired = find(kDesired[0]) >= 0 && find(kDesired[1]) >= 0 && find(kDesired[2]) >= 0;
  derivatives_ = logged ? DerivativeSource::logged : DerivativeSource::estimated;
  // Where each spooled number comes from in a row.
  std::vector<int> from_field = {find("t")};
  for (const char* prefix : {"theta", "tau"}) {
    for (int j = 1; j <= 3; ++j) from_field.push_back(find(prefix + std::to_string(j)));
  }
  if (logged) {
    for (const std::string& name : kDerivatives) from_field.push_back(find(name));
  }
  std::array<int, 3> desired_fields{};
  if (desired) {
    error_ = static_cast<int>(from_field.size());
    for (std::size_t j = 0; j < 3; ++j) desired_fields[j] = find(kDesired[j]);
    from_field.push_back(-1);
  }
  const int width = static_cast<int>(from_field.size());
  rows_ = std::make_unique<Rows>(width, source_);

  // The plausibility bound of each column read.
  std::vector<const PlausibleBound*> bound_of(names.size(), nullptr);
  for (const PlausibleBound& bound : kPlausible) {
    for (int j = 1; j <= 3; ++j) {
      const int c = find(bound.prefix + std::to_string(j));
      if (c >= 0) bound_of[static_cast<std::size_t>(c)] = &bound;
    }
  }
  std::vector<double> row(static_cast<std::size_t>(width));
  const double* values = nullptr;
  long line = 0, count = 0, window_first = -1, window_last = -1;
  double first_t = 0, previous_t = 0;
  std::vector<double> first_spacings;
  const std::vector<std::string>& shown = shown_names_.empty() ? names : shown_names_;
  while (next(values, line)) {
    require_plausible(source_, line, shown, values, bound_of);
    const double t = values[from_field[kTime]];
    if (count > 0 && !(t > previous_t)) {
      std::ostringstream message;
      message.precision(10);
      message << source_ << ":" << line << ": column " << time_name_ << " = " << t << ": must be greater than the previous row's "
              << previous_t;
      throw InputError(message.str());
    }
    if (count > 1 && !(t - previous_t <= kMaxGapSpacings * first_spacings.front())) {
      std::ostringstream message;
      message << source_ << ":" << line << ": column " << time_name_ << " = " << format_number(t) << " s: "
              << format_measurement(t - previous_t) << " s after the row before, " << format_measurement((t - previous_t) / first_spacings.front())
              << " times the first rows' spacing (" << format_measurement(first_spacings.front())
              << " s): no recording pauses that long; is the stamp damaged?";
      throw InputError(message.str());
    }
    if (count > 0 && first_spacings.size() < kPeriodSpacings) first_spacings.push_back(t - previous_t);
    if (count == 0) first_t = t;
    previous_t = t;
    if (in_window(t, options)) {
      if (window_first < 0) window_first = count;
      window_last = count + 1;
    }
    for (int c = 0; c < width; ++c) {
      if (c != error_) row[static_cast<std::size_t>(c)] = values[from_field[static_cast<std::size_t>(c)]];
    }
    if (error_ >= 0) {
      const Eigen::Vector3d error(row[kTheta] - values[desired_fields[0]], row[kTheta + 1] - values[desired_fields[1]],
                                  row[kTheta + 2] - values[desired_fields[2]]);
      row[static_cast<std::size_t>(error_)] = error.norm();
    }
    rows_->lines.add(count, line);
    rows_->spool.append(row.data());
    ++count;
  }
  if (count < 2) {
    throw InputError(source_ + ": " + std::to_string(count) + " data row(s): expected at least " +
                     std::to_string(options.minimum_samples));
  }
  if (window_first < 0) window_first = window_last = 0;
  window_first_ = window_first;
  window_last_ = window_last;
  sampling_.rows = count;
  if (logged) {
    sample_period_s_ = (previous_t - first_t) / static_cast<double>(count - 1);
  } else {
    std::sort(first_spacings.begin(), first_spacings.end());
    if (recording_) recording_->check_rate(first_spacings[first_spacings.size() / 2]);  // a wrong time unit, before the grid's messages
    find_grid(first_spacings[first_spacings.size() / 2]);
  }
  differentiator_ = resolved_half_width(differentiator_, sample_period_s_);
  if (options.torque_hold_s) require_torque_hold(source_, *options.torque_hold_s, sample_period_s_);
  if (!logged) {
    const SavitzkyGolay filter(differentiator_);
    half_width_ = filter.half_width();
    const long m = half_width_;
    cutoff_hz_ = filter.cutoff_hz(sample_period_s_);
    if (count < 2 * m + 1 + options.minimum_samples) {
      throw InputError(source_ + ": " + std::to_string(count) + " data rows: the differentiator (" +
                       std::to_string(2 * m + 1) + "-sample window) needs at least " +
                       std::to_string(2 * m + 1 + options.minimum_samples));
    }
  }
  // The usable rows: in the window, and M rows or more inside their segment.
  first_sample_ = -1;
  last_sample_ = 0;
  for (std::size_t s = 0; s < segment_starts_.size(); ++s) {
    const long begin = segment_starts_[s], end = s + 1 < segment_starts_.size() ? segment_starts_[s + 1] : count;
    const long low = std::max(begin + half_width_, window_first_), high = std::min(end - half_width_, window_last_);
    if (high <= low) continue;
    if (first_sample_ < 0) first_sample_ = low;
    last_sample_ = high;
    samples_ += high - low;
  }
  if (first_sample_ < 0) first_sample_ = last_sample_ = 0;
  survey(options);
  if (logged && options.strict && !logged_check_.agree()) {
    throw InputError(source_ + ": " + derivative_disagreement(logged_check_) +
                     " (--strict); use --estimate-derivatives to fit from theta alone");
  }
  if (size() < options.minimum_samples) {
    std::string window;
    if (options.from_s || options.to_s) {
      window = " in the window [" + (options.from_s ? format_number(*options.from_s) : "start") + ", " +
               (options.to_s ? format_number(*options.to_s) : "end") + "] s";
    }
    std::string segments;
    if (sampling_.gaps > 0) {
      segments = " (" + std::to_string(sampling_.gaps) + " gap(s) in the stamps cut the log into " +
                 std::to_string(sampling_.segments) + " segments, each differentiated apart and losing its first and last " +
                 std::to_string(half_width_) + " rows)";
    }
    throw InputError(source_ + ": " + std::to_string(size()) + " usable sample(s)" + window + segments + ": expected at least " +
                     std::to_string(options.minimum_samples));
  }
}

bool IdentificationLog::usable(long row, long segment_begin, long segment_end) const {
  return row >= std::max(segment_begin + half_width_, window_first_) && row < std::min(segment_end - half_width_, window_last_);
}

// The stamps against a clock of one period: each spacing a whole number of periods within
// kMaxJitterPeriods of the period first measured (a gap where more than one), the period then
// the stamped span over its periods, and the jitter the stamps' distance from that grid.
void IdentificationLog::find_grid(double first_period_s) {
  const int width = rows_->width;
  double first_t = 0, previous_t = 0;
  long k = 0, periods = 0;
  {
    LineNumbers::Cursor lines(rows_->lines);
    rows_->spool.read([&](const double* rows, long count) {
      for (long r = 0; r < count; ++r, ++k) {
        const double t = rows[r * width + kTime];
        const long line = lines.next();
        if (k == 0) {
          first_t = previous_t = t;
          continue;
        }
        const double spacing = (t - previous_t) / first_period_s;
        const double whole = std::round(spacing);
        if (whole < 1 || std::abs(spacing - whole) > kMaxJitterPeriods) {
          std::ostringstream message;
          message.precision(10);
          message << source_ << ":" << line << ": column " << time_name_ << " = " << t << ": spacing " << t - previous_t
                  << " s is no whole number of the log's sample period " << first_period_s
                  << " s (the median of its first spacings) within " << kMaxJitterPeriods * 100
                  << "%: identify reads the stamps as a clock's ticks with jitter, and longer spacings as gaps of whole "
                     "periods (docs/identification.md); resample the log to one rate, or give the derivative columns";
          throw InputError(message.str());
        }
        if (whole >= 2) {
          segment_starts_.push_back(k);
          ++sampling_.gaps;
          sampling_.missing_samples += static_cast<long>(whole) - 1;
        }
        periods += static_cast<long>(whole);
        previous_t = t;
      }
    });
  }
  sample_period_s_ = (previous_t - first_t) / static_cast<double>(periods);
  sampling_.surveyed = true;
  sampling_.period_s = sample_period_s_;
  sampling_.segments = static_cast<long>(segment_starts_.size());
  // The jitter: each stamp against the grid first_t + K·period, K counting the missing samples.
  double squares = 0, largest = 0, previous = first_t;
  long grid = 0;
  k = 0;
  rows_->spool.read([&](const double* rows, long count) {
    for (long r = 0; r < count; ++r, ++k) {
      const double t = rows[r * width + kTime];
      if (k > 0) grid += std::lround((t - previous) / first_period_s);
      previous = t;
      const double off = t - (first_t + static_cast<double>(grid) * sample_period_s_);
      squares += off * off;
      largest = std::max(largest, std::abs(off));
    }
  });
  sampling_.jitter_rms_s = std::sqrt(squares / static_cast<double>(k));
  sampling_.jitter_max_s = largest;
}

// One pass over the rows: the spacing (the differentiator needs it even), the logged derivatives
// against the Savitzky–Golay derivatives of theta, the window's first and last time, and the
// settled tracking error.
void IdentificationLog::survey(const LogReadOptions& options) {
  const int width = rows_->width;
  const bool logged = derivatives_ == DerivativeSource::logged;
  const SavitzkyGolay filter(differentiator_);
  const long m = filter.half_width();
  const double dt = sample_period_s_;
  bool uneven = false;
  // Logged derivatives against the filter's (docs/identification.md): over the rows in the window
  // that have a centred filter window. Allowed: 3 standard deviations of the estimate's noise
  // (theta's noise σ from its roughness, through the filter's weights) plus 5 % of the logged
  // signal (what smoothing a real motion changes).
  Eigen::Vector2d squared_difference = Eigen::Vector2d::Zero(), squared_logged = Eigen::Vector2d::Zero();
  double squared_roughness = 0;
  long checked = 0;
  RowWindow window(width, 2 * m);
  TransientScan scan;
  scan.samples = size();
  double previous_t = 0;
  const auto check_centre = [&](long k) {  // row k, whose window ends at the newest row
    const double* row = window.row(k);
    if (!in_window(row[kTime], options)) return;
    double estimate[9];  // derivative d of theta_j at 3 d + j
    filter.apply3(window.row(k - m) + kTheta, width, 3, dt, estimate);
    for (int j = 0; j < 3; ++j) {
      const double roughness = row[kTheta + j] - estimate[j];
      squared_roughness += roughness * roughness;  // = std::pow(·, 2), both correctly rounded
      for (int d = 0; d < 2; ++d) {
        const double value = row[kLogged + 3 * d + j];
        const double difference = value - estimate[3 * (d + 1) + j];
        squared_difference[d] += difference * difference;
        squared_logged[d] += value * value;
      }
    }
    ++checked;
  };
  SegmentCursor segment(segment_starts_, sampling_.rows);
  long k = 0, used = 0;  // the row, and the usable rows before it
  rows_->spool.read([&](const double* rows, long count) {
    for (long r = 0; r < count; ++r, ++k) {
      const double* row = rows + r * width;
      const double t = row[kTime];
      if (k > 0 && logged) {
        const double spacing = t - previous_t;
        if (std::abs(spacing - sample_period_s_) > kSpacingTolerance * sample_period_s_) uneven = true;
      }
      previous_t = t;
      if (k == first_sample_) t_from_ = t;
      if (k == last_sample_ - 1) t_to_ = t;
      if (error_ >= 0) {
        const auto [begin, end] = segment.at(k);
        if (usable(k, begin, end)) scan.first(used++, row[error_]);
      }
      if (!logged) continue;  // only the logged-derivative check needs the rows around each one
      std::copy(row, row + width, window.push());
      if (k >= 2 * m) check_centre(k - m);  // the row whose window ends here
    }
  });
  settled_rad_ = scan.settled;
  if (!logged) return;
  DerivativeAgreement& check = logged_check_;
  if (uneven) {
    check.reason = "the samples are not evenly spaced";
    return;
  }
  if (checked < options.minimum_samples) {
    check.reason = "too few samples with a full " + std::to_string(2 * m + 1) + "-sample window";
    return;
  }
  const double samples = 3.0 * static_cast<double>(checked);
  check.checked = true;
  check.rms_difference = (squared_difference / samples).cwiseSqrt();
  check.logged_rms = (squared_logged / samples).cwiseSqrt();
  // The smoothing residual of white noise has variance σ² (1 − ‖w0‖²).
  const double centre = filter.weights(0).squaredNorm();
  check.theta_noise_rad = std::sqrt(squared_roughness / samples / std::max(1e-12, 1.0 - centre));
  for (int d = 0; d < 2; ++d) {
    const double noise = check.theta_noise_rad * filter.weights(d + 1).norm() / std::pow(dt, d + 1);
    check.allowed[d] = 3 * noise + 0.05 * check.logged_rms[d] + 1e-12;
  }
}

void IdentificationLog::for_each(const std::function<void(const IdentificationSample* samples, long count)>& visit,
                                 double from) const {
  const int width = rows_->width;
  const bool logged = derivatives_ == DerivativeSource::logged;
  const SavitzkyGolay filter(differentiator_);
  const long m = logged ? 0 : filter.half_width();
  const double dt = sample_period_s_;
  // The window's rows: the spooled row, then τ at the sample instant. τ_k is held over
  // [t_k, t_k + hold), so the torque the motion responds to at t_k is, smoothed, the controller's
  // of hold/2 earlier (the zero-order hold's delay): interpolated between the rows, the weight
  // hold / (2 dt) on the previous row's (1/2 with a row per tick: the mean of the values held on
  // either side of t_k).
  const double hold = options_.torque_hold_s.value_or(dt);
  const double previous_weight = std::clamp(hold / (2 * dt), 0.0, 1.0);
  const int tau_at = width, line_at = width + 3, stride = width + 4;
  RowWindow window(stride, 2 * m);
  std::vector<IdentificationSample> block(static_cast<std::size_t>(kBlock));
  long filled = 0;
  SegmentCursor segment(segment_starts_, sampling_.rows);
  std::size_t next_start = 0;  // the next segment's first row, in segment_starts_
  const auto emit = [&](long k) {
    const double* row = window.row(k);
    const auto [begin, end] = segment.at(k);
    if (!usable(k, begin, end) || row[kTime] < from) return;
    IdentificationSample& s = block[static_cast<std::size_t>(filled++)];
    s.t = row[kTime];
    s.line = static_cast<long>(row[line_at]);
    if (logged) {
      for (int j = 0; j < 3; ++j) {
        s.theta[j] = row[kTheta + j];
        s.dtheta[j] = row[kLogged + j];
        s.ddtheta[j] = row[kLogged + 3 + j];
        s.tau[j] = row[kTau + j];
      }
    } else {
      const double* first = window.row(k - m);
      double theta[9];
      filter.apply3(first + kTheta, stride, 3, dt, theta);
      filter.apply3(first + tau_at, stride, 1, dt, s.tau.data());
      for (int j = 0; j < 3; ++j) {
        s.theta[j] = theta[j];
        s.dtheta[j] = theta[3 + j];
        s.ddtheta[j] = theta[6 + j];
      }
    }
    if (error_ >= 0) s.tracking_error = row[error_];
    if (filled == kBlock) {
      visit(block.data(), filled);
      filled = 0;
    }
  };
  const double* previous = nullptr;
  std::vector<double> previous_tau(3);
  LineNumbers::Cursor lines(rows_->lines);
  rows_->spool.read([&](const double* rows, long count) {
    for (long r = 0; r < count; ++r) {
      const double* row = rows + r * width;
      const long k = window.count();
      if (k >= last_sample_ + m) return;
      double* into = window.push();
      std::copy(row, row + width, into);
      into[line_at] = static_cast<double>(lines.next());
      // A segment's first row has no row before it (across a gap is not before).
      const bool starts = next_start < segment_starts_.size() && segment_starts_[next_start] == k;
      if (starts) ++next_start;
      for (int j = 0; j < 3; ++j) {
        const double before = previous && !starts ? previous_tau[static_cast<std::size_t>(j)] : row[kTau + j];
        into[tau_at + j] = previous_weight * before + (1 - previous_weight) * row[kTau + j];
        previous_tau[static_cast<std::size_t>(j)] = row[kTau + j];
      }
      previous = row;
      if (k >= 2 * m) emit(k - m);
    }
  });
  if (filled > 0) visit(block.data(), filled);
}

std::optional<StartupTransient> IdentificationLog::startup_transient() const {
  if (error_ < 0 || size() < kTransientMinimumSamples) return std::nullopt;
  TransientScan scan;
  scan.samples = size();
  scan.settled = settled_rad_;
  const int width = rows_->width;
  SegmentCursor segment(segment_starts_, sampling_.rows);
  long k = 0, used = 0;
  rows_->spool.read([&](const double* rows, long count) {
    for (long r = 0; r < count; ++r, ++k) {
      const auto [begin, end] = segment.at(k);
      if (!usable(k, begin, end)) continue;
      const double* row = rows + r * width;
      scan.second(used++, row[error_], row[kTime]);
    }
  });
  return scan.result();
}

IdentificationSamples IdentificationLog::collect(double from) const {
  IdentificationSamples samples;
  samples.source = source_;
  samples.derivatives = derivatives_;
  samples.differentiator = differentiator_;
  samples.sample_period_s = sample_period_s_;
  samples.cutoff_hz = cutoff_hz_;
  samples.logged_check = logged_check_;
  samples.reserve(static_cast<std::size_t>(size()));
  for_each([&](const IdentificationSample* block, long count) {
    for (long i = 0; i < count; ++i) {
      const IdentificationSample& s = block[i];
      samples.push_back(s.t, s.theta, s.dtheta, s.ddtheta, s.tau, s.line);
      if (error_ >= 0) samples.tracking_error.push_back(s.tracking_error);
    }
  }, from);
  return samples;
}

IdentificationSamples read_identification_log(const std::filesystem::path& file, const LogReadOptions& options) {
  return IdentificationLog(file, options).collect();
}

IdentificationSamples identification_samples(const CsvTable& table, const LogReadOptions& options) {
  return IdentificationLog(table, options).collect();
}

}  // namespace delta
