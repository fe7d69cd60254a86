#include "delta/design/excite.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "delta/model/dynamics.hpp"
#include "delta/errors.hpp"
#include "delta/identify/identify.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/model/regressor.hpp"
#include "delta/sim/trajectory.hpp"

namespace delta {

namespace {

constexpr double kInfeasible = 1e3;  // a constraint's value where the motion cannot be evaluated
constexpr int kCheckFactor = 10;       // a result is checked at this many times the optimiser's samples
constexpr double kCheckTolerance = 0.01;  // ... and may exceed a limit there by this fraction

}  // namespace

bool ExcitationMeasures::within(const ExcitationLimits& limits, double tolerance) const {
  const double range = limits.max_theta_deg - limits.min_theta_deg;
  return reachable && max_joint_speed <= limits.max_joint_speed * (1 + tolerance) &&
         max_torque <= limits.max_torque * (1 + tolerance) &&
         max_jacobian_condition <= limits.max_jacobian_condition * (1 + tolerance) &&
         min_theta_deg >= limits.min_theta_deg - tolerance * range && max_theta_deg <= limits.max_theta_deg + tolerance * range &&
         condition <= limits.max_regressor_condition * (1 + tolerance);
}

namespace {

// d_I and d_G: the change of the mass parameters π per unit of the inertial and the gravity split
// (the split fits of docs/model.md §5 regress on Y d_I and Y d_G). A property of the mechanism:
// computed once per design, not at every evaluation.
using SplitDirections = Eigen::Matrix<double, kMassParameterCount, 2>;
SplitDirections split_directions(const LoadedConfig& config) {
  const Mechanism mechanism = mechanism_of(config);
  const ParameterVector base = split_parameters(mechanism, 0, 0);
  SplitDirections directions;
  directions.col(0) = (split_parameters(mechanism, 1, 0) - base).head<kMassParameterCount>();
  directions.col(1) = (split_parameters(mechanism, 0, 1) - base).head<kMassParameterCount>();
  return directions;
}

ExcitationMeasures measure(const LoadedConfig& config, const SplitDirections& directions, const Trajectory& trajectory,
                           double duration_s, int samples);

ExcitationMeasures measure_fourier(const LoadedConfig& config, const SplitDirections& directions,
                                   const FourierCoefficients& fourier, int samples_per_period) {
  const FourierTrajectory trajectory(fourier.period_s, fourier.q0, fourier.a, fourier.b);
  return measure(config, directions, trajectory, fourier.period_s, samples_per_period);
}

}  // namespace

ExcitationMeasures measure_excitation(const LoadedConfig& config, const FourierCoefficients& fourier, int samples_per_period) {
  return measure_fourier(config, split_directions(config), fourier, samples_per_period);
}

ExcitationMeasures measure_trajectory(const LoadedConfig& config, const Trajectory& trajectory, double duration_s, int samples) {
  return measure(config, split_directions(config), trajectory, duration_s, samples);
}

namespace {

ExcitationMeasures measure(const LoadedConfig& config, const SplitDirections& directions, const Trajectory& trajectory,
                           double duration_s, int samples) {
  const Scenario& scenario = config.scenario;
  const Geometry& geometry = scenario.plant.model.geometry;
  const int samples_per_period = samples;
  ExcitationMeasures m;
  m.min_theta_deg = std::numeric_limits<double>::infinity();
  m.max_theta_deg = -std::numeric_limits<double>::infinity();
  Eigen::Matrix<double, kMassParameterCount, kMassParameterCount> information =
      Eigen::Matrix<double, kMassParameterCount, kMassParameterCount>::Zero();
  for (int k = 0; k < samples_per_period; ++k) {
    const double t = duration_s * k / samples_per_period;
    JointSample joint;
    ChainState chain;
    try {
      const DesiredMotion desired = trajectory.at(geometry, t);
      joint = desired.joint;
      chain = evaluate_chain(geometry, joint.theta, joint.dtheta);
    } catch (const KinematicError& error) {
      m.problem = "t = " + format_number(t, 4) + " s: " + error.what();
      return m;
    }
    const RegressorRows y = regressor(geometry, scenario.plant.model.gravity, chain, joint.ddtheta, 0.01);
    const auto mass_columns = y.leftCols<kMassParameterCount>();
    information.noalias() += mass_columns.transpose() * mass_columns;
    const Eigen::Vector3d torque = inverse_dynamics(scenario.controller.model, chain, joint.ddtheta);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(chain.jacobian);
    const Eigen::Vector3d sigma = svd.singularValues();
    m.max_jacobian_condition = std::max(m.max_jacobian_condition, sigma[2] > 0 ? sigma[0] / sigma[2] : kInfeasible);
    m.max_joint_speed = std::max(m.max_joint_speed, joint.dtheta.cwiseAbs().maxCoeff());
    m.max_torque = std::max(m.max_torque, torque.cwiseAbs().maxCoeff());
    m.min_theta_deg = std::min(m.min_theta_deg, joint.theta.minCoeff() / kDegree);
    m.max_theta_deg = std::max(m.max_theta_deg, joint.theta.maxCoeff() / kDegree);
  }
  const Eigen::VectorXd scale = information.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = scale.asDiagonal() * information * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(scaled);
  const Eigen::VectorXd lambda = eigen.eigenvalues();  // ascending
  if (!(lambda[0] > 0) || !information.diagonal().allFinite()) {
    m.problem = "the motion does not excite every parameter";
    return m;
  }
  m.reachable = true;
  m.condition = std::sqrt(lambda[lambda.size() - 1] / lambda[0]);
  // D-optimality: the information per sample in the parameters' own units (scale-dependent, so
  // it rewards a larger signal for the same noise, unlike the scaled condition number).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> raw(information / samples_per_period);
  m.log_determinant = raw.eigenvalues().array().max(1e-300).log().sum();
  const Eigen::MatrixXd per_sample = information / samples_per_period;
  const Eigen::Matrix2d pair = directions.transpose() * per_sample * directions;
  const Eigen::Matrix<double, kMassParameterCount, 1> joint = directions.col(0) + directions.col(1);
  const double joint_information = joint.dot(per_sample * joint);
  if (pair.determinant() > 0 && joint_information > 0) {
    const Eigen::Matrix2d pair_covariance = pair.inverse();
    m.split_std = Eigen::Vector3d(1 / std::sqrt(joint_information), std::sqrt(pair_covariance(0, 0)),
                                  std::sqrt(pair_covariance(1, 1)));
  }
  return m;
}

}  // namespace

std::string describe_excitation(const ExcitationMeasures& m) {
  if (!m.reachable) return "not usable: " + m.problem;
  return "condition number " + format_number(m.condition, 4) + ", log det " + format_number(m.log_determinant, 4) +
         ", split std per unit noise (joint, inertial, gravity) " + format_number(m.split_std[0], 3) + " " +
         format_number(m.split_std[1], 3) + " " + format_number(m.split_std[2], 3) +
         "; max |dtheta| " + format_number(m.max_joint_speed, 3) + " rad/s, max |tau| " +
         format_number(m.max_torque, 3) + " N*m, max cond J " + format_number(m.max_jacobian_condition, 3) +
         ", theta in [" + format_number(m.min_theta_deg, 3) + ", " + format_number(m.max_theta_deg, 3) + "] deg";
}

std::optional<FourierCoefficients> config_fourier(const LoadedConfig& config) {
  const nlohmann::json& trajectory = config.resolved.at("trajectory");
  if (trajectory.value("type", std::string()) != "fourier") return std::nullopt;
  FourierCoefficients f;
  f.period_s = trajectory.at("period").get<double>();
  const auto harmonics = trajectory.at("harmonics").get<long>();
  for (int i = 0; i < 3; ++i) f.q0[i] = trajectory.at("q0").at(static_cast<std::size_t>(i)).get<double>();
  f.a.resize(3, harmonics);
  f.b.resize(3, harmonics);
  for (int i = 0; i < 3; ++i) {
    for (long l = 0; l < harmonics; ++l) {
      f.a(i, l) = trajectory.at("a").at(static_cast<std::size_t>(i)).at(static_cast<std::size_t>(l)).get<double>();
      f.b(i, l) = trajectory.at("b").at(static_cast<std::size_t>(i)).at(static_cast<std::size_t>(l)).get<double>();
    }
  }
  return f;
}

namespace {

// The optimiser's variables: a_il for l >= 2 and b_il for every l (3 (2H − 1) numbers); a_i1 and
// q0 follow from starting at rest at θ0.
class Parametrisation {
 public:
  Parametrisation(int harmonics, double period_s, const Eigen::Vector3d& theta0)
      : harmonics_(harmonics), period_s_(period_s), theta0_(theta0) {}

