// The impedance controller (docs/haptics.md "Impedance rendering"): one wall rendered by it is the
// virtual wall's rendering, a rendered spring holds the hand where the two springs balance, and
// friction compensation takes the joints' friction out of what the hand must push, and an identify
// report of the device is a compensation model.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/loop/simulation.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/sim/controller.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using namespace delta::test;

const std::filesystem::path kImpedanceBase = kSourceDir / "data" / "wall.json";

// data/wall.json's device and hand under the impedance controller, with `overrides` after.
LoadedConfig impedance(std::vector<std::string> overrides) {
  overrides.insert(overrides.begin(), {"controller.type=\"impedance\"", "controller.wall=null"});
  return load_config(kImpedanceBase, overrides);
}

TEST(Impedance, OneWallIsTheVirtualWallsRendering) {
  // The same wall through environment.walls, with gravity compensation from the same model: the
  // same torques and angles, bit for bit, at every tick.
  RecordingSink wall_sink, impedance_sink;
  const LoadedConfig wall = load_config(kImpedanceBase);
  ASSERT_TRUE(simulate(wall.scenario, &wall_sink).ok);
  const LoadedConfig rendered = impedance(
      {R"(controller.environment={"walls": [{"point": [0.21, 0, 0], "normal": [-1, 0, 0], "stiffness": 1000}]})"});
  ASSERT_TRUE(simulate(rendered.scenario, &impedance_sink).ok);
  ASSERT_EQ(wall_sink.rows.size(), impedance_sink.rows.size());
  for (std::size_t k = 0; k < wall_sink.rows.size(); ++k) {
    ASSERT_EQ(wall_sink.rows[k].tau, impedance_sink.rows[k].tau) << "row " << k;
    ASSERT_EQ(wall_sink.rows[k].theta, impedance_sink.rows[k].theta) << "row " << k;
  }
}

TEST(Impedance, ARenderedSpringHoldsTheHandWhereTheTwoSpringsBalance) {
  // A spring K = 300 N/m (B = 3 N·s/m) to X₀ = (0.2, 0, 0) m; the hand (k_h = 200 N/m) holds
  // its reference at 0.225 m. At rest the two springs balance: P = (K X₀ + k_h X_h) / (K + k_h)
  // = 0.21 m along x, with gravity compensated exactly (the rigid model, as the plant).
  const LoadedConfig config =
      impedance({R"(controller.environment={"spring": {"point": [0.2, 0, 0], "stiffness": 300, "damping": 3}})",
                 R"(controller.model={"type": "rigid"})", "trajectory.durations=[0.6, 3, 0.6]", "duration=4.5"});
  RecordingSink sink;
  ASSERT_TRUE(simulate(config.scenario, &sink).ok);
  const LogRow& row = sink.rows.at(3500);  // 2.8 s into the hold
  const double expected = (300 * 0.2 + 200 * 0.225) / (300 + 200);
  EXPECT_NEAR(row.position.x(), expected, 1e-6);
  EXPECT_NEAR(row.position.y(), 0.0, 1e-6);
  EXPECT_NEAR(row.position.z(), 0.0, 1e-6);
  EXPECT_NEAR(row.contact.hand_force.x(), 300 * (expected - 0.2), 1e-3);  // the hand pushes the spring
}

// The work the hand does on the handle over a run [J]: Σ F_h · ΔP over the logged ticks.
double hand_work(const LoadedConfig& config) {
  RecordingSink sink;
  const RunOutcome outcome = simulate(config.scenario, &sink);
  EXPECT_TRUE(outcome.ok) << outcome.error;
  double work = 0;
  for (std::size_t k = 1; k < sink.rows.size(); ++k) {
    const LogRow &a = sink.rows[k - 1], &b = sink.rows[k];
    work += 0.5 * (a.contact.hand_force + b.contact.hand_force).dot(b.position - a.position);
  }
  return work;
}

