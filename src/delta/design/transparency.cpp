#include "delta/design/transparency.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "delta/errors.hpp"
#include "delta/io/csv.hpp"
#include "delta/io/interrupt.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/io/output_files.hpp"
#include "delta/io/threads.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/model/kinematics.hpp"

namespace delta {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// A number a measurement could not give (no contact, a zero response).
constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

// What a measurement reads of each tick: the true handle (not the sensors': an encoder's counts
// are the controller's problem, not the measurement's) and the hand's force on it.
struct Sample {
  double t = 0;
  Eigen::Vector3d position, hand_force;
};

class SampleSink final : public LogSink {
 public:
  void write(const LogRow& row) override { rows.push_back({row.t, row.contact.true_position, row.contact.hand_force}); }
  std::vector<Sample> rows;
};

enum class ProbeKind { slow, fast, sine };

// One run: a steady sine of the hand's reference along a direction.
struct Probe {
  int axis = 0;
  bool compensated = true;
  ProbeKind kind = ProbeKind::sine;
  double frequency_hz = 1;
  double amplitude_m = 0.001;
  int point = 0;  // the stepped sine's index (kind sine)
};

// A probe's timing: the reference's amplitude ramps up, the response settles, then whole
// periods are measured (at least two, and at least a second).
struct Timing {
  double ramp_s, settle_s, measure_s;
  int periods;
};

Timing probe_timing(double frequency_hz) {
  Timing timing;
  const double period = 1.0 / frequency_hz;
  timing.ramp_s = std::max(1.0, 2 * period);
  timing.settle_s = std::max(2.0, period);
  timing.periods = std::max(2, static_cast<int>(std::ceil(frequency_hz)));
  timing.measure_s = timing.periods * period;
  return timing;
}

struct ProbeResult {
  bool ok = false;
  std::string error;
  bool saturated = false;
  std::vector<Sample> window;  // the measured periods, with one tick more at each end
};

// The samples with t in [start, start + length), one more on each side for central differences.
std::vector<Sample> window_of(const std::vector<Sample>& rows, double start_s, double length_s, double tick_s) {
  const auto first = static_cast<std::size_t>(std::llround(start_s / tick_s));
  const auto count = static_cast<std::size_t>(std::llround(length_s / tick_s));
  if (first == 0 || first + count + 1 > rows.size()) return {};
  return {rows.begin() + static_cast<std::ptrdiff_t>(first - 1), rows.begin() + static_cast<std::ptrdiff_t>(first + count + 1)};
}

ProbeResult run_probe(const LoadedConfig& config, const Eigen::Vector3d& pose, const Eigen::Vector3d& direction,
                      const Probe& probe) {
  Scenario scenario = config.scenario;
  const Timing timing = probe_timing(probe.frequency_hz);
  const auto trajectory = std::make_shared<ChirpTrajectory>(pose, probe.amplitude_m * direction, probe.frequency_hz,
                                                            probe.frequency_hz, 0.0, timing.ramp_s, false);
  scenario.trajectory = trajectory;
  scenario.plant.hand->reference = trajectory;
  const double tick = scenario.controller.period_s;
  const double needed = timing.ramp_s + timing.settle_s + timing.measure_s + 2 * tick;
  scenario.duration_s = std::ceil(needed / tick - 1e-9) * tick;
  scenario.settle_time_s = timing.ramp_s;
  scenario.decimation = 1;
  Environment& environment = scenario.controller.environment;
  environment.walls.clear();  // not linear: the frequency test measures the spring
  if (probe.kind != ProbeKind::sine) environment = Environment{};
  if (!probe.compensated) {
    scenario.controller.compensation.friction = false;
    scenario.controller.compensation.inertia = false;
    scenario.controller.compensation.force_feedback = 0;
  }
  SampleSink sink;
  ProbeResult result;
  const RunOutcome outcome = simulate(scenario, &sink, {}, &interrupt_flag());
  result.ok = outcome.ok;
  result.error = outcome.error;
  const Eigen::Vector3d& limit = scenario.plant.actuator.torque_limit;
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(limit[i]) && outcome.metrics.max_abs_torque[i] >= limit[i] * (1 - 1e-12)) result.saturated = true;
  }
  if (outcome.ok) {
    result.window = window_of(sink.rows, timing.ramp_s + timing.settle_s, timing.measure_s, tick);
    if (result.window.empty()) {
      result.ok = false;
      result.error = "the run's log is shorter than its measurement";
    }
  }
  return result;
}

