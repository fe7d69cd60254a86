// delta-sim workspace: the map's quantities at three asymmetric points against independent
// computations (finite differences of forward kinematics for J, the kinetic energy for Λ, the
// force ball by its boundary), and the map's files.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/config.hpp"
#include "delta/csv.hpp"
#include "delta/dynamics.hpp"
#include "delta/kinematics.hpp"
#include "delta/workspace.hpp"

namespace delta {
namespace {

using namespace delta::test;

const std::vector<Eigen::Vector3d> kPoints = {{0.19, 0.03, -0.05}, {0.22, -0.06, 0.02}, {0.17, 0.05, 0.07}};

// The k-th of n directions spread evenly over the unit sphere (a golden-angle spiral).
Eigen::Vector3d sphere_direction(int k, int n) {
  const double u = 2.0 * k / n - 1, phi = 2.399963 * k;
  return {std::sqrt(1 - u * u) * std::cos(phi), std::sqrt(1 - u * u) * std::sin(phi), u};
}

LoadedConfig config_with_limits() {
  return load_config(kPaper, {"plant.actuator.torque_limit=[2, 1.5, 2.5]", "plant.actuator.rotor_inertia=1e-4",
                              "sensors.encoder_counts_per_rev=16384"});
}

TEST(Workspace, TheJacobianAndItsConditionMatchFiniteDifferencesOfForwardKinematics) {
  const LoadedConfig config = config_with_limits();
  const Geometry& geometry = config.scenario.plant.model.geometry;
  for (const Eigen::Vector3d& position : kPoints) {
    const WorkspacePoint p = workspace_point(config, position);
    ASSERT_TRUE(p.reachable);
    EXPECT_LT((forward_kinematics(geometry, p.theta) - position).norm(), 1e-12);
    Eigen::Matrix3d j;
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d plus = p.theta, minus = p.theta;
      plus[i] += h;
      minus[i] -= h;
      j.col(i) = (forward_kinematics(geometry, plus) - forward_kinematics(geometry, minus)) / (2 * h);
    }
    const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3d>(j).singularValues();
    EXPECT_NEAR(p.jacobian_condition, sigma[0] / sigma[2], 1e-6 * p.jacobian_condition);
    EXPECT_NEAR(p.position_resolution, sigma[0] * 2 * M_PI / 16384, 1e-9 * p.position_resolution);
  }
}

TEST(Workspace, TheApparentMassIsTheKineticEnergyOfAHandleVelocity) {
  const LoadedConfig config = config_with_limits();
  const Plant& plant = config.scenario.plant;
  for (const Eigen::Vector3d& position : kPoints) {
    const WorkspacePoint p = workspace_point(config, position);
    const ChainState at_rest = evaluate_chain(plant.model.geometry, p.theta);
    // For a handle velocity v, θ̇ = J⁻¹ v and T = ½ vᵀ Λ v: the extreme eigenvalues bound 2T/|v|².
    double lowest = 1e9, highest = 0;
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector3d v = sphere_direction(k, 2000);
      const Eigen::Vector3d dtheta = at_rest.jacobian.inverse() * v;
      const ChainState moving = evaluate_chain(plant.model.geometry, p.theta, dtheta);
      const double energy = kinetic_energy(plant.model, moving) + 0.5 * dtheta.dot(plant.actuator.rotor_inertia.cwiseProduct(dtheta));
      lowest = std::min(lowest, 2 * energy);
      highest = std::max(highest, 2 * energy);
    }
    EXPECT_GE(lowest, p.apparent_mass_min * (1 - 1e-9));
    EXPECT_LE(highest, p.apparent_mass_max * (1 + 1e-9));
    EXPECT_NEAR(lowest, p.apparent_mass_min, 0.02 * p.apparent_mass_min);  // the spiral comes close
    EXPECT_NEAR(highest, p.apparent_mass_max, 0.02 * p.apparent_mass_max);
  }
}

TEST(Workspace, EveryForceOfTheIsotropicRadiusIsHeldAndALargerOneIsNot) {
  const LoadedConfig config = config_with_limits();
  const Plant& plant = config.scenario.plant;
  for (const Eigen::Vector3d& position : kPoints) {
    const WorkspacePoint p = workspace_point(config, position);
    const ChainState chain = evaluate_chain(plant.model.geometry, p.theta);
    EXPECT_LT((p.gravity_torque - gravity_torque(plant.model, chain)).norm(), 1e-15);
    double worst = 0;  // the largest torque use over forces of the radius, as a fraction of the limit
    for (int k = 0; k < 20000; ++k) {
      const Eigen::Vector3d torque = chain.jacobian.transpose() * (p.isotropic_force * sphere_direction(k, 20000));
      worst = std::max(worst, torque.cwiseQuotient(plant.actuator.torque_limit).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, 1 + 1e-9);  // every direction is held
    EXPECT_GT(worst, 0.999);     // and one direction needs the whole budget: 0.1 % more is not held
    EXPECT_LE(p.isotropic_force_with_gravity, p.isotropic_force);
  }
}

TEST(Workspace, TheMapWritesOneRowPerPointAndASummary) {
  const fs::path dir = scratch("workspace_map");
  const Result none = run("workspace " + kPaper + " --grid 5 --out " + (dir / "none").string(), dir);
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("plant.actuator.torque_limit is not set"), std::string::npos) << none.err;
  const Result r = run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --grid 12 --slice x=0.2 --force 5 --out " +
                           (dir / "map").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "map/workspace-summary.json"));
  EXPECT_EQ(summary["points"], 144);
  EXPECT_GT(summary["reachable_points"].get<long>(), 0);
  EXPECT_LE(summary["area_above_threshold_m2"].get<double>(), summary["reachable_area_m2"].get<double>());
  // Unreachable points say so (reachable 0) and carry "nan" in the other columns.
  const CsvRecords records = read_csv_records(dir / "map/workspace.csv");
  ASSERT_EQ(records.rows.size(), 144u);
  const int x = records.find("x"), reachable = records.find("reachable"), force = records.find("isotropic_force_N");
  long reached = 0;
  for (const std::vector<std::string>& row : records.rows) {
    EXPECT_NEAR(std::stod(row[static_cast<std::size_t>(x)]), 0.2, 1e-8);
    const bool is_reachable = row[static_cast<std::size_t>(reachable)] == "1";
    reached += is_reachable;
    EXPECT_EQ(row[static_cast<std::size_t>(force)] == "nan", !is_reachable);
  }
  EXPECT_EQ(reached, summary["reachable_points"].get<long>());
}

}  // namespace
}  // namespace delta
