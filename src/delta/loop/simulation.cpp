#include "delta/loop/simulation.hpp"

#include <cmath>
#include <iomanip>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>

#include "delta/errors.hpp"
#include "delta/number_text.hpp"
#include "delta/loop/plant_stepper.hpp"
#include "delta/sim/transmission.hpp"
#include "delta/io/interrupt.hpp"

namespace delta {

namespace {

std::string at_time(double t) {
  std::ostringstream out;
  out.precision(6);
  out << "t = " << t << " s: ";
  return out.str();
}

// Joint-angle sensor with optional noise and encoder quantization.
class Sensors {
 public:
  // row_period_s: the time between two logged rows (the torque noise's AR(1) step).
  Sensors(const SensorSettings& settings, double row_period_s)
      : settings_(settings), rng_(settings.seed), force_rng_(settings.seed ^ 0x9e3779b97f4a7c15ULL),
        correlation_(settings.tau_noise_correlation_time_s > 0 ? std::exp(-row_period_s / settings.tau_noise_correlation_time_s) : 0.0) {}

  // θ as the encoder reports it; `ratio` the turns of its shaft per turn of the joint (n for a
  // motor-side encoder, 1 at the joint): a count is 2π / (counts · ratio) of the joint.
  Eigen::Vector3d angle(const Eigen::Vector3d& theta, const Eigen::Vector3d& ratio = Eigen::Vector3d::Ones()) {
    Eigen::Vector3d sensed = theta;
    if (settings_.theta_noise_std > 0) {
      for (int i = 0; i < 3; ++i) sensed[i] += settings_.theta_noise_std * normal_(rng_);
    }
    if (settings_.encoder_counts_per_rev > 0) {
      for (int i = 0; i < 3; ++i) {
        const double count = 2.0 * std::numbers::pi / (static_cast<double>(settings_.encoder_counts_per_rev) * ratio[i]);
        sensed[i] = count * std::round(sensed[i] / count);
      }
    }
    return sensed;
  }

  // What the handle's force sensor reads of the true force [N] (noise, then its low-pass over
  // `period_s`, starting at its first reading). Its own random stream: adding the sensor changes
  // no other sensor's noise.
  Eigen::Vector3d handle_force(const Eigen::Vector3d& force, double period_s) {
    const HandleForceSensor& sensor = *settings_.handle_force;
    Eigen::Vector3d read = force;
    if (sensor.noise_std_N > 0) {
      for (int i = 0; i < 3; ++i) read[i] += sensor.noise_std_N * normal_(force_rng_);
    }
    if (sensor.bandwidth_hz > 0 && force_started_) {
      const double blend = -std::expm1(-2 * std::numbers::pi * sensor.bandwidth_hz * period_s);
      read = filtered_force_ + blend * (read - filtered_force_);
    }
    force_started_ = true;
    filtered_force_ = read;
    return read;
  }

  Eigen::Vector3d logged_torque(const Eigen::Vector3d& tau) {
    Eigen::Vector3d logged = tau;
    if (settings_.tau_noise_std > 0) {
      if (correlation_ == 0) {
        for (int i = 0; i < 3; ++i) logged[i] += settings_.tau_noise_std * normal_(rng_);
      } else {
        // AR(1), stationary from the first row: e_k = ρ e_{k-1} + sqrt(1 - ρ²) σ w_k.
        const double innovation = first_row_ ? 1.0 : std::sqrt(1.0 - correlation_ * correlation_);
        for (int i = 0; i < 3; ++i) {
          torque_noise_[i] = (first_row_ ? 0.0 : correlation_ * torque_noise_[i]) + innovation * settings_.tau_noise_std * normal_(rng_);
        }
        first_row_ = false;
        logged += torque_noise_;
      }
    }
    return logged;
  }

