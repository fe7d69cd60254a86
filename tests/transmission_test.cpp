// The compliant cable transmission (sim/transmission.hpp, docs/model.md §2d): its stiff limit is
// today's plant with the rotor as armature, its free vibration is the two-mass oscillator's and
// the linearised model's, and without damping or friction it conserves energy to RK4's order.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/sim/transmission.hpp"

namespace delta {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// Reflected rotor n² J_m = 20² · 2e-6 = 8e-4 kg·m² on each joint, as in docs/model.md §2d.
const std::vector<std::string> kRotor = {"plant.actuator.rotor_inertia=0.000002", "plant.actuator.gear_ratio=20"};

Plant plant_with(std::vector<std::string> overrides) {
  overrides.insert(overrides.end(), kRotor.begin(), kRotor.end());
  return load_config(test::kSourceDir / "data/paper.json", overrides).scenario.plant;
}

// theta1..3 of each row of a run's log.
std::vector<Eigen::Vector3d> logged_angles(const fs::path& log) {
  std::vector<Eigen::Vector3d> angles;
  for (const std::vector<double>& row : test::csv_columns(log, {"theta1", "theta2", "theta3"})) angles.emplace_back(row[0], row[1], row[2]);
  return angles;
}

TEST(Transmission, AStiffCableIsTodaysPlantWithTheRotorAsArmature) {
  const fs::path dir = test::scratch("transmission-stiff");
  std::string common = " --set duration=0.02 -q";
  for (const std::string& o : kRotor) common += " --set " + o;
  test::Result r = test::run("run " + test::kPaper + common + " --out " + (dir / "gear").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run("run " + test::kPaper + common + " --set 'plant.transmission={\"stiffness\":1e9}' --out " + (dir / "cable").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto gear = logged_angles(dir / "gear/log.csv"), cable = logged_angles(dir / "cable/log.csv");
  ASSERT_EQ(gear.size(), cable.size());
  double largest = 0;
  for (std::size_t k = 0; k < gear.size(); ++k) largest = std::max(largest, (gear[k] - cable[k]).cwiseAbs().maxCoeff());
  EXPECT_LT(largest, 1e-6) << "rad";
  const Json summary = Json::parse(test::slurp(dir / "cable/summary.json"));
  // The twist is the torque over k: at most a few N·m / 1e9.
  EXPECT_LT(summary["transmission"]["max_twist_rad"].get<double>(), 1e-8);
  EXPECT_GT(summary["transmission"]["substeps"].get<int>(), 1000);
}

// Zero crossings of a sampled signal, linearly interpolated [s].
std::vector<double> crossings(const std::vector<double>& t, const std::vector<double>& x) {
  std::vector<double> at;
  for (std::size_t k = 1; k < x.size(); ++k) {
    if ((x[k - 1] < 0) != (x[k] < 0)) at.push_back(t[k - 1] + (t[k] - t[k - 1]) * x[k - 1] / (x[k - 1] - x[k]));
  }
  return at;
}

TEST(Transmission, FreeVibrationIsTheTwoMassOscillatorsAndTheLinearisedModels) {
  // Gravity off, no torque, the symmetric pose; every motor turned 1e-5 rad ahead of its arm.
  // By symmetry the arms and the rotors then move as one two-mass oscillator per joint: arm
  // inertia m_s = 1ᵀ M 1 / 3 (M the mechanism's joint mass matrix), rotor J_r, cable k:
  // ω² = k (1/m_s + 1/J_r).
  const double k = 12500, rotor = 8e-4, period = 1e-5;
  const Plant plant = plant_with({"gravity=0", "plant.transmission.stiffness=12500"});
  const Eigen::Vector3d theta = Eigen::Vector3d::Constant(0.35);
  const ChainState chain = evaluate_chain(plant.model.geometry, theta);
  const Eigen::Matrix3d mass = mass_matrix(plant.model, chain);
  const double arm = Eigen::Vector3d::Ones().dot(mass * Eigen::Vector3d::Ones()) / 3;
  const double two_mass_hz = std::sqrt(k * (1 / arm + 1 / rotor)) / (2 * std::numbers::pi);
  // One of the linearised model's three modes is that one (the other two: a degenerate pair).
  const Eigen::Vector3d modes = transmission_frequencies_hz(plant, chain);
  EXPECT_NEAR((modes.array() - two_mass_hz).abs().minCoeff() / two_mass_hz, 0, 1e-9) << modes.transpose() << " vs " << two_mass_hz;
  PlantState state{};
  for (int i = 0; i < 3; ++i) state[static_cast<std::size_t>(i)] = theta[i];
  CableStepper stepper(plant, state, period);
  stepper.set_motor(theta + Eigen::Vector3d::Constant(1e-5), Eigen::Vector3d::Zero());
  std::vector<double> t, twist;
  for (int n = 0; n < 4000; ++n) {
    t.push_back(n * period);
    twist.push_back(stepper.motor_angle()[0] - state[0]);
    stepper.advance(state, Eigen::Vector3d::Zero(), n * period, period, {});
  }
  const std::vector<double> zero = crossings(t, twist);
  ASSERT_GE(zero.size(), 20u);
  const double simulated_hz = 0.5 * static_cast<double>(zero.size() - 1) / (zero.back() - zero.front());
  EXPECT_NEAR(simulated_hz / two_mass_hz, 1, 0.01) << simulated_hz << " Hz simulated, " << two_mass_hz << " Hz two-mass";
  // The arms moved alike (the symmetric mode alone).
  EXPECT_NEAR(state[0], state[1], 1e-12);
  EXPECT_NEAR(state[0], state[2], 1e-12);
}

TEST(Transmission, TheHandOnTheHandleBelongsToTheArmsSideOfTheCable) {
  // The hand's mass m_h moves with the platform: in the linearised modes it adds m_h Jᵀ J to the
  // arms' mass matrix. At the symmetric pose the symmetric mode is the two-mass oscillator with
  // arm inertia 1ᵀ (M + m_h Jᵀ J) 1 / 3 (as above), which a model without the hand misses.
  const double k = 12500, rotor = 8e-4, hand = 0.1;
  const Plant plant = plant_with({"gravity=0", "plant.transmission.stiffness=12500",
                                  R"(plant.hand={"mass": 0.1, "stiffness": 200, "damping": 2})"});
  const Eigen::Vector3d theta = Eigen::Vector3d::Constant(0.35);
  const ChainState chain = evaluate_chain(plant.model.geometry, theta);
  const Eigen::Matrix3d arms = mass_matrix(plant.model, chain) + hand * chain.jacobian.transpose() * chain.jacobian;
  const double arm = Eigen::Vector3d::Ones().dot(arms * Eigen::Vector3d::Ones()) / 3;
  const double two_mass_hz = std::sqrt(k * (1 / arm + 1 / rotor)) / (2 * std::numbers::pi);
  const Eigen::Vector3d modes = transmission_frequencies_hz(plant, chain);
  EXPECT_NEAR((modes.array() - two_mass_hz).abs().minCoeff() / two_mass_hz, 0, 1e-9) << modes.transpose() << " vs " << two_mass_hz;
  // data/wall-cable.json at its start, against the audit's independent derivation of its modes
  // (669.44 Hz, twice, and 682.61 Hz with the hand; 680.62 and 692.57 Hz without it).
  const fs::path dir = test::scratch("transmission_hand_modes");
  const test::Result r = test::run("run " + (test::kSourceDir / "data/wall-cable.json").string() +
                                       " --set duration=0.01 --set metrics.settle_time=0.005 -q --out " + (dir / "run").string(),
                                   dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json modes_hz = Json::parse(test::slurp(dir / "run/summary.json"))["transmission"]["natural_frequencies_hz"];
  EXPECT_NEAR(modes_hz[0].get<double>(), 669.44, 0.01);
  EXPECT_NEAR(modes_hz[1].get<double>(), 669.44, 0.01);
  EXPECT_NEAR(modes_hz[2].get<double>(), 682.61, 0.01);
}

// Kinetic and potential energy of the arms and rotors, and the cable's spring [J].
double total_energy(const Plant& plant, const PlantState& state, const CableStepper& stepper) {
  const Eigen::Vector3d theta(state[0], state[1], state[2]), dtheta(state[3], state[4], state[5]);
  const ChainState chain = evaluate_chain(plant.model.geometry, theta, dtheta);
  const Eigen::Vector3d twist = stepper.motor_angle() - theta, rate = stepper.motor_rate();
  return kinetic_energy(plant.model, chain) + potential_energy(plant.model, chain) +
         0.5 * plant.actuator.rotor_inertia.dot(rate.cwiseAbs2()) + 0.5 * plant.transmission->stiffness.dot(twist.cwiseAbs2());
}

TEST(Transmission, WithoutDampingOrFrictionEnergyIsConservedToRk4sOrder) {
  const Plant plant = plant_with({"plant.transmission.stiffness=12500"});
  const auto drift = [&](int substeps) {
    Plant p = plant;
    p.integrator.substeps = substeps;
    PlantState state{0.3, 0.35, 0.4, 0, 0, 0};
    CableStepper stepper(p, state, 1e-3);
    stepper.set_motor(Eigen::Vector3d(0.31, 0.34, 0.4), Eigen::Vector3d::Zero());
    const double start = total_energy(p, state, stepper);
    double largest = 0;
    for (int n = 0; n < 200; ++n) {  // gravity swings the arms for 0.2 s, the cable rings
      stepper.advance(state, Eigen::Vector3d::Zero(), n * 1e-3, 1e-3, {});
      largest = std::max(largest, std::abs(total_energy(p, state, stepper) - start));
    }
    return largest / std::abs(start);
  };
  // 40 substeps a millisecond put the fastest mode at ω h = 0.11: RK4 loses about (ω h)⁶/72 of
  // the oscillation's energy a step.
  const double coarse = drift(40), fine = drift(80), finest = drift(160);
  EXPECT_LT(coarse, 1e-3);
  EXPECT_LT(finest, 1e-6);
  // RK4's order in an oscillator's energy: (ω h)⁶ a step, h⁵ over a fixed time, so half the step
  // loses 1/32 as much (measured: 1.54e-4, 4.81e-6, 1.5e-7).
  EXPECT_GT(coarse / fine, 24) << coarse << " " << fine;
  EXPECT_LT(coarse / fine, 40) << coarse << " " << fine;
  EXPECT_GT(fine / finest, 24) << fine << " " << finest;
  EXPECT_LT(fine / finest, 40) << fine << " " << finest;
}

TEST(Transmission, TheCableSlipsWhenAndOnlyWhenItsTorqueReachesTheCapstansGrip) {
  // A constant torque from rest, gravity off: the cable's torque rings up to about twice the
  // static share. With a grip below that, the first slip is at the first step where the same
  // motion without a grip exceeds it (the two are the same motion, bit for bit, until then).
  Plant free = plant_with({"gravity=0", "plant.transmission.stiffness=12500"});
  Plant gripped = plant_with({"gravity=0", "plant.transmission={\"stiffness\":12500,\"pretension\":2,\"wraps\":2,\"friction_coefficient\":0.15}"});
  const double grip = 2 * 0.12 * 2 * std::tanh(0.15 * std::numbers::pi * 2);
  EXPECT_NEAR(gripped.transmission->grip_torque_Nm, grip, 1e-12);
  const double step = 2e-5;  // one RK4 substep a call
  const PlantState start{0.35, 0.35, 0.35, 0, 0, 0};
  PlantState a = start, b = start;
  CableStepper without(free, a, step), with(gripped, b, step);
  ASSERT_EQ(without.substeps(), 1);
  ASSERT_EQ(with.substeps(), 1);
  const Eigen::Vector3d torque(0.6, 0.0, 0.0);  // joint 1 only
  double exceeds = std::nan("");
  for (int n = 0; n < 2000; ++n) {
    without.advance(a, torque, n * step, step, {});
    with.advance(b, torque, n * step, step, {});
    if (std::isnan(exceeds) && std::abs(without.cable_torque()[0]) > grip) exceeds = (n + 1) * step;
  }
  ASSERT_FALSE(std::isnan(exceeds)) << "the free cable never reached the grip " << grip;
  EXPECT_NEAR(with.first_slip_s(), exceeds, 1e-12);
  EXPECT_GT(with.slip_time_s(), 0);
  EXPECT_GT(with.max_slip_rad(), 0);
  EXPECT_LE(with.cable_torque().cwiseAbs().maxCoeff(), grip * (1 + 1e-12));  // never more than the grip
  EXPECT_TRUE(std::isnan(without.first_slip_s()));
  EXPECT_EQ(without.slip_time_s(), 0);
}

// The shipped cable-driven example (data/cable.json, docs/model.md §2d): its stiffness comes from
// the rope's EA, and its realistic cable tracks the paper's motion as the ideal gear does.
TEST(Transmission, ThePaperScenarioSlipsAtTheTickItsCableFirstExceedsTheGrip) {
  // The paper's scenario on data/cable.json with an undamped cable (τ_c = k (φ − θ), so the
  // largest twist says the largest cable torque) and no grip: its cable torque peaks at 9.035 N·m
  // in the start's first tick and at 9.112 N·m later. A grip between the two (T₀ = 42.6 N,
  // 3 wraps, μ = 0.15: 9.083 N·m) must let the start through and slip first within the tick in
  // which the run without a grip first exceeds it, found here by bisection on the duration.
  const fs::path config = test::kSourceDir / "data/cable.json";
  const std::vector<std::string> free{"plant.transmission=null", R"(plant.transmission={"stiffness": 12500})"};
  auto peak_torque = [&](long ticks) {  // the largest |τ_c| over the first `ticks` [N·m]
    std::vector<std::string> overrides = free;
    overrides.push_back("duration=" + std::to_string(ticks * 1e-3));
    const RunOutcome outcome = simulate(load_config(config, overrides).scenario, nullptr);
    EXPECT_TRUE(outcome.ok) << outcome.error;
    return 12500 * outcome.transmission->max_twist_rad;
  };
  const double grip = 2 * 0.12 * 42.6 * std::tanh(0.15 * std::numbers::pi * 3);
  ASSERT_LT(peak_torque(20), grip);
  long below = 20, above = 1000;  // ticks: not yet exceeded, exceeded
  ASSERT_GT(peak_torque(above), grip);
  while (above - below > 1) {
    const long middle = (below + above) / 2;
    (peak_torque(middle) > grip ? above : below) = middle;
  }
  std::vector<std::string> gripped = free;
  gripped.push_back(R"(plant.transmission={"pretension": 42.6, "wraps": 3, "friction_coefficient": 0.15})");
  gripped.push_back("duration=1");
  const RunOutcome outcome = simulate(load_config(config, gripped).scenario, nullptr);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  ASSERT_TRUE(outcome.transmission.has_value());
  EXPECT_NEAR(outcome.transmission->grip_torque_Nm, grip, 1e-12);
  EXPECT_GT(outcome.transmission->slip_time_s, 0);
  EXPECT_GT(outcome.transmission->first_slip_s, below * 1e-3);
  EXPECT_LE(outcome.transmission->first_slip_s, above * 1e-3 + 1e-12);
}

TEST(Transmission, ASoftCableBreaksTheArmEncodersLoopAndSlowsTheMotorEncoders) {
  // docs/model.md §2d "What it changes" (scripts/cable_study.sh): read on the arm, the cable does
  // not show down to k = 10 N·m/rad and then the loop breaks (lost at k = 3); read on the motor,
  // the error grows steadily as the cable softens, and the loop holds.
  const fs::path config = test::kSourceDir / "data/cable.json";
  auto settled_rms = [&](double k, const std::string& side, bool& ok) {
    const RunOutcome outcome = simulate(load_config(config, {"plant.transmission.cable=null",
                                                             "plant.transmission.stiffness=" + std::to_string(k),
                                                             "sensors.encoder_side=\"" + side + "\""}).scenario,
                                        nullptr);
    ok = outcome.ok;
    return outcome.metrics.settled_rms;
  };
  bool ok = false;
  const RunOutcome gear = simulate(load_config(config, {"plant.transmission=null"}).scenario, nullptr);
  ASSERT_TRUE(gear.ok);
  const double ideal = gear.metrics.settled_rms;  // 0.4255 mm
  EXPECT_NEAR(settled_rms(10, "joint", ok) / ideal, 1.0, 0.01);
  EXPECT_TRUE(ok);
  EXPECT_GT(settled_rms(5, "joint", ok) / ideal, 3.0);
  EXPECT_TRUE(ok);
  settled_rms(3, "joint", ok);
  EXPECT_FALSE(ok);  // a serial singularity at t = 2.18 s: the platform is lost
  double previous = ideal;
  for (const double k : {12500.0, 1000.0, 100.0, 10.0, 3.0}) {
    const double error = settled_rms(k, "motor", ok);
    EXPECT_TRUE(ok) << "k = " << k;
    EXPECT_GT(error, previous) << "k = " << k;
    previous = error;
  }
  EXPECT_GT(previous / ideal, 20.0);  // 13.2 mm at k = 3
}

TEST(Transmission, TheShippedCableDrivenDeviceTracksAsTheIdealGear) {
  const fs::path dir = test::scratch("transmission-example");
  const std::string config = (test::kSourceDir / "data/cable.json").string();
  ASSERT_EQ(test::run("run " + config + " -q --out " + (dir / "cable").string(), dir).exit_code, 0);
  ASSERT_EQ(test::run("run " + config + " --set plant.transmission=null -q --out " + (dir / "gear").string(), dir).exit_code, 0);
  const Json cable = Json::parse(test::slurp(dir / "cable/summary.json")), gear = Json::parse(test::slurp(dir / "gear/summary.json"));
  EXPECT_NEAR(cable["transmission"]["stiffness_Nm_per_rad"][0].get<double>(), 2 * 1.73e4 * 0.12 * 0.12 / 0.04, 1e-6);
  EXPECT_EQ(cable["transmission"]["slip_time_s"], 0);
  const double a = cable["tracking_error_m"]["settled_rms"], b = gear["tracking_error_m"]["settled_rms"];
  EXPECT_NEAR(a / b, 1, 0.01) << a << " vs " << b;
}

TEST(Transmission, TheConfigIsCheckedAndTheSummarySaysTheModes) {
  const fs::path dir = test::scratch("transmission-config");
  std::string rotor;
  for (const std::string& o : kRotor) rotor += " --set " + o;
  // No rotor: no body for the cable to join.
  test::Result r = test::run("validate " + test::kPaper + " --set plant.transmission.stiffness=12500", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("plant.transmission: needs plant.actuator.rotor_inertia > 0"), std::string::npos) << r.err;
  r = test::run("validate " + test::kPaper + rotor + " --set plant.transmission.stiffness=12500 --set plant.integrator.method=dopri5", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("needs plant.integrator.method rk4"), std::string::npos) << r.err;
  r = test::run("validate " + test::kPaper + rotor + " --set plant.transmission.stiffness=-1", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("plant.transmission.stiffness"), std::string::npos) << r.err;
  // A run: the modes at the initial pose, the substeps they need, the twist.
  r = test::run("run " + test::kPaper + rotor + " --set plant.transmission.stiffness=12500 --set duration=0.2 -q --out " +
                    (dir / "run").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json t = Json::parse(test::slurp(dir / "run/summary.json"))["transmission"];
  const double fastest = t["natural_frequencies_hz"][2];
  EXPECT_EQ(t["substeps"].get<int>(), static_cast<int>(std::ceil(2 * std::numbers::pi * fastest * 1e-3 / 0.2)));
  EXPECT_GT(t["natural_frequency_hz"].get<double>(), 500);  // the cable's 12500 N·m/rad on 8e-4 kg·m² alone: 629 Hz
  EXPECT_GT(t["max_twist_rad"].get<double>(), 1e-5);
  EXPECT_TRUE(t["first_slip_s"].is_null());
  EXPECT_TRUE(t["grip_torque_Nm"].is_null());
  // The paper's start asks for more than a weak capstan grips: slip, said in the summary and on the console.
  r = test::run("run " + test::kPaper + rotor + " --set 'plant.transmission={\"stiffness\":12500,\"pretension\":20,\"wraps\":3,"
                "\"friction_coefficient\":0.15}' --set duration=0.5 --out " + (dir / "slip").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("warning: the cable slipped on the pinion from t = "), std::string::npos) << r.out;
  const Json slip = Json::parse(test::slurp(dir / "slip/summary.json"))["transmission"];
  EXPECT_NEAR(slip["grip_torque_Nm"].get<double>(), 2 * 0.12 * 20 * std::tanh(0.15 * std::numbers::pi * 3), 1e-9);
  EXPECT_GT(slip["slip_time_s"].get<double>(), 0);
  EXPECT_LT(slip["first_slip_s"].get<double>(), 0.01);
  // A motor-side encoder on a run: accepted, and the controller sees the motor's angle.
  r = test::run("run " + test::kPaper + rotor + " --set plant.transmission.stiffness=12500 --set sensors.encoder_side=motor "
                "--set sensors.encoder_counts_per_rev=4096 --set duration=0.2 -q --out " + (dir / "motor").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
}  // namespace delta