// The fundamental's Fourier coefficient of values[k] at ω over the window (its inner samples).
std::complex<double> fundamental(const std::vector<Sample>& window, double omega,
                                 const std::function<double(const Sample&)>& value) {
  std::complex<double> sum = 0;
  const std::size_t n = window.size() - 2;
  for (std::size_t k = 1; k + 1 < window.size(); ++k) sum += value(window[k]) * std::polar(1.0, -omega * window[k].t);
  return sum * (2.0 / static_cast<double>(n));
}

ImpedancePoint impedance_point(const ProbeResult& result, const Probe& probe, const Eigen::Vector3d& pose,
                               const Eigen::Vector3d& direction, double hand_mass, const Environment& environment) {
  ImpedancePoint point;
  point.frequency_hz = probe.frequency_hz;
  point.rendered = rendered_impedance(environment, direction, probe.frequency_hz);
  if (!result.ok) {
    point.felt = {kNotMeasured, kNotMeasured};
    point.handle_amplitude_m = point.force_amplitude_N = kNotMeasured;
    return point;
  }
  const double omega = kTwoPi * probe.frequency_hz;
  const std::complex<double> x =
      fundamental(result.window, omega, [&](const Sample& s) { return direction.dot(s.position - pose); });
  const std::complex<double> hand =
      fundamental(result.window, omega, [&](const Sample& s) { return direction.dot(s.hand_force); });
  // What the handle gets from the hand: F_h − m_h P̈, and P̈'s fundamental is −ω² X̂.
  const std::complex<double> felt = hand + hand_mass * omega * omega * x;
  point.felt = felt / (std::complex<double>(0, omega) * x);
  point.handle_amplitude_m = std::abs(x);
  point.force_amplitude_N = std::abs(felt);
  return point;
}

// Least squares of F = m a + b v + f sign(v) + k x + c over the free-space runs' windows, on the
// samples where the handle slides. Every column and F first go through the same centred moving
// average of kSmoothing_s: the model is linear in its parameters, so the filtered columns obey it
// too, while what the hand cannot feel (a compensation's sensor noise shaking the handle at
// hundreds of hertz, which F_h − m_h a shows as the hand's own mass) is averaged out.
constexpr double kSmoothing_s = 0.01;

// A sample slides when every joint that moves along the direction turns faster than this many
// times the Coulomb law's smoothing velocity ω_s (f_c tanh(θ̇/ω_s) is then f_c within 1e-4): a
// soft grip holds the handle still near each reversal (17–20 % of the time with 200 N/m), where
// the friction is static and below f_c, and a fit over those samples reads f low and b high.
constexpr double kSlidingFactor = 5;

