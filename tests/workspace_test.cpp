// delta-sim workspace: the map's quantities at three asymmetric points against independent
// computations (finite differences of forward kinematics for J, the kinetic energy for Λ, the
// force ball by its boundary), and the map's files.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/io/csv.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/design/workspace.hpp"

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
    // The largest motion no encoder count sees, by forward kinematics over the count cell: the
    // farthest pair of the cell's corners (exact kinematics, not the Jacobian).
    const double q = 2 * M_PI / 16384;
    double farthest = 0;
    for (int a = 0; a < 8; ++a) {
      for (int b = 0; b < 8; ++b) {
        auto corner = [&](int k) -> Eigen::Vector3d {
          return p.theta + 0.5 * q * Eigen::Vector3d((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
        };
        farthest = std::max(farthest, (forward_kinematics(geometry, corner(a)) - forward_kinematics(geometry, corner(b))).norm());
      }
    }
    EXPECT_NEAR(p.undetected_motion, farthest, 1e-3 * farthest);
    // Between the mean over the corners, sqrt(trace JᵀJ) q >= sigma_max q, and sqrt(3) sigma_max q.
    EXPECT_GE(p.undetected_motion, sigma.norm() * q * (1 - 1e-9));
    EXPECT_LE(p.undetected_motion, std::sqrt(3.0) * sigma[0] * q * (1 + 1e-9));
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
  // Unreachable points say so (reachable 0) and leave the other columns empty.
  const CsvRecords records = read_csv_records(dir / "map/workspace.csv");
  ASSERT_EQ(records.rows.size(), 144u);
  const int x = records.find("x"), reachable = records.find("reachable"), force = records.find("isotropic_force_N");
  long reached = 0;
  for (const std::vector<std::string>& row : records.rows) {
    EXPECT_NEAR(std::stod(row[static_cast<std::size_t>(x)]), 0.2, 1e-8);
    const bool is_reachable = row[static_cast<std::size_t>(reachable)] == "1";
    reached += is_reachable;
    EXPECT_EQ(row[static_cast<std::size_t>(force)].empty(), !is_reachable);
  }
  EXPECT_EQ(reached, summary["reachable_points"].get<long>());
}


TEST(Workspace, TheJointRangeTrimsTheMapAndThreadsChangeNothing) {
  const fs::path dir = scratch("workspace_range");
  const std::string base = "workspace " + kPaper + " --set plant.actuator.torque_limit=2 --grid 14 ";
  ASSERT_EQ(run(base + "--jobs 1 --out " + (dir / "one").string() + " -q", dir).exit_code, 0);
  ASSERT_EQ(run(base + "--jobs 2 --out " + (dir / "two").string() + " -q", dir).exit_code, 0);
  EXPECT_EQ(slurp(dir / "one/workspace.csv"), slurp(dir / "two/workspace.csv"));
  // The range is in force: every reachable pose of the narrow map has its joints inside it, and
  // the wide map reaches more.
  ASSERT_EQ(run(base + "--joint-range -30,60 --out " + (dir / "narrow").string() + " -q", dir).exit_code, 0);
  const CsvRecords narrow = read_csv_records(dir / "narrow/workspace.csv");
  const int reachable = narrow.find("reachable");
  long reached = 0;
  for (const std::vector<std::string>& row : narrow.rows) {
    if (row[static_cast<std::size_t>(reachable)] != "1") continue;
    ++reached;
    for (const char* joint : {"theta1", "theta2", "theta3"}) {
      const double theta = std::stod(row[static_cast<std::size_t>(narrow.find(joint))]) / kDegree;
      EXPECT_GE(theta, -30.0);
      EXPECT_LE(theta, 60.0);
    }
  }
  const nlohmann::json wide = nlohmann::json::parse(slurp(dir / "one/workspace-summary.json"));
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "narrow/workspace-summary.json"));
  EXPECT_EQ(summary["reachable_points"].get<long>(), reached);
  EXPECT_GT(reached, 0);
  EXPECT_LT(summary["reachable_volume_m3"].get<double>(), wide["reachable_volume_m3"].get<double>());
  EXPECT_EQ(summary["joint_range_deg"], nlohmann::json({-30.0, 60.0}));
  const Result bad = run(base + "--joint-range 60,-30 --out " + (dir / "bad").string(), dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--joint-range 60,-30: expected MIN,MAX in degrees"), std::string::npos) << bad.err;
}

