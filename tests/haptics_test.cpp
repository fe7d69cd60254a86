// The virtual wall and the hand (docs/haptics.md): the static contact against the force balance,
// the device's damping at the handle against finite differences of inverse kinematics, the
// passivity condition's numbers, where the simulated contact stops being passive against
// Colgate and Schenkel's line, the linearised contact's stability against an independent audit's
// limits and against the simulated decay, and the judge of a run's oscillation on known signals.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/LU>

#include "delta/commands/config.hpp"
#include "delta/sim/haptics.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/loop/simulation.hpp"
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
  EXPECT_EQ(outcome.contact.passive, true);
  EXPECT_FALSE(outcome.contact.generated_net_energy());
  EXPECT_EQ(outcome.contact.stable(), true);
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
  EXPECT_EQ(soft.passive, true);
  EXPECT_FALSE(soft.generated_net_energy());
  EXPECT_EQ(soft.stable(), true);
  const ContactMetrics hard = contact_with_stiffness(3 * limit, 1e-3);
  EXPECT_GT(hard.energy_generated_J, 0.0);
  EXPECT_EQ(hard.passive, false);
  EXPECT_TRUE(hard.generated_net_energy());
  EXPECT_EQ(hard.stable(), false);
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
    ASSERT_FALSE(contact_with_stiffness(low, period).generated_net_energy());
    ASSERT_TRUE(contact_with_stiffness(high, period).generated_net_energy());
    for (int i = 0; i < 7; ++i) {
      const double middle = std::sqrt(low * high);
      (contact_with_stiffness(middle, period).generated_net_energy() ? high : low) = middle;
    }
    EXPECT_NEAR(low / predicted, 1.0, 0.1) << "T = " << period << " s: passive up to K = " << low << " N/m";
  }
}

// The contact's summary numbers for the shipped wall with `overrides` (K, B, ...).
ContactMetrics shipped_wall(const std::vector<std::string>& overrides) {
  const RunOutcome outcome = simulate(load_config(kWall, overrides).scenario, nullptr);
  EXPECT_TRUE(outcome.ok) << outcome.error;
  return outcome.contact;
}

TEST(SampledContact, TheLinearisedStiffnessLimitIsTheIndependentAuditsAtThreeRates) {
  // An independent audit (apparent mass 0.494 kg + hand 0.1 kg, c = 1.279 + 2 N·s/m, hand
  // 200 N/m, exact zero-order hold, B = 0) found the shipped wall stable up to 6565 N/m at 1 ms,
  // 3286 at 2 ms and 13124 at 0.5 ms.
  const LoadedConfig config = load_config(kWall);
  const VirtualWall& wall = config.scenario.controller.wall;
  const std::vector<std::pair<double, double>> limits{{1e-3, 6565}, {2e-3, 3286}, {0.5e-3, 13124}};
  for (const auto& [period, limit] : limits) {
    const SampledContact contact = sampled_contact(config.scenario.plant, wall.point, wall.normal, period, true);
    EXPECT_NEAR(contact_stiffness_limit(contact, 0.0), limit, 1.0) << "T = " << period << " s";
    EXPECT_LT(contact_spectral_radius(contact, 0.999 * limit, 0.0), 1.0);
    EXPECT_GT(contact_spectral_radius(contact, 1.001 * limit, 0.0), 1.0);
  }
  const SampledContact contact = sampled_contact(config.scenario.plant, wall.point, wall.normal, 1e-3, true);
  EXPECT_NEAR(wall.normal.dot(contact.mass * wall.normal), 0.594, 0.001);  // on the axis n is an eigenvector
  EXPECT_NEAR(wall.normal.dot(contact.damping * wall.normal), 3.279, 0.001);
}