FeltDynamics fit_free_space(const std::vector<const ProbeResult*>& runs, const Eigen::Vector3d& pose,
                            const Eigen::Vector3d& direction, double hand_mass, double tick, const Geometry& geometry,
                            const Eigen::Vector3d& coulomb_friction, double coulomb_velocity) {
  FeltDynamics felt;
  using Row = Eigen::Matrix<double, 6, 1>;  // a, v, sign v, x, 1, F
  for (const ProbeResult* run : runs) {
    if (!run->ok) {
      felt.mass_kg = felt.friction_N = felt.damping_Ns_per_m = felt.stiffness_N_per_m = felt.offset_N = felt.residual_rms_N = kNotMeasured;
      felt.friction_from_energy_N = kNotMeasured;
      return felt;
    }
  }
  // The joints whose friction can stick: those with Coulomb friction that move along the
  // direction (J⁻¹ n at the pose above 1e-3 of its largest). Without any, every sample slides.
  const Eigen::Vector3d lever = jacobian(geometry, inverse_kinematics(geometry, pose)).inverse() * direction;
  const double largest = lever.cwiseAbs().maxCoeff();
  // Sample k slides from the joint angles of its neighbours (nullopt: out of reach, not sliding).
  const auto sliding = [&](const std::optional<Eigen::Vector3d>& before, const std::optional<Eigen::Vector3d>& after) {
    if (!before || !after) return false;
    const Eigen::Vector3d rate = (*after - *before) / (2 * tick);
    for (int j = 0; j < 3; ++j) {
      const bool sticks = coulomb_friction[j] > 0 && std::abs(lever[j]) > 1e-3 * largest;
      if (sticks && !(std::abs(rate[j]) > kSlidingFactor * coulomb_velocity)) return false;
    }
    return true;
  };
  std::vector<Row> rows;
  double work = 0, path = 0, speed_squares = 0;  // over whole periods: ∮ F dx, ∮ |dx|, ∮ v² dt
  const auto half = static_cast<std::size_t>(std::lround(0.5 * kSmoothing_s / tick));
  for (const ProbeResult* run : runs) {
    const std::vector<Sample>& w = run->window;
    std::vector<std::optional<Eigen::Vector3d>> angles(w.size());  // each sample's joint angles, once
    for (std::size_t k = 0; k < w.size(); ++k) {
      Eigen::Vector3d theta;
      if (solve_inverse_kinematics(geometry, w[k].position, theta) < 0) angles[k] = theta;
    }
    std::vector<Row> raw;
    std::vector<char> slides;
    for (std::size_t k = 1; k + 1 < w.size(); ++k) {
      const double before = direction.dot(w[k - 1].position - pose), here = direction.dot(w[k].position - pose),
                   after = direction.dot(w[k + 1].position - pose);
      const double v = (after - before) / (2 * tick), a = (after - 2 * here + before) / (tick * tick);
      Row row;
      row << a, v, (v > 0) - (v < 0), here, 1.0, direction.dot(w[k].hand_force) - hand_mass * a;
      raw.push_back(row);
      slides.push_back(sliding(angles[k - 1], angles[k + 1]) ? 1 : 0);
      work += row[5] * v * tick;
      path += std::abs(v) * tick;
      speed_squares += v * v * tick;
    }
    if (raw.size() <= 2 * half) continue;
    Row sum = Row::Zero();
    long sliding_in_window = 0;
    for (std::size_t k = 0; k < 2 * half + 1; ++k) sum += raw[k], sliding_in_window += slides[k];
    for (std::size_t k = half;; ++k) {
      // Kept only where the whole averaging window slides.
      if (sliding_in_window == static_cast<long>(2 * half + 1)) rows.push_back(sum / static_cast<double>(2 * half + 1));
      if (k + half + 1 >= raw.size()) break;
      sum += raw[k + half + 1] - raw[k - half];
      sliding_in_window += slides[k + half + 1] - slides[k - half];
    }
  }
  Eigen::Matrix<double, 5, 5> normal = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 1> right = Eigen::Matrix<double, 5, 1>::Zero();
  for (const Row& row : rows) {
    normal += row.head<5>() * row.head<5>().transpose();
    right += row.head<5>() * row[5];
  }
  felt.samples = static_cast<long>(rows.size());
  if (felt.samples < 10) {  // the handle never slid: no friction to say
    felt.mass_kg = felt.friction_N = felt.damping_Ns_per_m = felt.stiffness_N_per_m = felt.offset_N = felt.residual_rms_N = kNotMeasured;
    felt.friction_from_energy_N = kNotMeasured;
    return felt;
  }
  const Eigen::Matrix<double, 5, 1> solution = normal.ldlt().solve(right);
  double squares = 0;
  for (const Row& row : rows) squares += std::pow(row[5] - row.head<5>().dot(solution), 2);
  felt.mass_kg = solution[0];
  felt.damping_Ns_per_m = solution[1];
  felt.friction_N = solution[2];
  felt.stiffness_N_per_m = solution[3];
  felt.offset_N = solution[4];
  felt.residual_rms_N = std::sqrt(squares / static_cast<double>(std::max<long>(felt.samples, 1)));
  // The check: the energy the hand puts in over whole periods, per metre of path, less the fitted
  // viscous share b ∮v² dt / ∮|v| dt: the Coulomb friction by energy, which sticking cannot bias.
  felt.friction_from_energy_N = path > 0 ? (work - felt.damping_Ns_per_m * speed_squares) / path : kNotMeasured;
  return felt;
}

std::string axis_name(const Eigen::Vector3d& direction) {
  if (direction == Eigen::Vector3d::UnitX()) return "x";
  if (direction == Eigen::Vector3d::UnitY()) return "y";
  if (direction == Eigen::Vector3d::UnitZ()) return "z";
  return "[" + format_number(direction[0], 6) + ", " + format_number(direction[1], 6) + ", " + format_number(direction[2], 6) + "]";
}

double apparent_mass(const Plant& plant, const Eigen::Vector3d& theta, const Eigen::Vector3d& direction) {
  const ChainState chain = evaluate_chain(plant.model.geometry, theta);
  const Eigen::Matrix3d m = mass_matrix(plant.model, chain) + plant.actuator.rotor_inertia.asDiagonal().toDenseMatrix();
  const Eigen::Vector3d lever = chain.jacobian.transpose() * direction;
  return 1.0 / lever.dot(m.ldlt().solve(lever));
}