TEST(Impedance, FrictionCompensationTakesTheJointsFrictionOutOfWhatTheHandPushes) {
  // Free space: the hand moves the handle 25 mm and back (rest to rest), against the joints'
  // viscous 0.01 N·m·s/rad and Coulomb 0.005 N·m friction. Without compensation the hand's work
  // is what the friction took; with the plant's own friction compensated at the sensed
  // (backward-difference) rates, what is left is under 5 % of it.
  const std::vector<std::string> friction{"plant.actuator.coulomb_friction=0.005"};
  std::vector<std::string> plain = friction, compensated = friction;
  compensated.push_back(R"(controller.compensation={"friction": true})");
  const double without = hand_work(impedance(plain)), with = hand_work(impedance(compensated));
  EXPECT_GT(without, 1e-4);
  EXPECT_LT(std::abs(with), 0.05 * without) << "with " << with << " J, without " << without << " J";
  // Compensating friction the device does not have (a model 3 times too high) pushes the
  // handle along: the hand then does negative work.
  std::vector<std::string> wrong = friction;
  wrong.push_back(R"(controller.compensation={"friction": {"viscous_friction": 0.03, "coulomb_friction": 0.015}})");
  EXPECT_LT(hand_work(impedance(wrong)), -0.5 * without);
}