TEST(SampledContact, ItsDecayRateIsTheSimulatedContactsOnAndOffTheAxis) {
  // The nonlinear simulation (rigid plant, 3-D, unilateral wall) against the linearised loop:
  // the fitted decay of the hold's oscillation (K = 4000: 1.072/s measured by the audit against
  // 1.076/s predicted), with B = 0 and B = 1 (backward-difference velocity), and off the axis.
  const std::vector<std::string> off_axis{
      "controller.wall.point=[0.21, 0, -0.12]", "initial.position=[0.2, 0, -0.12]",
      "trajectory.points=[[0.2, 0, -0.12], [0.225, 0, -0.12], [0.225, 0, -0.12], [0.2, 0, -0.12]]"};
  struct Case {
    double stiffness, damping;
    bool off_axis;
  };
  for (const Case& c : {Case{1000, 0, false}, Case{4000, 0, false}, Case{5000, 0, false}, Case{2500, 1, false},
                        Case{3000, 0, true}, Case{4000, 0, true}}) {
    std::vector<std::string> overrides{"controller.wall.stiffness=" + std::to_string(c.stiffness),
                                       "controller.wall.damping=" + std::to_string(c.damping)};
    if (c.off_axis) overrides.insert(overrides.end(), off_axis.begin(), off_axis.end());
    const ContactMetrics contact = shipped_wall(overrides);
    ASSERT_EQ(contact.stable(), true) << "K = " << c.stiffness;
    EXPECT_NEAR(contact.oscillation.decay_per_s, contact.predicted_decay_per_s, 0.03 * contact.predicted_decay_per_s)
        << "K = " << c.stiffness << ", B = " << c.damping << (c.off_axis ? ", off the axis" : "");
  }
}

TEST(VirtualWall, TheShippedWallIsStableAt5000NewtonsPerMetreAndNotAt8000) {
  // Both are far above the passivity line (2559 N/m) and generate energy; the linearised contact
  // is stable up to 6565 N/m. K = 5000 rebounds 13 times after the impact and then settles
  // (decay 0.66/s); K = 8000 keeps leaving the wall, a limit cycle.
  const ContactMetrics stable = shipped_wall({"controller.wall.stiffness=5000"});
  EXPECT_EQ(stable.passive, false);
  EXPECT_TRUE(stable.generated_net_energy());
  EXPECT_GT(stable.bounces, 5);
  EXPECT_EQ(stable.stable(), true);
  EXPECT_FALSE(stable.oscillation.left_wall);
  const ContactMetrics buzzing = shipped_wall({"controller.wall.stiffness=8000"});
  EXPECT_EQ(buzzing.stable(), false);
  EXPECT_TRUE(buzzing.oscillation.left_wall);
  EXPECT_LT(buzzing.predicted_decay_per_s, 0.0);
}

TEST(VirtualWall, PassiveIsColgatesConditionEvenWhereThisRunGeneratesNoEnergy) {
  // K = 2500 N/m, B = 1 N·s/m: b = 1.279 < K T / 2 + |B| = 2.25, not passive, although this slow
  // push gains no net energy (the damper damps at the push's low frequencies): the audit found 130
  // such runs of the Z-width map labelled passive.
  const ContactMetrics contact = shipped_wall({"controller.wall.stiffness=2500", "controller.wall.damping=1"});
  EXPECT_FALSE(contact.generated_net_energy());
  EXPECT_EQ(contact.passive, false);
  EXPECT_NEAR(contact.colgate_stiffness_limit_N_per_m, 2.0 * (contact.handle_damping_Ns_per_m - 1.0) / 1e-3, 1e-6);
  const ContactMetrics soft = shipped_wall({"controller.wall.stiffness=500", "controller.wall.damping=0.5"});
  EXPECT_EQ(soft.passive, true);  // 1.279 > 0.25 + 0.5
}

TEST(VirtualWall, AWallRenderedFromNoisyAnglesIsNotJudgedStableOrNot) {
  // The noise keeps the handle vibrating however stable the loop: no decay to judge.
  const ContactMetrics noisy = shipped_wall({"sensors.theta_noise_std=1e-5"});
  EXPECT_FALSE(noisy.stable().has_value());
  EXPECT_GT(noisy.predicted_decay_per_s, 2.0);  // the linearised loop still says how fast it would settle
}

