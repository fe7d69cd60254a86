// The virtual wall and the hand (docs/haptics.md): the static contact against the force balance,
// the device's damping at the handle against finite differences of inverse kinematics, the
// passivity condition's numbers, and where the simulated contact stops being passive against
// Colgate and Schenkel's line.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "delta/config.hpp"
#include "delta/haptics.hpp"
#include "delta/kinematics.hpp"
#include "delta/simulation.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using namespace delta::test;

const std::filesystem::path kWall = kSourceDir / "data" / "wall.json";

TEST(VirtualWall, AtRestInContactTheHandBalancesTheWallAndTheSpringsShareThePush) {
  // With the controller's gravity model exact (rigid, like the plant), the handle at rest obeys
  // Jᵀ (f n + F_h) = 0: the hand's force is the wall's, reversed. The two springs in series share
  // the hand's reference depth: d = k_h d_ref / (K + k_h).
  // The hold lasts 3 s, so that the impact's ringing (the hand's spring on the handle's and the
  // hand's mass, damping ratio ~0.2) has died out.
  const LoadedConfig config = load_config(kWall, {"controller.model={\"type\": \"rigid\"}", "controller.wall.damping=0.5",
                                                  "controller.wall.stiffness=800", "trajectory.durations=[0.6, 3, 0.6]",
                                                  "duration=4.5"});
  RecordingSink sink;
  const RunOutcome outcome = simulate(config.scenario, &sink);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  const LogRow& row = sink.rows.at(3500);  // t = 3.5 s: 2.8 s into the hold at 25 mm
  ASSERT_NEAR(row.t, 3.5, 1e-12);
  const VirtualWall& wall = config.scenario.controller.wall;
  const Hand& hand = *config.scenario.plant.hand;
  const double force = row.contact.wall_force, depth = row.contact.penetration;
  EXPECT_NEAR(force, wall.stiffness_N_per_m * depth, 1e-3 * force);
  EXPECT_LT((row.contact.hand_force + force * wall.normal).norm(), 1e-3 * force);
  const double reference_depth = (wall.point - row.position_d).dot(wall.normal);
  EXPECT_NEAR(depth, hand.stiffness_N_per_m * reference_depth / (wall.stiffness_N_per_m + hand.stiffness_N_per_m),
              1e-3 * depth);
  EXPECT_TRUE(outcome.contact.passive());
  EXPECT_TRUE(outcome.contact.stable());
  EXPECT_EQ(outcome.contact.contacts, 1);
}

TEST(VirtualWall, TheLogsContactColumnsAreTheWallsOwnFormula) {
  const LoadedConfig config = load_config(kWall, {"controller.wall.damping=0.3"});
  RecordingSink sink;
  ASSERT_TRUE(simulate(config.scenario, &sink).ok);
  const VirtualWall& wall = config.scenario.controller.wall;
  int inside = 0;
  for (std::size_t k = 1; k < sink.rows.size(); ++k) {
    const LogRow& row = sink.rows[k];
    const Eigen::Vector3d velocity = jacobian(config.scenario.plant.model.geometry, row.theta) * row.dtheta;
    const double depth = (wall.point - row.position).dot(wall.normal);
    EXPECT_NEAR(row.contact.penetration, depth, 1e-12);
    const double force = depth > 0 ? std::max(0.0, wall.stiffness_N_per_m * depth - wall.damping_Ns_per_m * velocity.dot(wall.normal)) : 0.0;
    EXPECT_NEAR(row.contact.wall_force, force, 1e-9);
    inside += depth > 0;
  }
  EXPECT_GT(inside, 1000);
}