// The apparent mass along the free-space motions' stroke, pose ± amplitude·n: its least, largest
// and mean over a sine's positions (equal steps of phase), from 65 poses.
StrokeMass stroke_apparent_mass(const Plant& plant, const Eigen::Vector3d& pose, const Eigen::Vector3d& direction, double amplitude_m) {
  StrokeMass stroke;
  stroke.least_kg = std::numeric_limits<double>::infinity();
  stroke.largest_kg = -stroke.least_kg;
  constexpr int kPoses = 64;
  double sum = 0;
  int counted = 0;
  for (int k = 0; k < kPoses; ++k) {
    const Eigen::Vector3d p = pose + amplitude_m * std::sin(kTwoPi * k / kPoses) * direction;
    Eigen::Vector3d theta;
    if (solve_inverse_kinematics(plant.model.geometry, p, theta) >= 0) continue;
    double m = kNotMeasured;
    try {
      m = apparent_mass(plant, theta, direction);
    } catch (const KinematicError&) {
      continue;
    }
    stroke.least_kg = std::min(stroke.least_kg, m);
    stroke.largest_kg = std::max(stroke.largest_kg, m);
    sum += m;
    ++counted;
  }
  stroke.mean_kg = counted > 0 ? sum / counted : kNotMeasured;
  return stroke;
}

void check_request(const TransparencyRequest& request) {
  auto positive = [](double value, const char* what) {
    if (!(value > 0) || !std::isfinite(value)) throw InputError(std::string("transparency: ") + what + " = " + format_number(value) + ": expected a positive number");
  };
  positive(request.amplitude_m, "--amplitude");
  positive(request.free_space_amplitude_m, "--free-amplitude");
  positive(request.low_hz, "the band's low end");
  positive(request.high_hz, "the band's high end");
  positive(request.slow_hz, "the slow motion's frequency");
  positive(request.fast_hz, "the fast motion's frequency");
  if (request.high_hz < request.low_hz) {
    throw InputError("transparency: --band " + format_number(request.low_hz) + "," + format_number(request.high_hz) +
                     ": expected LOW,HIGH with LOW <= HIGH [Hz]");
  }
  if (request.frequencies < 1 || request.frequencies > 1000) {
    throw InputError("transparency: --frequencies " + std::to_string(request.frequencies) + ": expected 1 to 1000 stepped sines");
  }
  if (request.slow_hz == request.fast_hz) {
    throw InputError("transparency: the slow and fast motions are both at " + format_number(request.slow_hz) +
                     " Hz: the fit needs two frequencies to tell mass from stiffness");
  }
  for (const Eigen::Vector3d& d : request.directions) {
    if (!(std::abs(d.norm() - 1) < 1e-9)) throw InputError("transparency: a direction is not a unit vector (norm " + format_number(d.norm()) + ")");
  }
}

}  // namespace

double ImpedancePoint::error_db() const {
  if (rendered == 0.0) return kNotMeasured;
  return 20 * std::log10(std::abs(felt / rendered));
}

double ImpedancePoint::error_deg() const {
  if (rendered == 0.0) return kNotMeasured;
  return std::arg(felt / rendered) * 180 / std::numbers::pi;
}

std::complex<double> rendered_impedance(const Environment& environment, const Eigen::Vector3d& direction, double frequency_hz) {
  if (!environment.has_spring) return 0.0;
  const VirtualSpring& s = environment.spring;
  const Eigen::Vector3d squared = direction.cwiseProduct(direction);
  const double stiffness = squared.dot(s.stiffness), damping = squared.dot(s.damping);
  return {damping, -stiffness / (kTwoPi * frequency_hz)};
}

std::vector<double> transparency_frequencies(const TransparencyRequest& request) {
  std::vector<double> frequencies;
  const int n = request.frequencies;
  for (int i = 0; i < n; ++i) {
    const double s = n == 1 ? 0.0 : static_cast<double>(i) / (n - 1);
    frequencies.push_back(request.low_hz * std::pow(request.high_hz / request.low_hz, s));
  }
  return frequencies;
}