// A hold of `seconds` at 1 kHz of depth d0 + a e^{-σ t} sin(2π f t) [m], judged.
HoldJudge::Verdict judge_ringing(double d0, double a, double sigma, double f, double seconds) {
  HoldJudge judge;
  judge.sample(0.0, 0.0, false);
  for (int k = 1; k <= static_cast<int>(seconds * 1000); ++k) {
    const double t = k * 1e-3;
    judge.sample(t, d0 + a * std::exp(-sigma * t) * std::sin(2 * M_PI * f * t), true);
  }
  judge.sample(seconds + 1e-3, 0.0, false);
  judge.finish();
  return judge.verdict();
}

TEST(HoldJudge, ADecayingRingingIsStableAndItsRateIsMeasured) {
  const HoldJudge::Verdict decaying = judge_ringing(1e-3, 0.5e-3, 1.0, 15.0, 2.0);
  ASSERT_TRUE(decaying.judged);
  EXPECT_TRUE(decaying.stable);
  EXPECT_NEAR(decaying.decay_per_s, 1.0, 0.01);
  EXPECT_NEAR(decaying.hold_start_s, 1e-3, 1e-12);
  EXPECT_NEAR(decaying.hold_end_s, 2.0, 1e-12);
  const HoldJudge::Verdict slow = judge_ringing(1e-3, 0.5e-3, 0.05, 15.0, 2.0);  // 5 % over the hold's second half
  EXPECT_TRUE(slow.stable);
  EXPECT_NEAR(slow.decay_per_s, 0.05, 0.005);
}

TEST(HoldJudge, ARingingThatDoesNotDecayOrLeavesTheWallIsNotStable) {
  const HoldJudge::Verdict steady = judge_ringing(1e-3, 0.5e-3, 0.0, 15.0, 2.0);
  ASSERT_TRUE(steady.judged);
  EXPECT_FALSE(steady.stable);
  EXPECT_NEAR(steady.decay_per_s, 0.0, 1e-3);
  const HoldJudge::Verdict growing = judge_ringing(1e-3, 0.1e-3, -0.5, 15.0, 2.0);
  EXPECT_FALSE(growing.stable);
  EXPECT_NEAR(growing.decay_per_s, -0.5, 0.01);
  const HoldJudge::Verdict bouncing = judge_ringing(0.3e-3, 0.6e-3, 0.1, 15.0, 2.0);  // decays, but out of the wall
  EXPECT_FALSE(bouncing.stable);
  EXPECT_TRUE(bouncing.left_wall);
}

TEST(HoldJudge, AStillHandleIsStableAndAShortHoldIsNotJudged) {
  const HoldJudge::Verdict still = judge_ringing(1e-3, 0.0, 0.0, 15.0, 0.5);
  ASSERT_TRUE(still.judged);
  EXPECT_TRUE(still.stable);
  EXPECT_TRUE(std::isnan(still.decay_per_s));
  const HoldJudge::Verdict died = judge_ringing(1e-3, 0.5e-3, 30.0, 15.0, 2.0);  // below 1 nm by the second half
  EXPECT_TRUE(died.judged);
  EXPECT_TRUE(died.stable);
  EXPECT_FALSE(judge_ringing(1e-3, 0.5e-3, 0.0, 15.0, 0.15).judged);  // two swings in its second half
}

