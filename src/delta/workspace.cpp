#include "delta/workspace.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "delta/csv.hpp"
#include "delta/dynamics.hpp"
#include "delta/errors.hpp"
#include "delta/json_reader.hpp"
#include "delta/kinematics.hpp"
#include "delta/output_files.hpp"

namespace delta {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<std::string>& workspace_columns() {
  static const std::vector<std::string> columns = {
      "x", "y", "z", "reachable", "theta1", "theta2", "theta3", "parallel_margin", "serial_margin",
      "jacobian_condition", "isotropic_force_N", "isotropic_force_with_gravity_N", "apparent_mass_min_kg",
      "apparent_mass_max_kg", "position_resolution_m", "gravity_torque_Nm1", "gravity_torque_Nm2", "gravity_torque_Nm3"};
  return columns;
}

}  // namespace

WorkspacePoint workspace_point(const LoadedConfig& config, const Eigen::Vector3d& position) {
  const Plant& plant = config.scenario.plant;
  const Geometry& geometry = plant.model.geometry;
  WorkspacePoint p;
  p.position = position;
  ChainState chain;
  try {
    p.theta = inverse_kinematics(geometry, position);
    chain = evaluate_chain(geometry, p.theta);
  } catch (const KinematicError&) {
    p.theta.setConstant(kNaN);
    for (double* v : {&p.parallel_margin, &p.serial_margin, &p.jacobian_condition, &p.isotropic_force,
                      &p.isotropic_force_with_gravity, &p.apparent_mass_min, &p.apparent_mass_max, &p.position_resolution}) {
      *v = kNaN;
    }
    p.gravity_torque.setConstant(kNaN);
    return p;
  }
  p.reachable = true;
  p.parallel_margin = chain.parallel_measure;
  p.serial_margin = chain.serial_measure;
  const Eigen::Matrix3d& j = chain.jacobian;  // Ṗ = J θ̇
  const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3d>(j).singularValues();
  p.jacobian_condition = sigma[0] / sigma[2];
  // τ = Jᵀ F: motor i carries J e_i · F, at most ‖J e_i‖ |F|.
  p.gravity_torque = gravity_torque(plant.model, chain);
  const Eigen::Vector3d& limit = plant.actuator.torque_limit;
  p.isotropic_force = std::numeric_limits<double>::infinity();
  p.isotropic_force_with_gravity = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double reach = j.col(i).norm();
    p.isotropic_force = std::min(p.isotropic_force, limit[i] / reach);
    p.isotropic_force_with_gravity =
        std::min(p.isotropic_force_with_gravity, std::max(limit[i] - std::abs(p.gravity_torque[i]), 0.0) / reach);
  }
  // Λ = J⁻ᵀ M J⁻¹: T = ½ θ̇ᵀ M θ̇ = ½ Ṗᵀ Λ Ṗ.
  const Eigen::Matrix3d m = mass_matrix(plant.model, chain) + plant.actuator.rotor_inertia.asDiagonal().toDenseMatrix();
  const Eigen::Matrix3d j_inverse = j.inverse();
  const Eigen::Matrix3d lambda = j_inverse.transpose() * m * j_inverse;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 * (lambda + lambda.transpose()));
  p.apparent_mass_min = eigen.eigenvalues()[0];
  p.apparent_mass_max = eigen.eigenvalues()[2];
  const long counts = config.scenario.sensors.encoder_counts_per_rev;
  p.position_resolution = counts > 0 ? sigma[0] * 2.0 * std::numbers::pi / static_cast<double>(counts) : kNaN;
  return p;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> reach_bounds(const LoadedConfig& config) {
  const Geometry& geometry = config.scenario.plant.model.geometry;
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  constexpr int kSteps = 22;  // -90° to 120° by 10°
  for (int a = 0; a < kSteps; ++a) {
    for (int b = 0; b < kSteps; ++b) {
      for (int c = 0; c < kSteps; ++c) {
        const Eigen::Vector3d theta = Eigen::Vector3d(a, b, c) * (10.0 * kDegree) - Eigen::Vector3d::Constant(90.0 * kDegree);
        try {
          const Eigen::Vector3d p = evaluate_chain(geometry, theta).position;
          low = low.cwiseMin(p);
          high = high.cwiseMax(p);
        } catch (const KinematicError&) {
        }
      }
    }
  }
  if (!(low.array() < high.array()).all()) throw InputError(config.source + ": workspace: no joint angles reach a pose");
  return {low, high};
}