namespace {

void require_measurable(const LoadedConfig& config) {
  const Scenario& base = config.scenario;
  if (base.controller.type != ControllerType::impedance) {
    throw InputError(config.source + ": controller.type = \"" + controller_type_name(base.controller.type) +
                     "\": transparency measures the impedance controller (controller.type \"impedance\")");
  }
  if (!base.plant.hand) {
    throw InputError(config.source + ": plant.hand: missing; transparency moves the handle by a hand (plant.hand {mass, stiffness, damping})");
  }
}

// Every run the request asks for: per compensation (as configured, then without) and direction,
// the two free-space motions and the stepped sines.
std::vector<Probe> transparency_probes(const TransparencyRequest& request, std::size_t directions) {
  const std::vector<double> frequencies = transparency_frequencies(request);
  std::vector<Probe> probes;
  for (int compensated = 1; compensated >= (request.compare ? 0 : 1); --compensated) {
    for (std::size_t a = 0; a < directions; ++a) {
      const int axis = static_cast<int>(a);
      probes.push_back({axis, compensated == 1, ProbeKind::slow, request.slow_hz, request.free_space_amplitude_m, 0});
      probes.push_back({axis, compensated == 1, ProbeKind::fast, request.fast_hz, request.free_space_amplitude_m, 0});
      for (std::size_t f = 0; f < frequencies.size(); ++f) {
        probes.push_back({axis, compensated == 1, ProbeKind::sine, frequencies[f], request.amplitude_m, static_cast<int>(f)});
      }
    }
  }
  return probes;
}

double simulated_s(const Probe& probe) {
  const Timing t = probe_timing(probe.frequency_hz);
  return t.ramp_s + t.settle_s + t.measure_s;
}

// The probes' runs on `jobs` threads, longest first so that the threads finish together;
// `progress` gets the fraction of the simulated time done.
std::vector<ProbeResult> run_probes(const LoadedConfig& config, const Eigen::Vector3d& pose,
                                    const std::vector<Eigen::Vector3d>& directions, const std::vector<Probe>& probes, int jobs,
                                    const std::function<void(double)>& progress) {
  std::vector<std::size_t> order(probes.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return probes[a].frequency_hz < probes[b].frequency_hz; });
  double total_s = 0, done_s = 0;
  for (const Probe& p : probes) total_s += simulated_s(p);
  std::vector<ProbeResult> results(probes.size());
  std::mutex progress_mutex;
  parallel_for(order.size(), jobs, [&](std::size_t i) {
    const Probe& probe = probes[order[i]];
    results[order[i]] = run_probe(config, pose, directions[static_cast<std::size_t>(probe.axis)], probe);
    if (progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      done_s += simulated_s(probe);
      progress(done_s / total_s);
    }
  });
  throw_if_interrupted("transparency");
  return results;
}

// One direction's numbers, as configured or without compensation, from its probes' results.
AxisTransparency axis_transparency(const LoadedConfig& config, const Eigen::Vector3d& pose, const Eigen::Vector3d& direction,
                                   int axis_index, bool compensated, const std::vector<Probe>& probes,
                                   const std::vector<ProbeResult>& results, long& runs, long& failed) {
  const Scenario& base = config.scenario;
  AxisTransparency axis;
  axis.direction = direction;
  axis.max_error_db_to_10hz = axis.max_error_deg_to_10hz = kNotMeasured;
  std::vector<const ProbeResult*> free_runs;
  bool free_saturated = false;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const Probe& p = probes[i];
    if (p.axis != axis_index || p.compensated != compensated) continue;
    const ProbeResult& r = results[i];
    ++runs;
    axis.saturated = axis.saturated || r.saturated;
    if (!r.ok) {
      ++failed;
      axis.failures.push_back(std::string(p.kind == ProbeKind::sine ? "the sine at " : "the free-space motion at ") +
                              format_number(p.frequency_hz, 4) + " Hz: " + r.error);
    }
    if (p.kind != ProbeKind::sine) {
      free_runs.push_back(&r);
      free_saturated = free_saturated || r.saturated;
      continue;
    }
    axis.points.push_back(impedance_point(r, p, pose, direction, base.plant.hand->mass_kg, base.controller.environment));
    const ImpedancePoint& point = axis.points.back();
    if (point.frequency_hz <= 10 * (1 + 1e-12) && std::isfinite(point.error_db())) {
      axis.max_error_db_to_10hz = std::isnan(axis.max_error_db_to_10hz) ? std::abs(point.error_db())
                                                                        : std::max(axis.max_error_db_to_10hz, std::abs(point.error_db()));
      axis.max_error_deg_to_10hz = std::isnan(axis.max_error_deg_to_10hz) ? std::abs(point.error_deg())
                                                                          : std::max(axis.max_error_deg_to_10hz, std::abs(point.error_deg()));
    }
  }
  axis.free_space = fit_free_space(free_runs, pose, direction, base.plant.hand->mass_kg, base.controller.period_s,
                                   base.plant.model.geometry, base.plant.actuator.coulomb_friction, base.plant.actuator.coulomb_velocity);
  if (free_saturated) {
    // A motor at its limit: the loop did not stay linear (an unstable compensation's growing
    // oscillation, or a motion too strong), and a fit of it is no felt mass: none is reported.
    FeltDynamics& f = axis.free_space;
    f.mass_kg = f.friction_N = f.friction_from_energy_N = f.damping_Ns_per_m = f.stiffness_N_per_m = f.offset_N = kNotMeasured;
    axis.free_space_note = "a motor reached its torque limit in the free-space motions: the loop was not linear (unstable, or "
                           "driven too hard), so no felt mass or friction is reported";
  } else if (std::isnan(axis.free_space.friction_N) && axis.free_space.samples < 10 && axis.failures.empty()) {
    axis.free_space_note = "the handle never slid in the free-space motions: no felt mass or friction";
  }
  return axis;
}