TEST(HoldJudge, OneHoldThatKeepsRingingMakesTheRunNotStable) {
  HoldJudge judge;
  double t = 0;
  for (const double sigma : {2.0, 0.0, 2.0}) {
    for (int k = 0; k < 1500; ++k, t += 1e-3) judge.sample(t, 1e-3 + 0.4e-3 * std::exp(-sigma * k * 1e-3) * std::sin(2 * M_PI * 12 * t), true);
    for (int k = 0; k < 100; ++k, t += 1e-3) judge.sample(t, -1e-3, false);
  }
  judge.finish();
  EXPECT_FALSE(judge.verdict().stable);
  EXPECT_NEAR(judge.verdict().decay_per_s, 0.0, 1e-3);
  EXPECT_NEAR(judge.verdict().hold_start_s, 1.6, 1e-9);  // the second hold, the worst
}

// The wall on the cable-driven device (docs/haptics.md "With the cable"): data/wall-cable.json.
const std::filesystem::path kWallCable = kSourceDir / "data" / "wall-cable.json";

std::vector<std::string> with_cable(double cable_stiffness, const std::string& encoder_side,
                                    std::vector<std::string> overrides = {}) {
  overrides.push_back("plant.transmission.stiffness=" + std::to_string(cable_stiffness));
  overrides.push_back("sensors.encoder_side=\"" + encoder_side + "\"");
  return overrides;
}

// The wall's linearised contact on the plant of `config`.
SampledContact cable_contact(const LoadedConfig& config) {
  const VirtualWall& wall = config.scenario.controller.wall;
  return sampled_contact(config.scenario.plant, wall.point, wall.normal, config.scenario.controller.period_s, true,
                         config.scenario.sensors.encoder_side);
}

TEST(CableContact, AStiffCableIsTheIdealGearsContact) {
  // k = 10⁹ N·m/rad (a 190 kHz mode): the two-mass loop's limit and decay are the one-mass loop's
  // with the rotor as armature, for either encoder; the limit is the shipped wall's 6565 N/m
  // within 0.1 % (near 2 (b + b_h) / T, which the rotor's inertia does not change).
  const LoadedConfig gear = load_config(kWallCable, {"plant.transmission=null"});
  const SampledContact ideal = cable_contact(gear);
  ASSERT_FALSE(ideal.cable.has_value());
  const double limit = contact_stiffness_limit(ideal, 0.0);
  EXPECT_NEAR(limit, 6565, 6.5);
  for (const std::string side : {"joint", "motor"}) {
    const SampledContact stiff = cable_contact(load_config(kWallCable, with_cable(1e9, side)));
    ASSERT_TRUE(stiff.cable.has_value());
    EXPECT_NEAR(contact_stiffness_limit(stiff, 0.0) / limit, 1.0, 1e-3) << side;
    EXPECT_NEAR(contact_decay_rate(stiff, 4000, 0.5), contact_decay_rate(ideal, 4000, 0.5), 1e-3) << side;
  }
}

TEST(CableContact, ASoftCableLowersTheLimitReadOnTheArmAndRaisesItReadOnTheMotor) {
  // The shipped wall (K = 1000, B = 0, 1 ms): with the encoder across the cable from the motor
  // (on the arm) the loop loses stiffness it can render as the cable softens; with it on the
  // motor the wall acts on the rotor, which the cable's damping holds and the soft cable
  // decouples from the arm and the hand.
  auto limit = [](double k, const std::string& side) {
    return contact_stiffness_limit(cable_contact(load_config(kWallCable, with_cable(k, side))), 0.0);
  };
  const double joint_12500 = limit(12500, "joint"), joint_300 = limit(300, "joint"), joint_100 = limit(100, "joint");
  EXPECT_GT(joint_12500, joint_300);
  EXPECT_GT(joint_300, joint_100);
  EXPECT_NEAR(joint_100, 4914.5, 1.0);
  const double motor_12500 = limit(12500, "motor"), motor_300 = limit(300, "motor");
  EXPECT_LT(motor_12500, motor_300);
  EXPECT_NEAR(motor_300, 9820.7, 1.0);
}

