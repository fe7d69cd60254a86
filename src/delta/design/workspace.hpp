#pragma once
// `delta-sim workspace`: what a haptic-device designer asks of a geometry, at every point of a grid
// over the workspace (docs/workspace.md): reachability and singularity margins, the Jacobian's
// conditioning, the force the motors can hold in every direction, the mass the hand feels, the
// position resolution and the static gravity torques. SI units, world frame W.
#include <filesystem>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"

namespace delta {

/// One point of the map. Unreachable (or singular) points have reachable = false and the rest NaN.
struct WorkspacePoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m], W
  bool reachable = false;
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();     // IK [rad]
  double parallel_margin = 0;     // |det Â|/L³ (0 at a parallel singularity)
  double serial_margin = 0;       // min_i |(C_i − B_i)·d_i'|/L (0 at a serial singularity)
  double jacobian_condition = 0;  // σ_max/σ_min of J = ∂P/∂θ
  double isotropic_force = 0;     // [N] radius of the ball of handle forces the motors hold: min_i τ_max,i/‖J e_i‖
  double isotropic_force_with_gravity = 0;  // [N] the same, each motor's budget less its gravity torque
  double apparent_mass_min = 0, apparent_mass_max = 0;  // [kg] eigenvalues of Λ = J⁻ᵀ M J⁻¹ (rigid model + rotors)
  double undetected_motion = 0;   // [m] the largest handle motion that changes no encoder count:
                                  // q max over s in {±1}³ of ‖J s‖, q = 2π/counts (NaN without an encoder)
  Eigen::Vector3d gravity_torque = Eigen::Vector3d::Zero();  // [N·m] motor torques that hold the pose
};

/// The map's quantities at one position.
WorkspacePoint workspace_point(const LoadedConfig& config, const Eigen::Vector3d& position);

struct WorkspaceRequest {
  int grid = 21;                              // points per axis
  std::optional<double> step_m;               // instead of `grid`: the spacing [m], the same on every axis
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds;  // the box [m], W; default: the reach
  std::optional<std::pair<int, double>> slice;  // axis (0 x, 1 y, 2 z) held at a value [m]
  std::optional<double> force_threshold;      // [N]: the summary's volume where the isotropic force reaches it
  double min_theta_deg = -90, max_theta_deg = 120;  // the joints' range: a pose outside is out of reach
  int jobs = 0;                               // threads; 0: one per core
};

struct WorkspaceOutcome {
  Eigen::Vector3d low, high;  // the grid's bounds [m]
  long points = 0, reachable = 0;
  nlohmann::json summary;
  std::filesystem::path csv_file, summary_file;
  double wall_time_s = 0;
};

/// The box the arms reach: forward kinematics over a joint grid (θ_i over [min, max] degrees, in
/// steps of at most 10°).
std::pair<Eigen::Vector3d, Eigen::Vector3d> reach_bounds(const LoadedConfig& config, double min_theta_deg = -90,
                                                         double max_theta_deg = 120);

/// Maps the grid into `out`/workspace.csv and `out`/workspace-summary.json, with `request.jobs`
/// threads. The summary's inscribed_sphere (inscribed_disc in a slice) is the largest ball
/// centred on a grid point with no grid point inside that is out of reach (or, with a force
/// threshold, below it), nor the grid's edge. InputError when the config has no torque limit
/// (plant.actuator.torque_limit), which the force columns need.
WorkspaceOutcome map_workspace(const LoadedConfig& config, const WorkspaceRequest& request, const std::filesystem::path& out);

}  // namespace delta
