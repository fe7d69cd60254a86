// The virtual wall and the hand (docs/haptics.md): the static contact against the force balance,
// the device's damping at the handle against finite differences of inverse kinematics, the
// passivity condition's numbers, and where the simulated contact stops being passive against
// Colgate and Schenkel's line.
#include <gtest/gtest.h>

#include <cmath>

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

TEST(VirtualWall, TheDevicesDampingAtTheHandleMatchesFiniteDifferencesOfInverseKinematics) {
  const LoadedConfig config = load_config(kWall, {"plant.actuator.viscous_friction=[0.01, 0.02, 0.005]"});
  const Geometry& geometry = config.scenario.plant.model.geometry;
  const Eigen::Vector3d b = config.scenario.plant.actuator.viscous_friction;
  for (const Eigen::Vector3d& point : {Eigen::Vector3d(0.21, 0.0, 0.0), Eigen::Vector3d(0.19, 0.04, -0.03)}) {
    for (const Eigen::Vector3d& direction : {Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0.3, -0.5, 0.8).normalized()}) {
      const double h = 1e-6;  // [m]: θ̇ for a unit handle velocity along the direction
      const Eigen::Vector3d rate = (inverse_kinematics(geometry, point + h * direction) -
                                    inverse_kinematics(geometry, point - h * direction)) / (2 * h);
      const double expected = rate.dot(b.cwiseProduct(rate));
      EXPECT_NEAR(handle_damping(geometry, config.scenario.plant.actuator, point, direction), expected, 1e-6 * expected);
    }
  }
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