  int size() const { return 3 * (2 * harmonics_ - 1); }

  FourierCoefficients coefficients(const double* x) const {
    FourierCoefficients f;
    f.period_s = period_s_;
    f.a = Eigen::MatrixXd::Zero(3, harmonics_);
    f.b = Eigen::MatrixXd::Zero(3, harmonics_);
    int k = 0;
    for (int i = 0; i < 3; ++i) {
      for (int l = 1; l < harmonics_; ++l) f.a(i, l) = x[k++];
      f.a(i, 0) = -f.a.row(i).tail(harmonics_ - 1).sum();  // θ̇(0) = Σ a = 0
    }
    for (int i = 0; i < 3; ++i) {
      for (int l = 0; l < harmonics_; ++l) f.b(i, l) = x[k++];
    }
    const double omega = 2.0 * std::numbers::pi / period_s_;
    for (int i = 0; i < 3; ++i) {  // θ(0) = q0 − Σ b_l/(lω) = θ0
      double offset = 0;
      for (int l = 0; l < harmonics_; ++l) offset += f.b(i, l) / ((l + 1) * omega);
      f.q0[i] = theta0_[i] + offset;
    }
    return f;
  }

  /// The variables of coefficients that start at rest at θ0 (their a_i1 and q0 are implied).
  std::vector<double> variables(const FourierCoefficients& f) const {
    std::vector<double> x;
    for (int i = 0; i < 3; ++i) {
      for (int l = 1; l < harmonics_; ++l) x.push_back(f.a(i, l));
    }
    for (int i = 0; i < 3; ++i) {
      for (int l = 0; l < harmonics_; ++l) x.push_back(f.b(i, l));
    }
    return x;
  }