TEST(CableContact, ReadOnTheMotorASoftCableGoesUnstableInTheRotorsModeNotTheContacts) {
  // What turns unstable at the limit: the contact's mode (the handle and the hand on the wall's
  // spring, √(K/m) / 2π ≈ 16 Hz at 6565 N/m) for the ideal gear, for every cable read on the arm,
  // and for stiff cables read on the motor; below k ≈ 250 N·m/rad read on the motor, the rotor's
  // own mode on the wall's spring (about 100 Hz), at a K several times higher.
  auto critical = [](double k, const std::string& side) {
    const SampledContact contact = cable_contact(load_config(kWallCable, with_cable(k, side)));
    const double limit = contact_stiffness_limit(contact, 0.0);
    return std::pair{limit, contact_slowest_frequency_hz(contact, 1.001 * limit, 0.0)};
  };
  for (const double k : {100.0, 300.0, 12500.0}) {
    const auto [limit, hz] = critical(k, "joint");
    EXPECT_GT(hz, 13.0) << "joint, k = " << k << ": " << limit << " N/m";
    EXPECT_LT(hz, 17.0) << "joint, k = " << k << ": " << limit << " N/m";
  }
  const auto [stiff_limit, stiff_hz] = critical(300, "motor");
  EXPECT_NEAR(stiff_hz, 17.5, 0.5);
  const auto [soft_limit, soft_hz] = critical(100, "motor");
  EXPECT_NEAR(soft_hz, 103.2, 0.5);
  EXPECT_GT(soft_limit, 3 * stiff_limit);
}

TEST(CableContact, TheSimulatedRestingContactTurnsUnstableWhereTheTwoMassAnalysisSays) {
  // The nonlinear plant (3-D, the cable's 12 states by RK4, gravity and its compensation, a
  // unilateral wall) against the linearised two-mass loop with the zero-order hold. The handle
  // starts 0.2 mm inside the wall, the hand 15 mm in and still, so the contact rings about its
  // rest without an impact and without leaving the wall: the run's verdict is then the sign of
  // the ringing's decay, judged over 3 s (k = 100 read on the motor: the rotor's mode turns
  // unstable, the others: the contact's). At 5 % below the predicted limit it is stable and
  // decays as predicted (within 5 % measured); 5 % above, it grows (measured: the verdict turns
  // within 2 % of the limit).
  const std::vector<std::string> resting{
      R"(trajectory={"type": "point_to_point", "points": [[0.225, 0, 0], [0.225, 0, 0]], "durations": [6], "start_time": 0})",
      "initial.position=[0.2102, 0, 0]", "duration=6", "metrics.settle_time=5.9"};
  struct Case {
    double cable_stiffness;
    std::string side;
  };
  for (const Case& c : {Case{100, "joint"}, Case{300, "motor"}, Case{100, "motor"}}) {
    const LoadedConfig config = load_config(kWallCable, with_cable(c.cable_stiffness, c.side, resting));
    const double limit = contact_stiffness_limit(cable_contact(config), 0.0);
    for (const double factor : {0.95, 1.05}) {
      std::vector<std::string> overrides = with_cable(c.cable_stiffness, c.side, resting);
      overrides.push_back("controller.wall.stiffness=" + std::to_string(factor * limit));
      const RunOutcome outcome = simulate(load_config(kWallCable, overrides).scenario, nullptr);
      ASSERT_TRUE(outcome.ok) << outcome.error;
      const ContactMetrics& contact = outcome.contact;
      const std::string where = c.side + " encoder, k = " + std::to_string(c.cable_stiffness) + ", K = " +
                                std::to_string(factor) + " x " + std::to_string(limit);
      ASSERT_TRUE(contact.stable().has_value()) << where;
      EXPECT_EQ(*contact.stable(), factor < 1) << where << ": decay " << contact.oscillation.decay_per_s;
      // Below the limit it rings about its rest as the linear loop does; above it, it grows
      // until it leaves the wall, which the linear loop does not know.
      // (Below the rotor's limit the ringing dies out before the judged half: no decay to fit.)
      if (factor < 1 && !std::isnan(contact.oscillation.decay_per_s)) {
        EXPECT_NEAR(contact.oscillation.decay_per_s, contact.predicted_decay_per_s, 0.1 * contact.predicted_decay_per_s) << where;
      }
    }
  }
}