// transparency-summary.json (docs/formats.md), but for threads and wall time.
nlohmann::json transparency_summary(const LoadedConfig& config, const TransparencyRequest& request, const TransparencyOutcome& outcome,
                                    const std::vector<Eigen::Vector3d>& directions) {
  const Scenario& base = config.scenario;
  nlohmann::json s;
  auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  auto per_axis = [&](const std::vector<AxisTransparency>& axes) {
    nlohmann::json j;
    for (const char* key : {"felt_mass_kg", "felt_friction_N", "felt_friction_from_energy_N", "felt_damping_Ns_per_m", "felt_stiffness_N_per_m",
                            "max_error_db_to_10hz", "max_error_deg_to_10hz"}) {
      j[key] = nlohmann::json::array();
    }
    j["saturated"] = false;
    j["free_space_note"] = nlohmann::json::array();
    for (const AxisTransparency& axis : axes) {
      j["felt_mass_kg"].push_back(number(axis.free_space.mass_kg));
      j["felt_friction_N"].push_back(number(axis.free_space.friction_N));
      j["felt_friction_from_energy_N"].push_back(number(axis.free_space.friction_from_energy_N));
      j["felt_damping_Ns_per_m"].push_back(number(axis.free_space.damping_Ns_per_m));
      j["felt_stiffness_N_per_m"].push_back(number(axis.free_space.stiffness_N_per_m));
      j["max_error_db_to_10hz"].push_back(number(axis.max_error_db_to_10hz));
      j["max_error_deg_to_10hz"].push_back(number(axis.max_error_deg_to_10hz));
      j["saturated"] = j["saturated"].get<bool>() || axis.saturated;
      j["free_space_note"].push_back(axis.free_space_note.empty() ? nlohmann::json(nullptr) : nlohmann::json(axis.free_space_note));
    }
    return j;
  };
  s["config_file"] = config.source;
  s["status"] = outcome.ok() ? "ok" : "failed";
  s["pose_m"] = vector_json(outcome.pose);
  s["axes"] = nlohmann::json::array();
  s["directions"] = nlohmann::json::array();
  for (const Eigen::Vector3d& d : directions) {
    s["axes"].push_back(axis_name(d));
    s["directions"].push_back(vector_json(d));
  }
  const nlohmann::json& controller = config.resolved.contains("controller") ? config.resolved["controller"] : nlohmann::json::object();
  s["compensation"] = controller.contains("compensation") ? controller["compensation"] : nlohmann::json::object();
  s["environment"] = controller.contains("environment") ? controller["environment"] : nlohmann::json::object();
  s["hand"] = {{"mass_kg", base.plant.hand->mass_kg},
               {"stiffness_N_per_m", base.plant.hand->stiffness_N_per_m},
               {"damping_Ns_per_m", base.plant.hand->damping_Ns_per_m}};
  s["request"] = {{"amplitude_m", request.amplitude_m},
                  {"band_hz", {request.low_hz, request.high_hz}},
                  {"frequencies", request.frequencies},
                  {"free_space_amplitude_m", request.free_space_amplitude_m},
                  {"free_space_hz", {request.slow_hz, request.fast_hz}}};
  s["apparent_mass_kg"] = nlohmann::json::array();
  for (double m : outcome.apparent_mass_kg) s["apparent_mass_kg"].push_back(number(m));
  // How much the apparent mass changes over the free-space stroke: a felt mass is one number only
  // where it does not (docs/haptics.md).
  s["apparent_mass_stroke_kg"] = nlohmann::json::array();
  for (const StrokeMass& m : outcome.apparent_mass_stroke) {
    s["apparent_mass_stroke_kg"].push_back({{"least", number(m.least_kg)}, {"largest", number(m.largest_kg)}, {"mean", number(m.mean_kg)},
                                            {"variation", number(m.variation())}});
  }
  s.update(per_axis(outcome.compensated));
  if (request.compare) s["uncompensated"] = per_axis(outcome.uncompensated);
  s["runs"] = outcome.runs;
  s["failed_runs"] = outcome.failed_runs;
  s["failures"] = nlohmann::json::array();
  for (const auto* axes : {&outcome.compensated, &outcome.uncompensated}) {
    for (const AxisTransparency& axis : *axes) {
      for (const std::string& failure : axis.failures) {
        s["failures"].push_back((axes == &outcome.compensated ? "" : "without compensation, ") + axis_name(axis.direction) + ", " + failure);
      }
    }
  }
  return s;
}