TEST(VirtualWall, TheDampingAlongTheNormalIsThatOfAHandleFreeInTheOtherDirections) {
  const LoadedConfig config = load_config(kWall, {"plant.actuator.viscous_friction=[0.01, 0.02, 0.005]"});
  const Geometry& geometry = config.scenario.plant.model.geometry;
  const Eigen::Vector3d b = config.scenario.plant.actuator.viscous_friction;
  for (const Eigen::Vector3d& point : {Eigen::Vector3d(0.21, 0.0, 0.0), Eigen::Vector3d(0.19, 0.04, -0.03)}) {
    // The handle's damping matrix from finite differences of inverse kinematics: column k of J⁻¹.
    Eigen::Matrix3d inverse_jacobian;
    const double h = 1e-6;  // [m]
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
      inverse_jacobian.col(k) = (inverse_kinematics(geometry, point + h * e) - inverse_kinematics(geometry, point - h * e)) / (2 * h);
    }
    const Eigen::Matrix3d damping = inverse_jacobian.transpose() * b.asDiagonal() * inverse_jacobian;  // [N·s/m]
    for (const Eigen::Vector3d& direction : {Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0.3, -0.5, 0.8).normalized()}) {
      // Free in the directions orthogonal to n: minimise the power vᵀ B v over v with nᵀ v = 1,
      // solved as a constrained least-squares system [B n; nᵀ 0] [v; λ] = [0; 1]: b = vᵀ B v.
      Eigen::Matrix4d system = Eigen::Matrix4d::Zero();
      system.topLeftCorner<3, 3>() = damping;
      system.block<3, 1>(0, 3) = direction;
      system.block<1, 3>(3, 0) = direction.transpose();
      const Eigen::Vector4d solution = system.fullPivLu().solve(Eigen::Vector4d(0, 0, 0, 1));
      const Eigen::Vector3d velocity = solution.head<3>();
      const double expected = velocity.dot(damping * velocity);
      EXPECT_NEAR(handle_damping(geometry, config.scenario.plant.actuator, point, direction), expected, 1e-6 * expected)
          << "point " << point.transpose() << ", n " << direction.transpose();
      EXPECT_LE(expected, direction.dot(damping * direction) * (1 + 1e-9));  // never above nᵀ B n
    }
  }
}

TEST(VirtualWall, OffTheAxisTheReportedPassivityLimitIsABoundInSimulation) {
  // A wall at (0.21, 0, -0.12) m, n = -x, the shipped push moved to z = -0.12: there nᵀ B n
  // (1.249 N·s/m, limit 2498 N/m) overstates the damping a wall can count on, and a wall at 95 % of
  // that limit generates energy. The limit reported must hold: 95 % of it stays passive.
  const std::vector<std::string> off_axis{
      "controller.wall.point=[0.21, 0, -0.12]", "initial.position=[0.2, 0, -0.12]",
      "trajectory.points=[[0.2, 0, -0.12], [0.225, 0, -0.12], [0.225, 0, -0.12], [0.2, 0, -0.12]]"};
  const LoadedConfig config = load_config(kWall, off_axis);
  const VirtualWall& wall = config.scenario.controller.wall;
  const double b = handle_damping(config.scenario.plant.model.geometry, config.scenario.plant.actuator, wall.point, wall.normal);
  EXPECT_NEAR(b, 0.9248, 5e-4);
  const double limit = colgate_stiffness_limit(b, 0.0, 1e-3);
  std::vector<std::string> below = off_axis;
  below.push_back("controller.wall.stiffness=" + std::to_string(0.95 * limit));
  const RunOutcome outcome = simulate(load_config(kWall, below).scenario, nullptr);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  EXPECT_GT(outcome.contact.peak_penetration_m, 1e-3);  // the push reached into the wall
  EXPECT_LE(outcome.contact.energy_generated_J, 0.0) << "K = " << 0.95 * limit << " N/m generated energy";
}