 private:
  const SensorSettings& settings_;
  std::mt19937_64 rng_, force_rng_;
  Eigen::Vector3d filtered_force_ = Eigen::Vector3d::Zero();
  bool force_started_ = false;
  double correlation_;  // ρ between consecutive logged rows' torque noise
  Eigen::Vector3d torque_noise_ = Eigen::Vector3d::Zero();  // [N·m]
  bool first_row_ = true;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

void accumulate(TrackingMetrics& metrics, double& sum_squares, double& settled_sum_squares,
                double error, const Eigen::Vector3d& tau, bool settled) {
  ++metrics.samples;
  sum_squares += error * error;
  metrics.max = std::max(metrics.max, error);
  metrics.max_abs_torque = metrics.max_abs_torque.cwiseMax(tau.cwiseAbs());
  if (settled) {
    ++metrics.settled_samples;
    settled_sum_squares += error * error;
    metrics.settled_max = std::max(metrics.settled_max, error);
    metrics.settled_max_abs_torque = metrics.settled_max_abs_torque.cwiseMax(tau.cwiseAbs());
  }
}

// The rms errors from the sums of squares (samples counted by accumulate()).
void finish_rms(TrackingMetrics& m, double sum_squares, double settled_sum_squares) {
  if (m.samples > 0) m.rms = std::sqrt(sum_squares / static_cast<double>(m.samples));
  if (m.settled_samples > 0) m.settled_rms = std::sqrt(settled_sum_squares / static_cast<double>(m.settled_samples));
}

// A wall's and a hand's bookkeeping (ContactMetrics, the log's contact columns), tick by tick.
// The wall's work over a period is exact: the torque is held, so ∫ τ·θ̇ dt = τ·Δθ.
class ContactTracker {
 public:
  ContactTracker(const Scenario& scenario, ContactMetrics& metrics)
      : scenario_(scenario), wall_(scenario.controller.type == ControllerType::virtual_wall) {
    if (wall_) wall_theory(metrics);
  }

  // The run ended or stopped: the last hold is judged.
  void finish(ContactMetrics& metrics) {
    judge_.finish();
    metrics.oscillation = judge_.verdict();
  }

  // Tick k at time t: the sensed and the true chain, the applied torque, the hand's reference.
  void tick(double t, const ChainState& sensed, const ChainState& truth, const Eigen::Vector3d& tau,
            const Eigen::Vector3d& reference, ContactRow& row, ContactMetrics& metrics) {
    constexpr double kPushingDepth = 1e-3;  // [m]: the reference this deep in the wall is still pushing
    const Plant& plant = scenario_.plant;
    const VirtualWall& wall = scenario_.controller.wall;
    const double period = scenario_.controller.period_s;
    WallContact contact;
    Eigen::Vector3d wall_torque = Eigen::Vector3d::Zero();
    if (wall_) {
      contact = wall_contact(wall, sensed.position, sensed.velocity);
      wall_torque = tau - gravity_torque(scenario_.controller.model, sensed);
    }
    const double friction_power = friction_torque(plant.actuator, truth.dtheta).dot(truth.dtheta);
    const bool inside = contact.penetration_m > 0;
    if (started_) {
      metrics.wall_work_J += previous_wall_torque_.dot(truth.theta - previous_theta_);
      if (inside || previous_inside_) {
        metrics.friction_loss_J += 0.5 * period * (previous_friction_power_ + friction_power);
        metrics.contact_time_s += period;
      }
    }
    // A bounce: the handle left the wall while the hand still pushed into it, and came back.
    const bool pushing = (wall.point - reference).dot(wall.normal) >= kPushingDepth;
    if (inside && !previous_inside_) {
      ++metrics.contacts;
      if (left_while_pushing_) {
        ++metrics.bounces;
        metrics.last_bounce_s = t;
      }
    }
    if (pushing) {
      if (std::isnan(metrics.push_start_s)) metrics.push_start_s = t;
      metrics.push_end_s = t;
    }
    if (!inside) left_while_pushing_ = pushing && (left_while_pushing_ || previous_inside_);
    const Eigen::Vector3d hand =
        plant.hand ? hand_force(*plant.hand, plant.model.geometry, truth, t) : Eigen::Vector3d::Zero();
    metrics.peak_penetration_m = std::max(metrics.peak_penetration_m, contact.penetration_m);
    metrics.peak_wall_force_N = std::max(metrics.peak_wall_force_N, contact.force_N);
    metrics.peak_hand_force_N = std::max(metrics.peak_hand_force_N, hand.norm());
    // A hold: the hand's reference still (within 1 nm of the last tick's) and pushing. Angle
    // noise keeps a handle vibrating however stable the wall: such a run is not judged.
    if (wall_ && scenario_.sensors.theta_noise_std == 0) {
      const bool still = started_ && (reference - previous_reference_).norm() <= 1e-9;
      judge_.sample(t, (wall.point - truth.position).dot(wall.normal), pushing && still);
    }
    previous_reference_ = reference;
    metrics.stored_J = inside ? 0.5 * wall.stiffness_N_per_m * contact.penetration_m * contact.penetration_m : 0.0;
    // A handle that starts inside the wall finds energy already in its spring: not generated.
    if (!started_) metrics.stored_at_start_J = metrics.stored_J;
    metrics.energy_generated_J = metrics.wall_work_J + metrics.stored_J - metrics.stored_at_start_J - metrics.friction_loss_J;
    row.penetration = contact.penetration_m;
    row.wall_force = contact.force_N;
    row.wall_work = metrics.wall_work_J;
    row.hand_force = hand;
    row.true_position = truth.position;
    started_ = true;
    previous_inside_ = inside;
    previous_theta_ = truth.theta;
    previous_wall_torque_ = wall_torque;
    previous_friction_power_ = friction_power;
  }