 private:
  int harmonics_;
  double period_s_;
  Eigen::Vector3d theta0_;
};

// What COBYLA sees: the criterion, and the limits as constraints c(x) <= 0 (each scaled to 1).
struct Problem {
  const LoadedConfig* config;
  const Parametrisation* parametrisation;
  const ExciteOptions* options;
  SplitDirections directions;
  std::vector<double> last_x;
  ExcitationMeasures last;

  const ExcitationMeasures& measure(const double* x) {
    const auto n = static_cast<std::size_t>(parametrisation->size());
    if (last_x.size() != n || !std::equal(last_x.begin(), last_x.end(), x)) {
      last_x.assign(x, x + n);
      last = measure_fourier(*config, directions, parametrisation->coefficients(x), options->samples_per_period);
    }
    return last;
  }
};

double criterion_of(const ExcitationMeasures& m, ExcitationCriterion criterion) {
  if (!m.reachable) return kInfeasible;
  switch (criterion) {
    case ExcitationCriterion::condition: return std::log(m.condition);
    case ExcitationCriterion::log_determinant: return -m.log_determinant;
    case ExcitationCriterion::split: return m.split_std.array().log().sum();
  }
  return kInfeasible;
}

// The criterion as shown: the condition number, log det, or the geometric mean of the split stds.
double shown_criterion(double value, ExcitationCriterion criterion) {
  switch (criterion) {
    case ExcitationCriterion::condition: return std::exp(value);
    case ExcitationCriterion::log_determinant: return -value;
    case ExcitationCriterion::split: return std::exp(value / 3);
  }
  return value;
}

double objective(unsigned /*n*/, const double* x, double* gradient, void* data) {
  if (gradient) return kInfeasible;  // COBYLA asks for none
  Problem& problem = *static_cast<Problem*>(data);
  return criterion_of(problem.measure(x), problem.options->criterion);
}

void constraints(unsigned m, double* result, unsigned /*n*/, const double* x, double* gradient, void* data) {
  if (gradient) return;
  Problem& problem = *static_cast<Problem*>(data);
  const ExcitationMeasures& e = problem.measure(x);
  const ExcitationLimits& limits = problem.config->excitation;
  if (!e.reachable) {
    std::fill(result, result + m, kInfeasible);
    return;
  }
  const double range = limits.max_theta_deg - limits.min_theta_deg;
  result[0] = e.max_joint_speed / limits.max_joint_speed - 1;
  result[1] = e.max_torque / limits.max_torque - 1;
  result[2] = e.max_jacobian_condition / limits.max_jacobian_condition - 1;
  result[3] = (e.max_theta_deg - limits.max_theta_deg) / range;
  result[4] = (limits.min_theta_deg - e.min_theta_deg) / range;
  result[5] = std::log(e.condition / limits.max_regressor_condition);
}

constexpr unsigned kConstraints = 6;

// Which limit an excitation breaks first, for the message when no start meets them.
std::string binding_limit(const ExcitationMeasures& m, const ExcitationLimits& limits) {
  if (!m.reachable) return m.problem;
  if (m.max_joint_speed > limits.max_joint_speed) return "joint speed " + format_number(m.max_joint_speed, 3) + " rad/s > excitation.max_joint_speed " + format_number(limits.max_joint_speed, 3);
  if (m.max_torque > limits.max_torque) return "torque " + format_number(m.max_torque, 3) + " N*m > excitation.max_torque " + format_number(limits.max_torque, 3);
  if (m.max_jacobian_condition > limits.max_jacobian_condition) return "Jacobian condition " + format_number(m.max_jacobian_condition, 3) + " > excitation.max_jacobian_condition " + format_number(limits.max_jacobian_condition, 3);
  if (m.condition > limits.max_regressor_condition) return "regressor condition " + format_number(m.condition, 3) + " > excitation.max_regressor_condition " + format_number(limits.max_regressor_condition, 3);
  return "joint range [" + format_number(m.min_theta_deg, 3) + ", " + format_number(m.max_theta_deg, 3) + "] deg outside [" + format_number(limits.min_theta_deg, 3) + ", " + format_number(limits.max_theta_deg, 3) + "]";
}

}  // namespace

namespace {

// The options' bounds. Each start is an optimisation of `evaluations` criterion evaluations:
// bounded so that a typo cannot ask for days of work or gigabytes of starts.
void check_excite_options(const ExciteOptions& options) {
  if (options.harmonics < 1 || options.harmonics > 20) throw InputError("excite: --harmonics " + std::to_string(options.harmonics) + ": expected 1 to 20");
  if (!(options.period_s > 0) || !std::isfinite(options.period_s)) {
    throw InputError("excite: --period " + format_number(options.period_s) + ": expected a positive finite time [s]");
  }
  if (options.starts < 1 || options.starts > 10000) {
    throw InputError("excite: --starts " + std::to_string(options.starts) + ": expected 1 to 10000 random starts");
  }
  if (options.evaluations < 10 || options.evaluations > 1000000) {
    throw InputError("excite: --evaluations " + std::to_string(options.evaluations) + ": expected 10 to 1000000 per start");
  }
}

// The config's trajectory object for a Fourier series (schemas/config.schema.json, "fourier").
nlohmann::json fourier_json(const FourierCoefficients& series, int harmonics) {
  nlohmann::json trajectory = {{"type", "fourier"},
                               {"period", series.period_s},
                               {"harmonics", harmonics},
                               {"q0", vector_json(series.q0)}};
  for (const char* name : {"a", "b"}) {
    const Eigen::MatrixXd& m = std::string(name) == "a" ? series.a : series.b;
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (long l = 0; l < m.cols(); ++l) row.push_back(m(i, l));
      rows.push_back(row);
    }
    trajectory[name] = rows;
  }
  return trajectory;
}

}  // namespace