TEST(Workspace, TheInscribedDiscHoldsOnlyQualifyingPointsAndTouchesOneThatIsNot) {
  // Checked against the map's own rows by brute force: no grid point closer to the centre than the
  // radius is out of reach or below the threshold, and one at the radius is (or the grid ends there).
  const fs::path dir = scratch("workspace_inscribed");
  ASSERT_EQ(run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --grid 41 --slice x=0.2 --joint-range -45,90 "
                "--force 12 --out " + (dir / "map").string() + " -q", dir).exit_code, 0);
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "map/workspace-summary.json"));
  ASSERT_TRUE(summary["inscribed_disc"].is_object()) << summary.dump(1);
  const Eigen::Vector3d centre(summary["inscribed_disc"]["center_m"][0].get<double>(), summary["inscribed_disc"]["center_m"][1].get<double>(),
                               summary["inscribed_disc"]["center_m"][2].get<double>());
  const double radius = summary["inscribed_disc"]["radius_m"].get<double>();
  const CsvRecords map = read_csv_records(dir / "map/workspace.csv");
  double nearest = std::numeric_limits<double>::infinity();
  for (const std::vector<std::string>& row : map.rows) {
    const Eigen::Vector3d p(std::stod(row[0]), std::stod(row[1]), std::stod(row[2]));
    const bool qualifies = row[3] == "1" && std::stod(row[static_cast<std::size_t>(map.find("isotropic_force_N"))]) >= 12.0;
    if (!qualifies) nearest = std::min(nearest, (p - centre).norm());
  }
  // The grid's edge: one step beyond the outermost points.
  const nlohmann::json& grid = summary["grid"];
  for (int axis = 1; axis < 3; ++axis) {
    const double step = grid["step_m"][axis].get<double>();
    nearest = std::min({nearest, centre[axis] - (grid["low_m"][axis].get<double>() - step),
                        grid["high_m"][axis].get<double>() + step - centre[axis]});
  }
  EXPECT_NEAR(radius, nearest, 1e-7);  // the CSV holds 8 significant digits
  EXPECT_GT(radius, 0.05);
}

TEST(Workspace, PlotDrawsTheMapsPlaneAsHeatMaps) {
  const fs::path dir = scratch("workspace_plot");
  ASSERT_EQ(run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --grid 9 --out " + (dir / "map").string() + " -q", dir).exit_code, 0);
  const Result r = run("plot " + (dir / "map/workspace.csv").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "") << "gnuplot warned: the script has a mistake";
  EXPECT_NE(r.out.find("1 figure of a workspace map"), std::string::npos) << r.out;
  const std::string image = slurp(dir / "map/workspace-x-slice.png");
  EXPECT_EQ(image.substr(1, 3), "PNG");
  EXPECT_GT(image.size(), 15000u);
}

TEST(Workspace, AStepAndABoxGiveTheGridAsked) {
  const fs::path dir = scratch("workspace_step");
  const Result r = run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --low 0.15,-0.05,-0.05 --high 0.25,0.05,0.052 "
                       "--step 0.01 --out " + (dir / "map").string() + " -q", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir / "map/workspace-summary.json"));
  EXPECT_EQ(summary["grid"]["points"], nlohmann::json({11, 11, 11}));  // z: 0.052 ends at -0.05 + 10 * 0.01
  for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(summary["grid"]["step_m"][axis].get<double>(), 0.01, 1e-15);
  EXPECT_NEAR(summary["grid"]["high_m"][2].get<double>(), 0.05, 1e-15);
  EXPECT_EQ(summary["points"], 1331);
  EXPECT_EQ(summary["reachable_points"], 1331);  // all of this box is in reach
  const Result both = run("workspace " + kPaper + " --grid 5 --step 0.01 --out " + (dir / "both").string(), dir);
  EXPECT_EQ(both.exit_code, 2);
  const Result alone = run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --low 0,0,0 --out " + (dir / "alone").string(), dir);
  EXPECT_EQ(alone.exit_code, 2);
  EXPECT_NE(alone.err.find("--low and --high go together"), std::string::npos) << alone.err;
  const Result fine = run("workspace " + kPaper + " --set plant.actuator.torque_limit=2 --step 1e-5 --out " + (dir / "fine").string(), dir);
  EXPECT_EQ(fine.exit_code, 2);
  EXPECT_NE(fine.err.find("--step 1e-05: expected a positive spacing [m] that gives at most 1000 points per axis"), std::string::npos) << fine.err;
}

}  // namespace
}  // namespace delta