TEST(VirtualWall, AHandleThatStartsInsideTheWallBringsItsSpringsEnergyWithIt) {
  // K = 2000 N/m, the handle 1.364 mm inside at t = 0, the hand's reference still at x = 0.225 m:
  // ½ K d0² = 1.8605e-3 J was in the spring before anything happened, and is not generated.
  const LoadedConfig config = load_config(kWall, {"controller.wall.stiffness=2000", "initial.position=[0.211364, 0, 0]",
                                                  "trajectory.points=[[0.225, 0, 0], [0.225, 0, 0]]",
                                                  "trajectory.durations=[1]", "trajectory.start_time=0"});
  const RunOutcome outcome = simulate(config.scenario, nullptr);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  const ContactMetrics& c = outcome.contact;
  const double d0 = 0.211364 - 0.21;
  EXPECT_NEAR(c.stored_at_start_J, 0.5 * 2000 * d0 * d0, 1e-9);
  EXPECT_NEAR(c.energy_generated_J, c.wall_work_J + c.stored_J - c.stored_at_start_J - c.friction_loss_J, 1e-15);
  EXPECT_LT(c.energy_generated_J, 0.0) << "a wall well inside the passivity limit generated energy";
  EXPECT_LT(std::abs(c.wall_work_J), 1e-5);  // the handle barely moves: the wall does almost no work
}

TEST(VirtualWall, TheColgateLimitIsTwiceTheDampingLeftOverThePeriod) {
  EXPECT_DOUBLE_EQ(colgate_stiffness_limit(1.0, 0.25, 1e-3), 1500.0);
  EXPECT_DOUBLE_EQ(colgate_stiffness_limit(1.0, -0.25, 1e-3), 1500.0);
  EXPECT_DOUBLE_EQ(colgate_stiffness_limit(1.0, 0.0, 2e-3), 1000.0);
  EXPECT_EQ(colgate_stiffness_limit(1.0, 1.5, 1e-3), 0.0);
}

// The energy the device generated over the contact with a wall of stiffness K [N/m].
ContactMetrics contact_with_stiffness(double stiffness, double period_s) {
  const LoadedConfig config = load_config(kWall, {"controller.wall.stiffness=" + std::to_string(stiffness),
                                                  "controller.period=" + std::to_string(period_s)});
  const RunOutcome outcome = simulate(config.scenario, nullptr);
  EXPECT_TRUE(outcome.ok) << outcome.error;
  return outcome.contact;
}

TEST(VirtualWall, FarAboveThePassivityLimitTheWallGeneratesEnergyAndFarBelowItDoesNot) {
  const LoadedConfig config = load_config(kWall);
  const VirtualWall& wall = config.scenario.controller.wall;
  const double b = handle_damping(config.scenario.plant.model.geometry, config.scenario.plant.actuator, wall.point, wall.normal);
  const double limit = colgate_stiffness_limit(b, 0.0, 1e-3);
  const ContactMetrics soft = contact_with_stiffness(0.3 * limit, 1e-3);
  EXPECT_LT(soft.energy_generated_J, 0.0);
  EXPECT_TRUE(soft.passive());
  EXPECT_TRUE(soft.stable());
  const ContactMetrics hard = contact_with_stiffness(3 * limit, 1e-3);
  EXPECT_GT(hard.energy_generated_J, 0.0);
  EXPECT_FALSE(hard.passive());
  EXPECT_FALSE(hard.stable());
  EXPECT_GT(hard.bounces, 10);
}

TEST(VirtualWall, TheSimulatedPassivityBoundaryFollowsColgatesLineWithThePeriod) {
  // Bisection on K for where energy_generated_J turns positive, at two control periods.
  const LoadedConfig config = load_config(kWall);
  const VirtualWall& wall = config.scenario.controller.wall;
  const double b = handle_damping(config.scenario.plant.model.geometry, config.scenario.plant.actuator, wall.point, wall.normal);
  for (const double period : {1e-3, 2e-3}) {
    const double predicted = colgate_stiffness_limit(b, 0.0, period);
    double low = 0.5 * predicted, high = 2 * predicted;
    ASSERT_TRUE(contact_with_stiffness(low, period).passive());
    ASSERT_FALSE(contact_with_stiffness(high, period).passive());
    for (int i = 0; i < 7; ++i) {
      const double middle = std::sqrt(low * high);
      (contact_with_stiffness(middle, period).passive() ? low : high) = middle;
    }
    EXPECT_NEAR(low / predicted, 1.0, 0.1) << "T = " << period << " s: passive up to K = " << low << " N/m";
  }
}

}  // namespace
}  // namespace delta