TEST(CableContact, ItsDecayRateIsThePushedContactsWithTheCable) {
  // The shipped push (impact, 2 s hold) well inside the limit: the fitted decay of the hold's
  // ringing against the two-mass prediction (measured within 0.6 %).
  struct Case {
    double cable_stiffness;
    std::string side;
    double wall_stiffness;
  };
  for (const Case& c : {Case{12500, "joint", 4000}, Case{100, "joint", 3000}, Case{300, "motor", 6000}}) {
    std::vector<std::string> overrides = with_cable(c.cable_stiffness, c.side);
    overrides.push_back("controller.wall.stiffness=" + std::to_string(c.wall_stiffness));
    const RunOutcome outcome = simulate(load_config(kWallCable, overrides).scenario, nullptr);
    ASSERT_TRUE(outcome.ok) << outcome.error;
    ASSERT_EQ(outcome.contact.stable(), true);
    EXPECT_NEAR(outcome.contact.oscillation.decay_per_s, outcome.contact.predicted_decay_per_s,
                0.02 * outcome.contact.predicted_decay_per_s)
        << c.side << " encoder, k = " << c.cable_stiffness << ", K = " << c.wall_stiffness;
  }
}

TEST(CableContact, ReadOnTheMotorTheHandFeelsTheWallInSeriesWithTheCable) {
  // A soft cable (k = 10 N·m/rad) and a motor-side encoder, the handle at rest in the wall after
  // a 3 s hold, without gravity (its compensation, computed at the motors' angles, would twist
  // the soft cable): the wall's force is K times the depth the motors see, the hand's force (from the
  // true state) balances it, and the true depth, X_h − F_h/k_h against the wall, is the force over
  // the felt stiffness, 1 / (1/K + 1/k_c) with k_c the cable at the handle from the Jacobian.
  const LoadedConfig config = load_config(
      kWallCable, with_cable(10, "motor", {"gravity=0", "trajectory.durations=[0.6, 3, 0.6]", "duration=4.5"}));
  RecordingSink sink;
  const RunOutcome outcome = simulate(config.scenario, &sink);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  const ContactMetrics& contact = outcome.contact;
  const VirtualWall& wall = config.scenario.controller.wall;
  const double cable = handle_cable_stiffness(config.scenario.plant.model.geometry, *config.scenario.plant.transmission,
                                              wall.point, wall.normal);
  EXPECT_NEAR(contact.cable_stiffness_N_per_m, cable, 1e-9 * cable);
  EXPECT_NEAR(contact.felt_stiffness_N_per_m, 1.0 / (1.0 / wall.stiffness_N_per_m + 1.0 / cable), 1e-9 * cable);
  EXPECT_LT(contact.felt_stiffness_N_per_m, 0.8 * wall.stiffness_N_per_m);  // a soft cable shows
  const LogRow& row = sink.rows.at(3500);  // 2.8 s into the hold at 25 mm
  const double force = row.contact.wall_force;
  EXPECT_NEAR(force, wall.stiffness_N_per_m * row.contact.penetration, 1e-6 * force);
  // Jᵀ at the motors' angles maps the force to torques the twisted arm turns a little aside.
  EXPECT_LT((row.contact.hand_force + force * wall.normal).norm(), 1e-2 * force);
  const Hand& hand = *config.scenario.plant.hand;
  const Eigen::Vector3d handle = row.position_d - row.contact.hand_force / hand.stiffness_N_per_m;  // X_h − F_h/k_h
  const double true_depth = (wall.point - handle).dot(wall.normal);
  EXPECT_NEAR(force / true_depth, contact.felt_stiffness_N_per_m, 0.01 * contact.felt_stiffness_N_per_m);
}

}  // namespace
}  // namespace delta