TEST(Impedance, ItsKeysAreCheckedAndBelongToItAlone) {
  auto message = [](const std::vector<std::string>& overrides, bool as_impedance = true) {
    try {
      if (as_impedance) {
        impedance(overrides);
      } else {
        load_config(kImpedanceBase, overrides);
      }
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({R"(controller.environment={"walls": [{"point": [0.21, 0, 0], "normal": [0, 0, 0]}]})"})
                .find("controller.environment.walls[0].normal"),
            std::string::npos);
  EXPECT_NE(message({R"(controller.compensation={"friction": {"viscous": 1}})"}).find("viscous"), std::string::npos);
  EXPECT_NE(message({R"(controller.compensation={"gravity": false})"}, false).find("only the impedance controller"),
            std::string::npos);
  EXPECT_EQ(message({}), "no error");  // free space with gravity compensation: the defaults
}

TEST(Impedance, AnIdentifyReportOfTheDeviceIsItsCompensationModel) {
  // The loop a lab closes: an excitation of the device (the rigid plant with data/wall.json's
  // masses, 0.01 N·m·s/rad and 0.005 N·m friction), identify --friction on its log, and the
  // report as the impedance controller's compensation model.
  const std::filesystem::path dir = scratch("impedance-report");
  const std::string friction = " --set plant.actuator.viscous_friction=0.01 --set plant.actuator.coulomb_friction=0.005";
  ASSERT_EQ(run("run " + (kSourceDir / "data/identify-rigid.json").string() + friction + " -q --out " + (dir / "id").string(), dir)
                .exit_code, 0);
  const std::string report = (dir / "report.json").string();
  ASSERT_EQ(run("identify " + (dir / "id/log.csv").string() + " --friction -q --out " + report, dir).exit_code, 0);
  // Gravity: the spring's balance (as above) with the report's gravity sags 2.5 µm; with the
  // paper's lumped model (α = 2/3 where the rigid rods' gravity is α = 1/2) 0.51 mm.
  const std::vector<std::string> spring{
      R"(controller.environment={"spring": {"point": [0.2, 0, 0], "stiffness": 300, "damping": 3}})",
      "trajectory.durations=[0.6, 3, 0.6]", "duration=4.5"};
  auto rest = [&](std::vector<std::string> overrides) {
    overrides.insert(overrides.end(), spring.begin(), spring.end());
    RecordingSink sink;
    EXPECT_TRUE(simulate(impedance(overrides).scenario, &sink).ok);
    return sink.rows.at(3500).position;
  };
  const Eigen::Vector3d balance(0.21, 0, 0);
  const std::string from_report = R"(controller.compensation={"model": ")" + report + R"("})";
  EXPECT_LT((rest({from_report}) - balance).norm(), 1e-5);
  EXPECT_GT((rest({}) - balance).norm(), 3e-4);
  // Friction: the report's fitted friction, compensated, leaves under 10 % of the hand's work.
  const std::vector<std::string> device{"plant.actuator.coulomb_friction=0.005"};
  std::vector<std::string> compensated = device;
  compensated.push_back(R"(controller.compensation={"model": ")" + report + R"(", "friction": true})");
  const double without = hand_work(impedance(device)), with = hand_work(impedance(compensated));
  EXPECT_LT(std::abs(with), 0.1 * without) << "with " << with << " J, without " << without << " J";
  // What is not a report of this device is refused, naming the file and what differs.
  auto refusal = [&](const std::string& model, const std::string& more = "") {
    try {
      impedance({R"(controller.compensation={"model": ")" + model + "\"" + more + "}"});
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(refusal((kSourceDir / "data/wall.json").string()).find("wall.json: is a config (delta-sim run CONFIG), not an identify report"),
            std::string::npos)
      << refusal((kSourceDir / "data/wall.json").string());
  const std::string other = (dir / "other.json").string();
  {
    nlohmann::json document = nlohmann::json::parse(slurp(report));
    document["mechanism"]["geometry"]["disk_radius"] = 0.13;
    std::ofstream(other) << document.dump();
  }
  EXPECT_NE(refusal(other).find("mechanism.geometry.disk_radius = 0.13: the report identified another mechanism"),
            std::string::npos)
      << refusal(other);
  ASSERT_EQ(run("identify " + (dir / "id/log.csv").string() + " -q --out " + (dir / "plain.json").string(), dir).exit_code, 0);
  EXPECT_NE(refusal((dir / "plain.json").string(), R"(, "friction": true)").find("fitted none (identify --friction"),
            std::string::npos);
}

// The mass [kg] the hand's force F_h·x accelerates when the hand's reference moves the handle by
// ±10 mm at 2 Hz along x in free space: the least-squares fit of F_h·x = m a + b v + c over
// t ∈ [1, 2.9] s, a and v by central differences of the logged x. Includes the hand's own mass.
double felt_mass(std::vector<std::string> overrides, bool* ok = nullptr) {  // NaN: the run failed
  overrides.insert(overrides.begin(),
                   {R"(trajectory={"type": "sinusoid", "center": [0.2, 0, 0], "amplitude": [0.01, 0, 0], "frequency_hz": [2, 0, 0], "phase_deg": [0, 0, 0]})",
                    "initial.position=[0.2, 0, 0]", "duration=3", "metrics.settle_time=1"});
  RecordingSink sink;
  const RunOutcome outcome = simulate(impedance(overrides).scenario, &sink);
  if (ok) *ok = outcome.ok;
  if (!outcome.ok) return std::nan("");
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d right = Eigen::Vector3d::Zero();
  const double dt = sink.rows[1].t - sink.rows[0].t;
  for (std::size_t k = 1; k + 1 < sink.rows.size(); ++k) {
    if (sink.rows[k].t < 1.0 || sink.rows[k].t > 2.9) continue;
    const double before = sink.rows[k - 1].position.x(), here = sink.rows[k].position.x(), after = sink.rows[k + 1].position.x();
    const Eigen::Vector3d row((after - 2 * here + before) / (dt * dt), (after - before) / (2 * dt), 1.0);
    normal += row * row.transpose();
    right += row * sink.rows[k].contact.hand_force.x();
  }
  return normal.ldlt().solve(right)[0];
}

TEST(Impedance, InertiaCompensationLowersTheFeltMass) {
  // data/wall.json's device in free space, the hand's reference moving ±10 mm at 2 Hz along x.
  // The fitted mass includes the hand's 0.1 kg; the device's part without compensation is
  // 0.514 kg (the linearised apparent mass on the axis is 0.494 kg: the fit over ±10 mm sees 4 %
  // more). Inertia compensation from the exact model (rigid, the plant's masses) takes at least
  // half of it away (docs/haptics.md), with friction compensation too, and with every mass
  // 10 % too high or too low at least 40 %. A 15 Hz estimate lags too much: the handle is lost.
  const double hand = 0.1;
  const double none = felt_mass({R"(controller.model={"type": "rigid"})"}) - hand;
  EXPECT_NEAR(none, 0.514, 0.01);
  struct Case {
    const char* model;
    const char* compensation;
    double most;  // the largest device mass left, as a fraction of `none`
  };
  const char* exact = R"({"type": "rigid"})";
  const char* heavy = R"({"type": "rigid", "masses": {"platform": 0.11, "long_rod": 0.033, "short_rod": 0.011, "half_disk": 0.165}})";
  const char* light = R"({"type": "rigid", "masses": {"platform": 0.09, "long_rod": 0.027, "short_rod": 0.009, "half_disk": 0.135}})";
  for (const Case& c : {Case{exact, R"({"inertia": true})", 0.5}, Case{exact, R"({"inertia": true, "friction": true})", 0.5},
                        Case{heavy, R"({"inertia": true})", 0.6}, Case{light, R"({"inertia": true})", 0.6}}) {
    bool ok = false;
    const double left = felt_mass({std::string("controller.model=") + c.model, std::string("controller.compensation=") + c.compensation}, &ok) - hand;
    ASSERT_TRUE(ok) << c.model << " " << c.compensation;
    EXPECT_LT(left, c.most * none) << c.model << " " << c.compensation << ": " << left << " kg left of " << none;
    EXPECT_GT(left, -0.2 * none) << c.model << " " << c.compensation << ": over-compensated to " << left << " kg";
  }
  bool ok = true;
  felt_mass({std::string("controller.model=") + exact, R"(controller.compensation={"inertia": true, "acceleration_cutoff_hz": 15})"}, &ok);
  EXPECT_FALSE(ok);
}

}  // namespace
}  // namespace delta

