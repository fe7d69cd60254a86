#include "delta/identification_data.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "delta/csv.hpp"
#include "delta/errors.hpp"
#include "delta/json_reader.hpp"

namespace delta {

namespace {

const std::vector<std::string> kRequired = {"t", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3"};
const std::vector<std::string> kDerivatives = {"dtheta1", "dtheta2", "dtheta3",
                                               "ddtheta1", "ddtheta2", "ddtheta3"};
const std::vector<std::string> kDesired = {"theta1_d", "theta2_d", "theta3_d"};

// Relative deviation from the mean spacing beyond which the differentiator refuses a log.
constexpr double kSpacingTolerance = 1e-3;

// The three columns prefix1..3 of a table, looked up once.
struct Columns3 {
  const std::vector<double>* c[3];
  Columns3(const CsvTable& table, const std::string& prefix, const std::string& suffix = "")
      : c{&table.column(prefix + "1" + suffix), &table.column(prefix + "2" + suffix), &table.column(prefix + "3" + suffix)} {}
  Eigen::Vector3d operator[](std::size_t row) const { return {(*c[0])[row], (*c[1])[row], (*c[2])[row]}; }
};

double check_uniform_spacing(const CsvTable& table) {
  const std::vector<double>& t = table.column("t");
  const double period = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  for (std::size_t row = 1; row < t.size(); ++row) {
    const double spacing = t[row] - t[row - 1];
    if (std::abs(spacing - period) > kSpacingTolerance * period) {
      throw InputError(table.where(row) + ": column t = " + format_number(t[row]) + ": spacing " +
                       format_number(spacing) + " s differs from the log's mean " + format_number(period) +
                       " s by more than 0.1%; estimating dtheta/ddtheta needs uniform sampling "
                       "(or log the dtheta1..3 and ddtheta1..3 columns)");
    }
  }
  return period;
}

bool in_window(double t, const LogReadOptions& options) {
  return (!options.from_s || t >= *options.from_s) && (!options.to_s || t <= *options.to_s);
}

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

void IdentificationSamples::append(const IdentificationSamples& other) {
  const bool errors = tracking_error.size() == size() && other.tracking_error.size() == other.size();
  const auto join = [](auto& into, const auto& more) { into.insert(into.end(), more.begin(), more.end()); };
  join(t, other.t);
  join(theta, other.theta);
  join(dtheta, other.dtheta);
  join(ddtheta, other.ddtheta);
  join(tau, other.tau);
  join(lines, other.lines);
  if (errors) {
    join(tracking_error, other.tracking_error);
  } else {
    tracking_error.clear();
  }
  source += " + " + other.source;
}

std::optional<StartupTransient> find_startup_transient(const IdentificationSamples& samples) {
  const std::vector<double>& error = samples.tracking_error;
  const std::size_t n = error.size();
  if (n < 20 || n != samples.size()) return std::nullopt;
  StartupTransient transient;
  transient.settled_rad = *std::max_element(error.begin() + static_cast<std::ptrdiff_t>(n / 2), error.end());
  const double band = 2 * transient.settled_rad;
  std::size_t settled = n;  // the first sample from which the error stays within the band
  while (settled > 0 && error[settled - 1] <= band) --settled;
  if (settled == 0) return std::nullopt;  // within the band from the start
  transient.peak_rad = *std::max_element(error.begin(), error.begin() + static_cast<std::ptrdiff_t>(settled));
  if (!(transient.peak_rad > 10 * transient.settled_rad)) return std::nullopt;
  transient.settles_at_s = samples.t[settled];
  // Rounded up to 2 significant digits, so that --from lands after the transient.
  const double t = transient.settles_at_s;
  const double unit = t > 0 ? std::pow(10.0, std::floor(std::log10(t)) - 1) : 1.0;
  transient.suggested_from_s = t > 0 ? std::ceil(t / unit - 1e-9) * unit : t;
  return transient;
}

std::pair<std::vector<std::string>, std::vector<std::string>> identification_log_columns() {
  std::vector<std::string> optional = kDerivatives;
  optional.insert(optional.end(), kDesired.begin(), kDesired.end());
  return {kRequired, optional};
}

IdentificationSamples read_identification_log(const std::filesystem::path& file,
                                              const LogReadOptions& options) {
  if (options.from_s && options.to_s && !(*options.from_s < *options.to_s)) {
    throw InputError("--from " + format_number(*options.from_s) + " must be less than --to " +
                     format_number(*options.to_s));
  }
  const auto [required, optional] = identification_log_columns();
  return identification_samples(read_csv(file, required, optional), options);
}

namespace {

// Bounds no real log reaches; beyond them a value is corrupt, and squared in the fit it would
// overflow (a cost of inf, a covariance of NaN) far from where the cause is.
struct PlausibleBound {
  const char* prefix;
  double limit;
  const char* unit;
};
constexpr PlausibleBound kPlausible[] = {
    {"theta", 1e3, "rad"}, {"dtheta", 1e5, "rad/s"}, {"ddtheta", 1e8, "rad/s^2"}, {"tau", 1e6, "N*m"}};

void require_plausible(const CsvTable& table) {
  for (const PlausibleBound& bound : kPlausible) {
    for (int j = 1; j <= 3; ++j) {
      const std::string name = bound.prefix + std::to_string(j);
      if (!table.has(name)) continue;
      const std::vector<double>& values = table.column(name);
      for (std::size_t row = 0; row < values.size(); ++row) {
        if (std::abs(values[row]) <= bound.limit) continue;
        std::ostringstream message;
        message << table.where(row) << ": column " << name << " = " << values[row] << ": beyond any physical value (|"
                << bound.prefix << "| <= " << bound.limit << " " << bound.unit << "); is the log corrupt?";
        throw InputError(message.str());
      }
    }
  }
}

// The logged dtheta and ddtheta against the Savitzky–Golay derivatives of theta, over the rows
// in the window that have a centred filter window. Allowed: 3 standard deviations of the
// estimate's noise (theta's noise σ from its roughness, through the filter's weights) plus 5 %
// of the logged signal (what smoothing a real motion changes).
DerivativeAgreement check_logged_derivatives(const CsvTable& table, const LogReadOptions& options) {
  DerivativeAgreement check;
  double dt = 0;
  try {
    dt = check_uniform_spacing(table);
  } catch (const InputError&) {
    check.reason = "the samples are not evenly spaced";
    return check;
  }
  const SavitzkyGolay filter(options.differentiator);
  const long m = filter.half_width();
  const long n = static_cast<long>(table.rows());
  const std::vector<double>& t = table.column("t");
  Eigen::Vector2d squared_difference = Eigen::Vector2d::Zero(), squared_logged = Eigen::Vector2d::Zero();
  double squared_roughness = 0;
  long count = 0;
  for (int j = 1; j <= 3; ++j) {
    const std::string joint = std::to_string(j);
    const double* theta = table.column("theta" + joint).data();
    const std::vector<double>* logged[] = {&table.column("dtheta" + joint), &table.column("ddtheta" + joint)};
    for (long k = m; k < n - m; ++k) {
      if (!in_window(t[static_cast<std::size_t>(k)], options)) continue;
      squared_roughness += std::pow(theta[k] - filter.apply(theta, k, 0, dt), 2);
      for (int d = 0; d < 2; ++d) {
        const double value = (*logged[d])[static_cast<std::size_t>(k)];
        squared_difference[d] += std::pow(value - filter.apply(theta, k, d + 1, dt), 2);
        squared_logged[d] += value * value;
      }
      if (j == 1) ++count;
    }
  }
  if (count < options.minimum_samples) {
    check.reason = "too few samples with a full " + std::to_string(2 * m + 1) + "-sample window";
    return check;
  }
  const double samples = 3.0 * static_cast<double>(count);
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
  return check;
}

}  // namespace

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

IdentificationSamples identification_samples(const CsvTable& table, const LogReadOptions& options) {
  require_plausible(table);
  if (table.rows() < 2) {
    throw InputError(table.source + ": " + std::to_string(table.rows()) +
                     " data row(s): expected at least " + std::to_string(options.minimum_samples));
  }
  require_increasing(table, "t");

  bool logged = !options.estimate_derivatives;
  for (const std::string& name : kDerivatives) logged = logged && table.has(name);

  IdentificationSamples samples;
  samples.source = table.source;
  const std::vector<double>& t = table.column("t");
  std::optional<Columns3> desired;
  if (table.has("theta1_d") && table.has("theta2_d") && table.has("theta3_d")) desired.emplace(table, "theta", "_d");
  samples.sample_period_s = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  if (logged) {
    samples.derivatives = DerivativeSource::logged;
    samples.differentiator = options.differentiator;
    samples.logged_check = check_logged_derivatives(table, options);
    if (options.strict && !samples.logged_check.agree()) {
      throw InputError(table.source + ": " + derivative_disagreement(samples.logged_check) +
                       " (--strict); use --estimate-derivatives to fit from theta alone");
    }
    const Columns3 theta(table, "theta"), dtheta(table, "dtheta"), ddtheta(table, "ddtheta"), tau(table, "tau");
    for (std::size_t row = 0; row < table.rows(); ++row) {
      if (!in_window(t[row], options)) continue;
      samples.push_back(t[row], theta[row], dtheta[row], ddtheta[row], tau[row], table.lines[row]);
      if (desired) samples.tracking_error.push_back((theta[row] - (*desired)[row]).norm());
    }
  } else {
    samples.derivatives = DerivativeSource::estimated;
    samples.differentiator = options.differentiator;
    const SavitzkyGolay filter(options.differentiator);
    const double dt = check_uniform_spacing(table);
    samples.cutoff_hz = filter.cutoff_hz(dt);
    const long m = filter.half_width();
    const long n = static_cast<long>(table.rows());
    if (n < 2 * m + 1 + options.minimum_samples) {
      throw InputError(table.source + ": " + std::to_string(n) + " data rows: the differentiator (" +
                       std::to_string(2 * m + 1) + "-sample window) needs at least " +
                       std::to_string(2 * m + 1 + options.minimum_samples));
    }
    // Torque at the sample instants: the mean of the values held on either side of t_k.
    std::vector<double> tau_at_samples(3 * static_cast<std::size_t>(n));
    const Columns3 logged_tau(table, "tau");
    for (long k = 0; k < n; ++k) {
      const auto row = static_cast<std::size_t>(k);
      const Eigen::Vector3d tau = logged_tau[row];
      const Eigen::Vector3d before = k > 0 ? logged_tau[row - 1] : tau;
      for (int j = 0; j < 3; ++j) tau_at_samples[3 * row + j] = 0.5 * (before[j] + tau[j]);
    }
    std::vector<const double*> theta_columns = {table.column("theta1").data(),
                                                table.column("theta2").data(),
                                                table.column("theta3").data()};
    samples.reserve(static_cast<std::size_t>(n - 2 * m));
    for (long k = m; k < n - m; ++k) {
      const auto row = static_cast<std::size_t>(k);
      if (!in_window(t[row], options)) continue;
      Eigen::Vector3d theta, dtheta, ddtheta, tau;
      for (int j = 0; j < 3; ++j) {
        theta[j] = filter.apply(theta_columns[j], k, 0, dt);
        dtheta[j] = filter.apply(theta_columns[j], k, 1, dt);
        ddtheta[j] = filter.apply(theta_columns[j], k, 2, dt);
        tau[j] = filter.apply(tau_at_samples.data() + j, k, 0, dt, 3);
      }
      samples.push_back(t[row], theta, dtheta, ddtheta, tau, table.lines[row]);
      if (desired) {
        const Eigen::Vector3d logged(theta_columns[0][row], theta_columns[1][row], theta_columns[2][row]);
        samples.tracking_error.push_back((logged - (*desired)[row]).norm());
      }
    }
  }

  if (static_cast<long>(samples.size()) < options.minimum_samples) {
    std::string window;
    if (options.from_s || options.to_s) {
      window = " in the window [" + (options.from_s ? format_number(*options.from_s) : "start") + ", " +
               (options.to_s ? format_number(*options.to_s) : "end") + "] s";
    }
    throw InputError(table.source + ": " + std::to_string(samples.size()) + " usable sample(s)" +
                     window + ": expected at least " + std::to_string(options.minimum_samples));
  }
  return samples;
}

}  // namespace delta