 private:
  // What theory says of this wall at its point (NaN where the point is out of reach).
  void wall_theory(ContactMetrics& metrics) const {
    const Plant& plant = scenario_.plant;
    const VirtualWall& wall = scenario_.controller.wall;
    const double period = scenario_.controller.period_s;
    try {
      const double b = handle_damping(plant.model.geometry, plant.actuator, wall.point, wall.normal);
      metrics.handle_damping_Ns_per_m = b;
      metrics.colgate_stiffness_limit_N_per_m = colgate_stiffness_limit(b, wall.damping_Ns_per_m, period);
      metrics.passive = colgate_passive(b, wall.stiffness_N_per_m, wall.damping_Ns_per_m, period);
      const SampledContact linear = sampled_contact(plant, wall.point, wall.normal, period,
                                                    scenario_.sensors.velocity == VelocitySource::difference,
                                                    scenario_.sensors.encoder_side);
      metrics.stability_limit_N_per_m = contact_stiffness_limit(linear, wall.damping_Ns_per_m);
      metrics.predicted_decay_per_s = contact_decay_rate(linear, wall.stiffness_N_per_m, wall.damping_Ns_per_m);
      metrics.felt_stiffness_N_per_m = wall.stiffness_N_per_m;
      if (plant.transmission) {
        const double cable = handle_cable_stiffness(plant.model.geometry, *plant.transmission, wall.point, wall.normal);
        metrics.cable_stiffness_N_per_m = cable;
        if (scenario_.sensors.encoder_side == EncoderSide::motor) {
          metrics.felt_stiffness_N_per_m = 1.0 / (1.0 / wall.stiffness_N_per_m + 1.0 / cable);
        }
      }
    } catch (const KinematicError&) {
    }
  }

  const Scenario& scenario_;
  const bool wall_;
  HoldJudge judge_;
  bool started_ = false, previous_inside_ = false, left_while_pushing_ = false;
  Eigen::Vector3d previous_reference_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_theta_ = Eigen::Vector3d::Zero(), previous_wall_torque_ = Eigen::Vector3d::Zero();
  double previous_friction_power_ = 0;
};

// Stepped across a parallel singularity between two ticks? Between two ticks the platform moves
// as its velocity says (trapezoid rule, error O(period³): a few 1e-4 of the distance in the runs we
// know); forward kinematics that landed on the other assembly branch breaks that, and |det A| that
// fell towards 0 and rises again says the same.
// The largest ω h MuJoCo's step may make of the cable's fastest mode (its RK4's phase error
// (ω h)⁴/120 a step, 5e-4 at 0.5).
constexpr double kMujocoCableStep = 0.5;

class SingularityWatch {
 public:
  // A platform that starts at rest does not follow the trapezoid rule over its first tick: under a
  // smoothly rising force it moves as tⁿ (n >= 3; behind a cable n >= 5), which the rule misses by
  // (n − 2)/(2n) of the distance, above kAssemblyJump at any period. So a first tick from rest is
  // judged by |det A| alone: it can cross only from a pose already near singular. The rule follows
  // the motion, on every plant.
  // Tick k's true chain: the last tick's |det A|/L³ if the platform crossed since it, else -1.
  double crossed(long k, const ChainState& truth, double period) {
    double crossing = -1;
    if (k > 0) {
      const Eigen::Vector3d predicted = previous_position_ + 0.5 * period * (previous_velocity_ + truth.velocity);
      const double jump = (truth.position - predicted).norm();
      const double travelled = 0.5 * period * (previous_velocity_.norm() + truth.velocity.norm()) + 1e-9;
      const double extrapolated = 2 * previous_measure_ - measure_before_;  // linear, from the two last ticks
      const bool turned = k > 1 && extrapolated < 0 && truth.parallel_measure > previous_measure_;
      const bool from_rest = k == 1 && previous_velocity_.isZero(0.0);
      const bool could_cross = k == 1 ? !from_rest || previous_measure_ < kNearSingular
                                      : previous_measure_ < kNearSingular ||
                                            previous_measure_ < kCrossingReach * std::abs(previous_measure_ - measure_before_);
      if (could_cross && (jump > kAssemblyJump * travelled || (turned && jump > 0.1 * kAssemblyJump * travelled))) {
        crossing = previous_measure_;
      }
    }
    measure_before_ = previous_measure_;
    previous_position_ = truth.position;
    previous_velocity_ = truth.velocity;
    previous_measure_ = truth.parallel_measure;
    return crossing;
  }

