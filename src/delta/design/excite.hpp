#pragma once
// `delta-sim excite`: an excitation trajectory designed for identification (docs/identification.md,
// "Designing the excitation"). The joint-space Fourier series of docs/model.md §3,
//   θ_i(t) = q0_i + Σ_l [a_il/(lω) sin(lωt) − b_il/(lω) cos(lωt)],
// starting at rest at the config's initial pose (Σ_l a_il = 0, q0 = θ(0) + Σ_l b_il/(lω)), with
// coefficients that minimise the column-scaled condition number of the lumped regressor over a
// period (or maximise the log-determinant of its information matrix: D-optimal), subject to limits
// on joint speed, the controller model's torque, the Jacobian's condition number (away from
// serial and parallel singularities) and the joint range. NLopt's COBYLA from several seeded
// starts (and from the config's own Fourier trajectory, if it has one of the same shape).
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"
#include "delta/sim/trajectory.hpp"

namespace delta {

enum class ExcitationCriterion {
  condition,        // min the column-scaled condition number of the lumped regressor
  log_determinant,  // max log det of the information matrix (D-optimal)
  split,            // min the product of the three split estimates' variances (joint, inertial, gravity)
};

struct ExciteOptions {
  int harmonics = 5;
  double period_s = 4.0;
  ExcitationCriterion criterion = ExcitationCriterion::condition;
  std::uint64_t seed = 1;
  int starts = 8;             // random starts (the config's own trajectory is one more, if usable)
  int evaluations = 2000;     // per start
  int samples_per_period = 100;  // where the criterion and the limits are evaluated
  /// Called after each start: (starts done, starts in all, best criterion so far or NaN).
  std::function<void(int, int, double)> progress;
};

/// A Fourier excitation: q0 [rad], a and b (3 × harmonics) [rad/s], period [s].
struct FourierCoefficients {
  double period_s = 4.0;
  Eigen::Vector3d q0 = Eigen::Vector3d::Zero();
  Eigen::MatrixXd a, b;
};

/// What an excitation achieves, over one period sampled at samples_per_period points.
struct ExcitationMeasures {
  bool reachable = false;     // every sample reachable and not singular
  std::string problem;        // why not
  double condition = 0;       // column-scaled condition number of the lumped regressor (m_e..g_disk)
  double log_determinant = 0; // log det of the information matrix per sample, YᵀY/n, in SI units of π
  /// Standard deviations of the joint, inertial and gravity split estimates the motion gives,
  /// per unit of white torque noise [N·m] and per √sample: σ_α = split_std · σ_τ / √n.
  Eigen::Vector3d split_std = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  double max_joint_speed = 0; // [rad/s]
  double max_torque = 0;      // of the controller's model [N·m]
  double max_jacobian_condition = 0;
  double min_theta_deg = 0, max_theta_deg = 0;
  /// Every limit of `limits` met, to a relative `tolerance` (of the joint range for angles).
  bool within(const ExcitationLimits& limits, double tolerance = 0) const;
};

/// One line: the criterion and how close to each limit the motion goes.
std::string describe_excitation(const ExcitationMeasures& m);

ExcitationMeasures measure_excitation(const LoadedConfig& config, const FourierCoefficients& fourier, int samples_per_period);
/// The same for any desired motion over [0, duration) (its joint angles, rates and accelerations).
ExcitationMeasures measure_trajectory(const LoadedConfig& config, const Trajectory& trajectory, double duration_s, int samples);

/// The config's trajectory as Fourier coefficients, if it is a Fourier series.
std::optional<FourierCoefficients> config_fourier(const LoadedConfig& config);

struct ExciteOutcome {
  std::optional<ExcitationMeasures> before;  // the config's own desired motion over its duration
  ExcitationMeasures after;  // before and after: measured at 10 times samples_per_period
  FourierCoefficients best;
  int starts = 0;             // starts run
  int feasible_starts = 0;    // that ended within the limits
  int starts_at_best = 0;     // that ended within 1 % of the best criterion
  bool from_config = false;   // the best came from the config's own trajectory
  double wall_time_s = 0;
  nlohmann::json config;      // the input config with the new trajectory: `run` takes it as it is
};

/// Designs the excitation. InputError when no start meets the limits (saying which limit binds).
ExciteOutcome excite(const LoadedConfig& config, const ExciteOptions& options);

}  // namespace delta