WorkspaceOutcome map_workspace(const LoadedConfig& config, const WorkspaceRequest& request, const std::filesystem::path& out) {
  const auto start = std::chrono::steady_clock::now();
  if (!config.scenario.plant.actuator.torque_limit.allFinite()) {
    throw InputError(config.source + ": workspace: plant.actuator.torque_limit is not set; the force columns need the motors' "
                     "torque limits [N*m] (e.g. --set plant.actuator.torque_limit=2)");
  }
  if (request.grid < 2 || request.grid > 1000) throw InputError("workspace: --grid " + std::to_string(request.grid) + ": expected 2 to 1000");
  WorkspaceOutcome outcome;
  std::tie(outcome.low, outcome.high) = reach_bounds(config);
  Eigen::Vector3i counts = Eigen::Vector3i::Constant(request.grid);
  if (request.slice) {
    const auto [axis, value] = *request.slice;
    outcome.low[axis] = outcome.high[axis] = value;
    counts[axis] = 1;
  }
  const Eigen::Vector3d step = (outcome.high - outcome.low).cwiseQuotient((counts.array() - 1).max(1).cast<double>().matrix());
  std::filesystem::create_directories(out);
  outcome.csv_file = out / "workspace.csv";
  outcome.summary_file = out / "workspace-summary.json";
  const std::filesystem::path staging = out / ".workspace.csv.tmp";
  std::filesystem::remove(staging);
  CsvWriter writer(staging, workspace_columns(), outcome.csv_file.string(), CsvFormat{8, false});
  double cell = 1;
  for (int axis = 0; axis < 3; ++axis) cell *= counts[axis] > 1 ? step[axis] : 1.0;
  long strong = 0;
  nlohmann::json extremes = nlohmann::json::object();
  std::vector<double> low_values(workspace_columns().size(), std::numeric_limits<double>::infinity());
  std::vector<double> high_values(workspace_columns().size(), -std::numeric_limits<double>::infinity());
  std::vector<double> row(workspace_columns().size());
  for (int i = 0; i < counts[0]; ++i) {
    for (int j = 0; j < counts[1]; ++j) {
      for (int k = 0; k < counts[2]; ++k) {
        const Eigen::Vector3d position = outcome.low + Eigen::Vector3d(i, j, k).cwiseProduct(step);
        const WorkspacePoint p = workspace_point(config, position);
        row = {p.position.x(), p.position.y(), p.position.z(), p.reachable ? 1.0 : 0.0, p.theta[0], p.theta[1], p.theta[2],
               p.parallel_margin, p.serial_margin, p.jacobian_condition, p.isotropic_force, p.isotropic_force_with_gravity,
               p.apparent_mass_min, p.apparent_mass_max, p.position_resolution, p.gravity_torque[0], p.gravity_torque[1],
               p.gravity_torque[2]};
        writer.write_row(row.data(), row.size());
        ++outcome.points;
        if (!p.reachable) continue;
        ++outcome.reachable;
        if (request.force_threshold && p.isotropic_force >= *request.force_threshold) ++strong;
        for (std::size_t c = 0; c < row.size(); ++c) {
          if (std::isnan(row[c])) continue;
          low_values[c] = std::min(low_values[c], row[c]);
          high_values[c] = std::max(high_values[c], row[c]);
        }
      }
    }
  }
  writer.close();
  std::filesystem::rename(staging, outcome.csv_file);
  for (std::size_t c = 4; c < row.size(); ++c) {
    if (std::isfinite(low_values[c])) extremes[workspace_columns()[c]] = {low_values[c], high_values[c]};
  }
  nlohmann::json& s = outcome.summary;
  s["config_file"] = config.source;
  s["grid"] = {{"low_m", vector_json(outcome.low)}, {"high_m", vector_json(outcome.high)},
               {"points", {counts[0], counts[1], counts[2]}}, {"step_m", vector_json(step)}};
  s["points"] = outcome.points;
  s["reachable_points"] = outcome.reachable;
  s[request.slice ? "reachable_area_m2" : "reachable_volume_m3"] = static_cast<double>(outcome.reachable) * cell;
  if (request.force_threshold) {
    s["force_threshold_N"] = *request.force_threshold;
    s[request.slice ? "area_above_threshold_m2" : "volume_above_threshold_m3"] = static_cast<double>(strong) * cell;
  }
  s["extremes"] = extremes;
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  s["wall_time_s"] = outcome.wall_time_s;
  write_file_atomically(outcome.summary_file, s.dump(2) + "\n");
  return outcome;
}

}  // namespace delta