ExciteOutcome excite(const LoadedConfig& config, const ExciteOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  check_excite_options(options);
  const Parametrisation parametrisation(options.harmonics, options.period_s, config.scenario.initial.theta);
  ExciteOutcome outcome;

  // The starts: the config's own Fourier trajectory if it has this shape and starts at rest at
  // the initial pose, then random coefficients (seeded), small enough to stay near the pose.
  std::vector<std::vector<double>> starts;
  // Before: the config's own desired motion over its duration (whatever its type).
  const double duration = config.scenario.duration_s;
  const int before_samples = static_cast<int>(std::ceil(kCheckFactor * options.samples_per_period * duration / options.period_s));
  outcome.before = measure_trajectory(config, *config.scenario.trajectory, duration, std::max(before_samples, 2));
  if (const std::optional<FourierCoefficients> own = config_fourier(config)) {
    const bool same_shape = own->a.cols() == options.harmonics && std::abs(own->period_s - options.period_s) < 1e-12;
    if (same_shape) {
      const std::vector<double> x = parametrisation.variables(*own);
      const FourierCoefficients implied = parametrisation.coefficients(x.data());
      if ((implied.a - own->a).norm() < 1e-9 && (implied.q0 - own->q0).norm() < 1e-9) starts.push_back(x);
    }
  }
  const bool has_own_start = !starts.empty();
  std::mt19937_64 random(options.seed);
  for (int s = 0; s < options.starts; ++s) {
    std::vector<double> x(static_cast<std::size_t>(parametrisation.size()));
    // Each harmonic's speed amplitude a fraction of the speed limit.
    std::uniform_real_distribution<double> coefficient(-1.0, 1.0);
    const double scale = 0.3 * config.excitation.max_joint_speed / std::sqrt(static_cast<double>(options.harmonics));
    for (double& v : x) v = scale * coefficient(random);
    starts.push_back(std::move(x));
  }

  Problem problem{&config, &parametrisation, &options, split_directions(config), {}, {}};
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> finals;
  ExcitationMeasures best_infeasible;
  double least_violation = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < starts.size(); ++s) {
    std::vector<double> x = starts[s];
    nlopt_opt optimiser = nlopt_create(NLOPT_LN_COBYLA, static_cast<unsigned>(x.size()));
    nlopt_set_min_objective(optimiser, objective, &problem);
    const std::vector<double> tolerances(kConstraints, 1e-8);
    nlopt_add_inequality_mconstraint(optimiser, kConstraints, constraints, &problem, tolerances.data());
    nlopt_set_maxeval(optimiser, options.evaluations);
    nlopt_set_xtol_rel(optimiser, 1e-7);
    std::vector<double> step(x.size(), 0.1 * config.excitation.max_joint_speed / options.harmonics);
    nlopt_set_initial_step(optimiser, step.data());
    double value = 0;
    const nlopt_result status = nlopt_optimize(optimiser, x.data(), &value);
    nlopt_destroy(optimiser);
    if (status < 0 && status != NLOPT_ROUNDOFF_LIMITED) {
      if (options.progress) options.progress(static_cast<int>(s) + 1, static_cast<int>(starts.size()), best);
      continue;
    }
    const FourierCoefficients candidate = parametrisation.coefficients(x.data());
    // Judged between the optimiser's samples too: 10 times as many, within 1 % of each limit.
    const ExcitationMeasures measures = measure_fourier(config, problem.directions, candidate, kCheckFactor * options.samples_per_period);
    if (measures.within(config.excitation, kCheckTolerance)) {
      const double criterion = criterion_of(measures, options.criterion);
      ++outcome.feasible_starts;
      finals.push_back(criterion);
      if (criterion < best) {
        best = criterion;
        outcome.best = candidate;
        outcome.after = measures;
        outcome.from_config = has_own_start && s == 0;
      }
    } else {
      double violation = 0;
      std::vector<double> c(kConstraints);
      constraints(kConstraints, c.data(), 0, x.data(), nullptr, &problem);
      for (double v : c) violation = std::max(violation, v);
      if (violation < least_violation) {
        least_violation = violation;
        best_infeasible = measures;
      }
    }
    if (options.progress) {
      const double shown = std::isfinite(best) ? shown_criterion(best, options.criterion) : std::numeric_limits<double>::quiet_NaN();
      options.progress(static_cast<int>(s) + 1, static_cast<int>(starts.size()), shown);
    }
  }
  outcome.starts = static_cast<int>(starts.size());
  if (outcome.feasible_starts == 0) {
    throw InputError(config.source + ": excite: no start met the excitation limits; the closest: " +
                     binding_limit(best_infeasible, config.excitation) + " (raise that limit, or try more --starts)");
  }
  for (double criterion : finals) {
    if (criterion - best <= 0.01) ++outcome.starts_at_best;  // log cond within 1 %, or det within 1 %
  }

  // The config with the new trajectory, starting where it did.
  outcome.config = config.resolved;
  outcome.config["trajectory"] = fourier_json(outcome.best, options.harmonics);
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return outcome;
}

}  // namespace delta