// True when a desired motion can pass through P: inverse kinematics has an answer and the pose
// is regular (what a Cartesian trajectory asks of every tick it reaches).
bool usable_target(const Geometry& geometry, const Eigen::Vector3d& position) {
  Eigen::Vector3d theta, cos_theta, sin_theta, dtheta, ddtheta;
  if (solve_inverse_kinematics(geometry, position, theta, &cos_theta, &sin_theta) >= 0) return false;
  try {
    joint_rates(geometry, theta, cos_theta, sin_theta, position, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), dtheta, ddtheta);
  } catch (const KinematicError&) {
    return false;
  }
  return true;
}

// How far [m] a target can go from `pose` along `direction` before it leaves the usable
// workspace, looked for up to `limit`: steps of limit/512, then bisection to 1e-7 of the limit.
double reach_along(const Geometry& geometry, const Eigen::Vector3d& pose, const Eigen::Vector3d& direction, double limit) {
  const int steps = 512;
  double inside = 0;
  for (int k = 1; k <= steps; ++k) {
    const double s = limit * k / steps;
    if (!usable_target(geometry, pose + s * direction)) {
      double outside = s;
      while (outside - inside > 1e-7 * limit) {
        const double middle = 0.5 * (inside + outside);
        (usable_target(geometry, pose + middle * direction) ? inside : outside) = middle;
      }
      return inside;
    }
    inside = s;
  }
  return limit;
}

// "(0.2, 0, 0) m": four digits, round-off below a nanometre shown as 0.
std::string position_text(const Eigen::Vector3d& p) {
  auto coordinate = [](double x) { return format_measurement(std::abs(x) < 1e-9 ? 0.0 : x); };
  return "(" + coordinate(p[0]) + ", " + coordinate(p[1]) + ", " + coordinate(p[2]) + ") m";
}

std::vector<Eigen::Vector3d> request_directions(const TransparencyRequest& request) {
  if (!request.directions.empty()) return request.directions;
  return {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
}

}  // namespace

std::vector<std::string> transparency_problems(const LoadedConfig& config, const TransparencyRequest& request,
                                               const RequestNames& names) {
  std::vector<std::string> problems;
  try {
    require_measurable(config);
  } catch (const InputError& error) {
    return {error.what()};
  }
  const Scenario& base = config.scenario;
  const double nyquist_hz = 0.5 / base.controller.period_s;
  if (request.high_hz >= nyquist_hz) {
    problems.push_back("transparency: " + names.band + " " + format_number(request.low_hz, 4) + "," + format_number(request.high_hz, 4) +
                       " Hz: the stepped sines must stay below the control loop's Nyquist frequency, " + format_number(nyquist_hz, 4) +
                       " Hz (controller.period " + format_number(base.controller.period_s, 4) + " s); expected HIGH < " +
                       format_number(nyquist_hz, 4) + " Hz");
  }
  const Geometry& geometry = base.plant.model.geometry;
  Eigen::Vector3d pose;
  try {
    pose = forward_kinematics(geometry, base.initial.theta);
  } catch (const KinematicError& error) {
    return {config.source + ": initial pose is not usable: " + error.what()};
  }
  for (const Eigen::Vector3d& direction : request_directions(request)) {
    for (const auto& [amplitude, name] : {std::pair{request.amplitude_m, &names.amplitude}, std::pair{request.free_space_amplitude_m, &names.free_amplitude}}) {
      const double forward = reach_along(geometry, pose, direction, amplitude);
      const double backward = reach_along(geometry, pose, -direction, amplitude);
      if (forward >= amplitude && backward >= amplitude) continue;
      const double low = reach_along(geometry, pose, -direction, 1.0), high = reach_along(geometry, pose, direction, 1.0);
      problems.push_back("transparency: " + *name + " " + format_number(amplitude, 4) + " m along " + axis_name(direction) +
                         " leaves the reachable workspace: from the handle's rest pose " + position_text(pose) + " it reaches " + format_number(-low, 3) +
                         " m to +" + format_number(high, 3) + " m along " + axis_name(direction) + "; expected " + *name + " < " +
                         format_number(std::min(low, high), 3) + " m");
    }
  }
  return problems;
}

void check_transparency(const LoadedConfig& config, const TransparencyRequest& request) {
  check_request(request);
  const std::vector<std::string> problems = transparency_problems(config, request);
  if (problems.size() == 1) throw InputError(problems.front());
  if (!problems.empty()) throw InputProblems(problems);
}