namespace delta {
namespace {

// The impedance controller's torque law at rest, free space, against its theory: with gravity
// compensation the torque is G(θ) of the compensation's model, exactly once whatever else is
// compensated (inertia compensation's bias term holds G too, and must not add it again); without,
// it is 0. A torque law that added gravity twice drove a still handle into the torque limit.
TEST(Impedance, AtRestTheTorqueIsGravityWithGravityCompensationAndZeroWithout) {
  for (const bool gravity : {true, false}) {
    for (const bool inertia : {true, false}) {
      const std::string compensation = std::string(R"(controller.compensation={"gravity": )") + (gravity ? "true" : "false") +
                                       R"(, "inertia": )" + (inertia ? "true" : "false") + R"(, "friction": false})";
      const LoadedConfig config = impedance({compensation, "controller.environment={}"});
      const Scenario& s = config.scenario;
      const ChainState at_rest = evaluate_chain(s.plant.model.geometry, s.initial.theta, Eigen::Vector3d::Zero());
      const DesiredMotion desired = s.trajectory->at(s.plant.model.geometry, 0.0);
      ControllerState state;
      Eigen::Vector3d torque = Eigen::Vector3d::Zero();
      for (int tick = 0; tick < 3; ++tick) torque = control_torque(s.controller, tick * s.controller.period_s, at_rest, desired, state);
      const DynamicModel& model = s.controller.compensation.model ? *s.controller.compensation.model : s.controller.model;
      const Eigen::Vector3d expected = gravity ? gravity_torque(model, at_rest) : Eigen::Vector3d::Zero();
      EXPECT_LT((torque - expected).norm(), 1e-12 * std::max(1.0, expected.norm()))
          << "gravity " << gravity << ", inertia " << inertia << ": " << torque.transpose() << " vs " << expected.transpose();
      if (gravity) {
        EXPECT_GT(expected.norm(), 0.1) << "the shipped device's gravity torque at rest is not small";
      }
    }
  }
}

}  // namespace
}  // namespace delta