 private:
  static constexpr double kAssemblyJump = 0.1;  // of the distance the velocity explains
  // Only a platform whose |det A|/L³ could reach 0 within the period can have changed assembly
  // branch: within kCrossingReach of its last tick's change of zero, or below kNearSingular. A
  // handle that vibrates far from a singularity (near its velocity reversals the velocity explains
  // almost no distance, and the trapezoid rule's own error is larger than 0.1 of it) never is.
  static constexpr double kCrossingReach = 10.0;
  static constexpr double kNearSingular = 0.02;
  Eigen::Vector3d previous_position_ = Eigen::Vector3d::Zero(), previous_velocity_ = Eigen::Vector3d::Zero();  // W
  double previous_measure_ = 0, measure_before_ = 0;  // |det A|/L³ at the last two ticks
};

bool finite(const PlantState& state) {
  for (double x : state) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

// The state after a period: finite, and no joint faster than kDivergedVelocity. RunError if not.
void require_bounded(const PlantState& state) {
  constexpr double kDivergedVelocity = 1e3;  // [rad/s]: far beyond any real delta
  if (!finite(state)) throw RunError("diverged: the state is no longer finite");
  for (int i = 3; i < 6; ++i) {
    if (std::abs(state[i]) > kDivergedVelocity) {
      std::ostringstream message;
      message.precision(4);
      message << "diverged: |dtheta" << i - 2 << "| = " << std::abs(state[i]) << " rad/s exceeds "
              << kDivergedVelocity << " rad/s";
      throw RunError(message.str());
    }
  }
}

// The log row of tick t: what the sensors read, the logged torque, the desired motion.
void fill_row(double t, const ChainState& sensed, const Eigen::Vector3d& ddtheta, const Eigen::Vector3d& logged_tau,
              const DesiredMotion& desired, LogRow& row) {
  row.t = t;
  row.theta = sensed.theta;
  row.dtheta = sensed.dtheta;
  row.ddtheta = ddtheta;
  row.tau = logged_tau;
  row.theta_d = desired.joint.theta;
  row.position = sensed.position;
  row.position_d = desired.cartesian.position;
}

// The true chain at each tick, with cos θ and sin θ by angle addition from the last tick's, afresh
// from libm every kTrigRefresh ticks so that rounding cannot build up over a long run.
class TruthChain {
 public:
  ChainState at(long k, const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& dtheta) {
    constexpr long kTrigRefresh = 64;
    if (k % kTrigRefresh == 0) {
      cos_ = theta.array().cos();
      sin_ = theta.array().sin();
    } else {
      trig_near(theta, theta_, cos_, sin_, cos_, sin_);
    }
    theta_ = theta;
    ChainState truth = evaluate_chain(geometry, theta, cos_, sin_);
    set_chain_velocity(geometry, dtheta, truth);
    return truth;
  }

 private:
  Eigen::Vector3d theta_, cos_, sin_;  // the last tick's θ, cos θ, sin θ
};

}  // namespace

const std::vector<std::string>& log_columns() {
  static const std::vector<std::string> columns{
      "t",        "theta1",   "theta2",   "theta3",   "dtheta1",  "dtheta2",  "dtheta3",  "ddtheta1",
      "ddtheta2", "ddtheta3", "tau1",     "tau2",     "tau3",     "theta1_d", "theta2_d", "theta3_d",
      "x",        "y",        "z",        "x_d",      "y_d",      "z_d"};
  return columns;
}

bool logs_contact(const Scenario& scenario) {
  return scenario.controller.type == ControllerType::virtual_wall || scenario.plant.hand.has_value();
}

std::vector<std::string> log_columns(const Scenario& scenario) {
  std::vector<std::string> columns = log_columns();
  if (logs_contact(scenario)) {
    for (const char* name : {"wall_penetration", "wall_force", "wall_work", "hand_force_x", "hand_force_y", "hand_force_z"}) {
      columns.emplace_back(name);
    }
  }
  if (scenario.controller.passivity) columns.emplace_back("passivity_energy");
  return columns;
}

int flatten(const LogRow& row, double* values, bool contact, bool passivity) {
  values[0] = row.t;
  const Eigen::Vector3d* groups[] = {&row.theta, &row.dtheta,   &row.ddtheta,   &row.tau,
                                     &row.theta_d, &row.position, &row.position_d};
  int k = 1;
  for (const Eigen::Vector3d* group : groups) {
    for (int i = 0; i < 3; ++i) values[k++] = (*group)[i];
  }
  if (contact) {
    values[k++] = row.contact.penetration;
    values[k++] = row.contact.wall_force;
    values[k++] = row.contact.wall_work;
    for (int i = 0; i < 3; ++i) values[k++] = row.contact.hand_force[i];
  }
  if (passivity) values[k++] = row.contact.passivity_energy;
  return k;
}

long tick_count(const Scenario& scenario) {
  const double ratio = scenario.duration_s / scenario.controller.period_s;
  if (ratio > kMaxTicks) {
    std::ostringstream message;
    message << "duration = " << scenario.duration_s << " s is " << std::setprecision(3) << ratio
            << " control periods of " << scenario.controller.period_s << " s, more than the " << kMaxTicks
            << " a run may have (11.6 days at 1 kHz)";
    throw InputError(message.str());
  }
  const long n = std::lround(ratio);
  if (std::abs(ratio - static_cast<double>(n)) > 1e-6 * std::max(1.0, ratio) || n < 1) {
    std::ostringstream message;
    message << "duration = " << scenario.duration_s << " s: must be a positive whole number of controller.period = "
            << scenario.controller.period_s << " s";
    throw InputError(message.str());
  }
  return n;
}

namespace {

// The first tick in [first, last] at which the desired motion is out of reach or singular, as
// "trajectory: t = ...: why", or nothing.
std::optional<std::string> trajectory_problem(const Scenario& scenario, long first, long last,
                                              const std::function<void(double)>& progress = {}) {
  const long report_every = std::max(1L, last / 100);
  for (long k = first; k <= last; ++k) {
    const double t = static_cast<double>(k) * scenario.controller.period_s;
    try {
      scenario.trajectory->at(scenario.plant.model.geometry, t);
    } catch (const KinematicError& error) {
      return "trajectory: " + at_time(t) + error.what();
    }
    if (progress && k % report_every == 0) progress(static_cast<double>(k) / static_cast<double>(last));
    if (k % 16384 == 0) throw_if_interrupted("checking the trajectory");  // a long one answers Ctrl-C too
  }
  return std::nullopt;
}

}  // namespace

std::vector<std::string> scenario_problems(const Scenario& scenario, TrajectoryCheck check,
                                           const std::function<void(double)>& progress) {
  std::vector<std::string> problems;
  const Geometry& geometry = scenario.plant.model.geometry;
  try {
    evaluate_chain(geometry, scenario.initial.theta);
  } catch (const KinematicError& error) {
    problems.push_back(std::string("initial pose is not usable: ") + error.what());
  }
  long ticks = 0;
  try {
    ticks = tick_count(scenario);
  } catch (const InputError& error) {
    problems.push_back(error.what());
    return problems;
  }
  if (problems.empty()) {
    try {
      run_cost(scenario);
    } catch (const InputError& error) {
      problems.push_back(error.what());
    }
  }
  if (check == TrajectoryCheck::none) return problems;
  // The first time it fails; later ones follow from it.
  if (const auto problem = trajectory_problem(scenario, 0, ticks, progress)) problems.push_back(*problem);
  return problems;
}

namespace {

// Measured on the 2-core machine (docs/performance.md): data/paper.json, 5000 ticks in 0.0103 s;
// data/cable.json, 5000 ticks of 23 substeps in 0.138 s, and of 1082 substeps (stiffness 3e7) in 4.52 s.
constexpr double kTickSeconds = 2e-6;
constexpr double kCableTickSeconds = 6e-6;
constexpr double kCableSubstepSeconds = 0.9e-6;

std::string duration_words(double seconds) {
  if (seconds < 120) return format_measurement(seconds) + " s";
  if (seconds < 7200) return format_measurement(seconds / 60) + " min";
  if (seconds < 2 * 86400) return format_measurement(seconds / 3600) + " h";
  return format_measurement(seconds / 86400) + " days";
}

}  // namespace

RunCost run_cost(const Scenario& scenario) {
  RunCost cost;
  cost.ticks = tick_count(scenario);
  const Plant& plant = scenario.plant;
  if (plant.transmission && !plant.mujoco) {
    const ChainState chain = evaluate_chain(plant.model.geometry, scenario.initial.theta);
    cost.substeps = transmission_substeps(plant, chain, scenario.controller.period_s);  // refuses past the bound
  }
  const double per_tick = plant.transmission && !plant.mujoco ? kCableTickSeconds + cost.substeps * kCableSubstepSeconds : kTickSeconds;
  cost.expected_wall_s = static_cast<double>(cost.ticks + 1) * per_tick;
  return cost;
}

std::optional<std::string> run_cost_warning(const Scenario& scenario) {
  try {
    const RunCost cost = run_cost(scenario);
    if (cost.substeps <= kWarnCableSubsteps) return std::nullopt;
    const ChainState chain = evaluate_chain(scenario.plant.model.geometry, scenario.initial.theta);
    return transmission_substeps_reason(scenario.plant, chain, scenario.controller.period_s) + " needs " +
           format_measurement(cost.substeps) + " RK4 substeps a tick (real cables: tens); expected wall time about " +
           duration_words(cost.expected_wall_s) + " for " + format_measurement(static_cast<double>(cost.ticks)) + " ticks";
  } catch (const std::exception&) {  // the problems are scenario_problems' to report
    return std::nullopt;
  }
}

void check_scenario(const Scenario& scenario) {
  const std::vector<std::string> problems = scenario_problems(scenario);
  if (problems.size() == 1) throw InputError(problems.front());
  if (!problems.empty()) throw InputProblems(problems);
}

RunOutcome simulate(const Scenario& scenario, LogSink* sink,
                    const std::function<void(double)>& progress, const std::atomic<int>* stop) {
  const Plant& plant = scenario.plant;
  const Geometry& geometry = plant.model.geometry;
  const double period = scenario.controller.period_s;
  const long ticks = tick_count(scenario);

  RunOutcome outcome;
  Sensors sensors(scenario.sensors, period * static_cast<double>(scenario.decimation));
  PlantState state{};
  for (int i = 0; i < 3; ++i) {
    state[i] = scenario.initial.theta[i];
    state[i + 3] = scenario.initial.dtheta[i];
  }
  OdeintStepper native(plant);  // on the stack: a run of the native plant allocates nothing
  const std::unique_ptr<PlantStepper> mujoco = plant.mujoco ? make_plant_stepper(plant, state) : nullptr;
  std::unique_ptr<CableStepper> cable;  // the native plant with its cable
  if (plant.transmission) {
    if (!plant.mujoco) cable = std::make_unique<CableStepper>(plant, state, period);
    outcome.transmission = RunOutcome::Transmission{};  // not emplace(): clang 14 takes a nested struct with member initialisers as not default-constructible
    outcome.transmission->substeps = cable ? cable->substeps() : static_cast<int>(std::lround(period / plant.mujoco->settings.timestep_s));
    outcome.transmission->natural_frequencies_hz =
        transmission_frequencies_hz(plant, evaluate_chain(geometry, scenario.initial.theta));
    // MuJoCo's step is the user's: refused when too long for the cable's fastest mode.
    const double fastest = 2 * std::numbers::pi * outcome.transmission->natural_frequencies_hz[2];
    if (plant.mujoco && fastest * plant.mujoco->settings.timestep_s > kMujocoCableStep) {
      std::ostringstream message;
      message.precision(3);
      message << "plant.mujoco.timestep = " << plant.mujoco->settings.timestep_s << " s is too long for the cable's "
              << fastest / (2 * std::numbers::pi) << " Hz mode: at most " << kMujocoCableStep / fastest
              << " s (omega h <= " << kMujocoCableStep << "), a whole number of them per control period";
      throw InputError(message.str());
    }
  }
  PlantStepper* const integrator = cable ? cable.get() : mujoco ? mujoco.get() : &native;
  const bool motor_side = scenario.sensors.encoder_side == EncoderSide::motor;
  Eigen::Vector3d previous_sensed = scenario.initial.theta;
  SingularityWatch singularity;
  bool first_tick = true;
  double sum_squares = 0, settled_sum_squares = 0;
  const bool contact_columns = logs_contact(scenario);
  outcome.contact.present = contact_columns;
  ContactTracker contact(scenario, outcome.contact);
  ControllerState controller_state;
  if (scenario.controller.passivity) outcome.passivity = RunOutcome::Passivity{};
  const bool force_sensor = scenario.sensors.handle_force && plant.hand;
  Eigen::Vector3d previous_tau = Eigen::Vector3d::Zero();  // the torque held over the last period (0 before the first)
  LogRow row;
  TruthChain truth_chain;
  ChainState noisy_chain;  // what imperfect sensors report
  double t = 0.0;
  try {
    for (long k = 0; k <= ticks; ++k) {
      t = static_cast<double>(k) * period;
      const Eigen::Vector3d theta(state[0], state[1], state[2]);
      const Eigen::Vector3d dtheta(state[3], state[4], state[5]);
      const ChainState truth = truth_chain.at(k, geometry, theta, dtheta);
      if (const double measure = singularity.crossed(k, truth, period); measure >= 0) {
        t -= period;
        --outcome.steps;
        std::ostringstream message;
        message.precision(3);
        message << "reached a parallel singularity before the next tick (|det A|/L^3 = " << measure
                << " here, falling; the integrator stepped across it: a smaller step, e.g. more "
                   "plant.integrator.substeps, stops at it)";
        throw RunError(message.str());
      }

      // Sense.
      const ChainState* sensed_state = &truth;  // ideal sensors: the truth itself, no copy
      if (!scenario.sensors.ideal()) {
        // A motor-side encoder reads φ = θ_m / n (θ itself when the transmission is rigid).
        Eigen::Vector3d motor_angle = theta, motor_rate = dtheta;
        if (motor_side) integrator->motor_state(motor_angle, motor_rate);  // θ itself when the transmission is rigid
        const Eigen::Vector3d sensed = motor_side ? sensors.angle(motor_angle, plant.actuator.gear_ratio) : sensors.angle(theta);
        Eigen::Vector3d sensed_rate = motor_side ? motor_rate : dtheta;
        if (scenario.sensors.velocity == VelocitySource::difference) {
          sensed_rate = first_tick ? scenario.initial.dtheta : Eigen::Vector3d((sensed - previous_sensed) / period);
        }
        previous_sensed = sensed;
        noisy_chain = evaluate_chain(geometry, sensed, sensed_rate);
        sensed_state = &noisy_chain;
      }
      const ChainState& sensed_chain = *sensed_state;
      first_tick = false;

      // Control, saturation, and the plant's response to the held torque.
      const DesiredMotion desired = [&] {
        try {
          return scenario.trajectory->at(geometry, t);
        } catch (const KinematicError& error) {  // the input's fault, found as the tick is reached
          throw InputError("trajectory: " + at_time(t) + error.what());
        }
      }();
      if (force_sensor) {
        // The hand's push on the handle, F_h − m_h P̈, with P̈ what the last tick's torque gives now.
        const Eigen::Vector3d before = integrator->acceleration(truth, previous_tau, t);
        const Eigen::Vector3d push = hand_force(*plant.hand, geometry, truth, t) -
                                     plant.hand->mass_kg * (truth.jacobian * before + truth.jacobian_dot_dtheta);
        controller_state.handle_force = sensors.handle_force(push, period);
      }
      const Eigen::Vector3d command = control_torque(scenario.controller, t, sensed_chain, desired, controller_state);
      if (outcome.passivity) {
        RunOutcome::Passivity& p = *outcome.passivity;
        p.min_energy_J = std::min(p.min_energy_J, controller_state.observed_energy);
        p.final_energy_J = controller_state.observed_energy;
        if (controller_state.passivity_damping > 0) ++p.active_ticks;
        p.max_damping_Ns_per_m = std::max(p.max_damping_Ns_per_m, controller_state.passivity_damping);
        row.contact.passivity_energy = controller_state.observed_energy;
      }
      if (!command.allFinite()) throw RunError("controller produced a non-finite torque");
      const Eigen::Vector3d tau = saturate_torque(plant.actuator, command);
      previous_tau = tau;
      const Eigen::Vector3d ddtheta = integrator->acceleration(truth, tau, t);
      if (contact_columns) {
        contact.tick(t, sensed_chain, truth, tau, desired.cartesian.position, row.contact, outcome.contact);
      }

      const double error = (truth.position - desired.cartesian.position).norm();
      accumulate(outcome.metrics, sum_squares, settled_sum_squares, error, tau,
                 t >= scenario.settle_time_s - 1e-12);

      if (sink && k % scenario.decimation == 0) {
        fill_row(t, sensed_chain, ddtheta, sensors.logged_torque(tau), desired, row);
        sink->write(row);
      }
      if (k == ticks) break;
      if (stop && stop->load(std::memory_order_relaxed) != 0) {  // after logging tick k, as at the end
        outcome.ok = false;
        outcome.interrupted_by = stop->load();
        outcome.error = at_time(t) + "interrupted by " + signal_name(outcome.interrupted_by);
        break;
      }

      integrator->advance(state, tau, t, period, PeriodStart{&ddtheta, &truth});
      ++outcome.steps;
      require_bounded(state);
      if (progress && (k + 1) % 1000 == 0) progress(t + period);
    }
  } catch (const KinematicError& error) {
    outcome.ok = false;
    // The plant started inside the workspace; where the rods stop closing the two assembly
    // modes meet, so a state the integrator reached there has crossed a parallel singularity.
    const bool crossed = error.kind() == KinematicError::Kind::out_of_workspace && t > 0.0;
    outcome.error = at_time(t) + (crossed ? "reached a parallel singularity: " : "") + error.what();
  } catch (const RunError& error) {
    outcome.ok = false;
    outcome.error = at_time(t) + error.what();
  }
  // A run that failed before the end: if the desired motion is out of reach later, that is what
  // is wrong (bad input, as validate would say), not the failure it led to.
  if (!outcome.ok && !outcome.interrupted_by) {
    if (const auto problem = trajectory_problem(scenario, outcome.steps + 1, ticks)) throw InputError(*problem);
  }
  if (contact_columns) contact.finish(outcome.contact);
  outcome.simulated_s = static_cast<double>(outcome.steps) * period;
  outcome.right_hand_side_evaluations = integrator->right_hand_side_evaluations();
  outcome.constraint_violation_m = integrator->constraint_violation_m();
  if (outcome.transmission) {
    outcome.transmission->max_twist_rad = integrator->max_twist_rad();
    outcome.transmission->grip_torque_Nm = plant.transmission->grip_torque_Nm;
    outcome.transmission->stiffness = plant.transmission->stiffness;
    outcome.transmission->first_slip_s = std::numeric_limits<double>::quiet_NaN();
    if (cable) {
      outcome.transmission->slip_time_s = cable->slip_time_s();
      outcome.transmission->first_slip_s = cable->first_slip_s();
      outcome.transmission->max_slip_rad = cable->max_slip_rad();
    }
  }
  finish_rms(outcome.metrics, sum_squares, settled_sum_squares);
  return outcome;
}

}  // namespace delta