namespace {

// measure_transparency for a request already checked (check_transparency).
TransparencyOutcome measure_checked(const LoadedConfig& config, const TransparencyRequest& request,
                                    const std::function<void(double)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  const Scenario& base = config.scenario;
  TransparencyOutcome outcome;
  outcome.pose = forward_kinematics(base.plant.model.geometry, base.initial.theta);
  const std::vector<Eigen::Vector3d> directions = request_directions(request);
  const std::vector<Probe> probes = transparency_probes(request, directions.size());
  const int jobs = worker_count(request.jobs, probes.size());
  const std::vector<ProbeResult> results = run_probes(config, outcome.pose, directions, probes, jobs, progress);
  for (int compensated = 1; compensated >= (request.compare ? 0 : 1); --compensated) {
    std::vector<AxisTransparency>& axes = compensated ? outcome.compensated : outcome.uncompensated;
    for (std::size_t a = 0; a < directions.size(); ++a) {
      axes.push_back(axis_transparency(config, outcome.pose, directions[a], static_cast<int>(a), compensated == 1, probes, results,
                                       outcome.runs, outcome.failed_runs));
    }
  }
  for (const Eigen::Vector3d& d : directions) {
    outcome.apparent_mass_kg.push_back(apparent_mass(base.plant, base.initial.theta, d));
    outcome.apparent_mass_stroke.push_back(stroke_apparent_mass(base.plant, outcome.pose, d, request.free_space_amplitude_m));
  }
  outcome.summary = transparency_summary(config, request, outcome, directions);
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.summary["threads"] = jobs;
  outcome.summary["wall_time_s"] = outcome.wall_time_s;
  return outcome;
}

}  // namespace

TransparencyOutcome measure_transparency(const LoadedConfig& config, const TransparencyRequest& request,
                                         const std::function<void(double)>& progress) {
  check_transparency(config, request);
  return measure_checked(config, request, progress);
}

const std::vector<std::string>& transparency_columns() {
  static const std::vector<std::string> columns{
      "direction_x", "direction_y",  "direction_z",      "compensated",       "frequency_hz",
      "felt_db",     "felt_deg",     "rendered_db",      "rendered_deg",      "error_db",
      "error_deg",   "handle_amplitude_m", "force_amplitude_N"};
  return columns;
}

TransparencyRequest transparency_request(const nlohmann::json& request) {
  TransparencyRequest r;
  for (const nlohmann::json& axis : request["axes"]) {
    const std::string name = axis.get<std::string>();
    r.directions.push_back(name == "x" ? Eigen::Vector3d::UnitX() : name == "y" ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ());
  }
  r.amplitude_m = request["amplitude"].get<double>();
  r.low_hz = request["band"][0].get<double>();
  r.high_hz = request["band"][1].get<double>();
  r.frequencies = request["frequencies"].get<int>();
  r.free_space_amplitude_m = request["free_amplitude"].get<double>();
  r.compare = request["compare"].get<bool>();
  r.jobs = 1;  // a sweep runs its points in parallel
  return r;
}

TransparencyOutcome write_transparency(const LoadedConfig& config, const TransparencyRequest& request,
                                       const std::filesystem::path& out, const std::function<void(double)>& progress,
                                       const nlohmann::json& extra) {
  check_transparency(config, request);  // bad input writes nothing
  // The folder before the work: one that cannot be written fails now, not after the runs.
  StagedFolder folder(out, LockWait::fail, {"transparency.csv", "transparency-summary.json"});
  TransparencyOutcome outcome = measure_checked(config, request, progress);
  outcome.summary.update(extra);
  outcome.csv_file = out / "transparency.csv";  // as the user named the folder
  outcome.summary_file = out / "transparency-summary.json";
  CsvWriter writer(folder.staging() / "transparency.csv", transparency_columns(), outcome.csv_file.string(), CsvFormat{8, false});
  auto db = [](std::complex<double> z) { return z == 0.0 ? kNotMeasured : 20 * std::log10(std::abs(z)); };
  auto deg = [](std::complex<double> z) { return z == 0.0 ? kNotMeasured : std::arg(z) * 180 / std::numbers::pi; };
  for (const auto* axes : {&outcome.compensated, &outcome.uncompensated}) {
    for (const AxisTransparency& axis : *axes) {
      for (const ImpedancePoint& p : axis.points) {
        const double row[] = {axis.direction[0], axis.direction[1], axis.direction[2], axes == &outcome.compensated ? 1.0 : 0.0,
                              p.frequency_hz,    db(p.felt),        deg(p.felt),       db(p.rendered),
                              deg(p.rendered),   p.error_db(),      p.error_deg(),     p.handle_amplitude_m,
                              p.force_amplitude_N};
        writer.write_row(row, std::size(row));
      }
    }
  }
  writer.close();
  write_file_atomically(folder.staging() / "transparency-summary.json", outcome.summary.dump(2) + "\n");
  throw_if_interrupted("transparency");
  folder.commit();
  return outcome;
}

}  // namespace delta
