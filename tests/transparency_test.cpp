// `delta-sim transparency` (docs/haptics.md "Transparency") against answers known without it: a
// device of no mass and no friction makes the hand feel the rendered spring through the
// controller's sample-and-hold, exactly; a device's Coulomb friction is felt as the force its
// power balance gives; without compensation the felt mass is the linearised apparent mass; and
// inertia compensation renders a 200 N/m spring to 10 Hz within ±1 dB and ±10° at 10 kHz (not
// at 1 kHz: the estimate's delay). Also the chirp trajectory's derivatives, the files, the Bode
// figure's data and the refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/commands/sweep.hpp"
#include "delta/design/transparency.hpp"
#include "delta/errors.hpp"
#include "delta/io/csv.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/plot/plot.hpp"
#include "delta/sim/trajectory.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using namespace delta::test;

const std::filesystem::path kImpedanceConfig = kSourceDir / "data" / "impedance.json";

LoadedConfig device(const std::vector<std::string>& overrides = {}) { return load_config(kImpedanceConfig, overrides); }

TEST(Chirp, ItsVelocityAndAccelerationAreThePositionsDerivatives) {
  // Logarithmic and linear, through the ramp and the sweep and after it: central differences of
  // the position against the closed-form velocity and acceleration.
  for (const bool logarithmic : {true, false}) {
    const ChirpTrajectory chirp(Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(0.003, 0.001, 0), 0.5, 20, 4.0, 1.0, logarithmic);
    const double h = 1e-5;
    for (const double t : {0.3, 0.9, 1.7, 3.2, 3.99, 5.5}) {
      const CartesianSample before = chirp.cartesian(t - h), here = chirp.cartesian(t), after = chirp.cartesian(t + h);
      const Eigen::Vector3d velocity = (after.position - before.position) / (2 * h);
      const Eigen::Vector3d acceleration = (after.position - 2 * here.position + before.position) / (h * h);
      EXPECT_LT((velocity - here.velocity).norm(), 1e-6 * (1 + here.velocity.norm())) << "t = " << t;
      EXPECT_LT((acceleration - here.acceleration).norm(), 2e-3 * (1 + here.acceleration.norm())) << "t = " << t;
    }
    EXPECT_DOUBLE_EQ(chirp.frequency_hz(10.0), 20.0);
    EXPECT_DOUBLE_EQ(chirp.frequency_hz(0.0), 0.5);
    EXPECT_NEAR(chirp.frequency_hz(2.0), logarithmic ? std::sqrt(0.5 * 20) : 10.25, 1e-9);
    // From rest: no jump in position or velocity at t = 0.
    EXPECT_EQ(chirp.cartesian(0).position, Eigen::Vector3d(0.2, 0, 0));
    EXPECT_EQ(chirp.cartesian(0).velocity, Eigen::Vector3d::Zero());
  }
}

TEST(Transparency, AMasslessFrictionlessDeviceIsFeltAsTheSampledSpring) {
  // No device mass (1 mg parts: the model needs some), friction or gravity: the controller's force is all there is between the hand
  // and the spring, so the hand feels the rendered K/(jω) through the zero-order hold of the
  // sampled position: Z = K/(jω) · e^{−jωT/2} sin(ωT/2)/(ωT/2). Within 0.5 % in magnitude and
  // 0.05° at every frequency from 0.1 to 30 Hz, along x and a direction off the axes, and felt
  // mass, friction and damping of free space 0.
  const LoadedConfig config = device({R"(plant.masses={"platform": 1e-6, "long_rod": 1e-6, "short_rod": 1e-6, "half_disk": 1e-6})",
                                         R"(plant.actuator={"viscous_friction": 0, "coulomb_friction": 0})", "gravity=0",
                                         R"(controller.compensation={"gravity": false, "friction": false})"});
  TransparencyRequest request;
  request.compare = false;
  request.frequencies = 5;
  request.directions = {Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 0.6, 0.8)};
  const TransparencyOutcome outcome = measure_transparency(config, request);
  ASSERT_TRUE(outcome.ok()) << outcome.summary.dump();
  const double tick = config.scenario.controller.period_s, stiffness = 200;
  for (const AxisTransparency& axis : outcome.compensated) {
    ASSERT_EQ(axis.points.size(), 5u);
    for (const ImpedancePoint& p : axis.points) {
      const double omega = 2 * std::numbers::pi * p.frequency_hz, half = omega * tick / 2;
      const std::complex<double> expected = stiffness / std::complex<double>(0, omega) * std::polar(std::sin(half) / half, -half);
      EXPECT_NEAR(std::abs(p.felt) / std::abs(expected), 1.0, 5e-3) << axis.direction.transpose() << " at " << p.frequency_hz << " Hz";
      EXPECT_NEAR(std::arg(p.felt / expected) * 180 / std::numbers::pi, 0.0, 0.05) << axis.direction.transpose() << " at " << p.frequency_hz << " Hz";
    }
    EXPECT_NEAR(axis.free_space.mass_kg, 0.0, 1e-4);
    EXPECT_NEAR(axis.free_space.friction_N, 0.0, 1e-4);
    EXPECT_NEAR(axis.free_space.damping_Ns_per_m, 0.0, 1e-3);
  }
}

// A measurement whose frequency test is one 10 Hz sine: the free-space fit is what is tested.
TransparencyOutcome free_space_only(const LoadedConfig& config) {
  TransparencyRequest request;
  request.frequencies = 1;
  request.low_hz = request.high_hz = 10;
  request.compare = false;
  return measure_transparency(config, request);
}

// The joints' Coulomb friction felt by a handle held on the line n at the rest pose: the power
// f_c Σ|θ̇_j| = f_c ‖J⁻¹ n‖₁ v over the speed v [N].
double line_friction(const LoadedConfig& config, const Eigen::Vector3d& direction) {
  const double coulomb = config.scenario.plant.actuator.coulomb_friction[0];
  EXPECT_GT(coulomb, 0);
  const Eigen::Matrix3d j = jacobian(config.scenario.plant.model.geometry, config.scenario.initial.theta);
  return coulomb * (j.inverse() * direction).lpNorm<1>();
}

TEST(Transparency, AKnownCoulombFrictionIsFeltAsItsPowerBalancesForce) {
  // Joint friction f_c sign(θ̇) against a handle moving along n at speed v takes the power
  // f_c Σ|θ̇_j| = f_c ‖J⁻¹ n‖₁ v: the hand feels f = f_c ‖J⁻¹ n‖₁ if the handle keeps to n.
  // Without compensation, within 3 %, with a stiff grip (10⁵ N/m) and a sharp friction law (tanh
  // over 0.001 rad/s): ‖J⁻¹ n‖₁ is the rest pose's, and it changes along the ±10 mm stroke, whose
  // fast part the fit (over sliding samples) weighs. The shipped grip and law: the next test.
  const LoadedConfig config = device({R"(controller.compensation={"friction": false})", "plant.hand.stiffness=1e5",
                                      "plant.hand.damping=40", "plant.actuator.coulomb_velocity=0.001"});
  const TransparencyOutcome outcome = free_space_only(config);
  ASSERT_TRUE(outcome.ok());
  for (std::size_t a = 0; a < outcome.compensated.size(); ++a) {
    const AxisTransparency& axis = outcome.compensated[a];
    const double expected = line_friction(config, axis.direction);
    EXPECT_NEAR(axis.free_space.friction_N / expected, 1.0, 0.03) << axis.direction.transpose() << ": " << axis.free_space.friction_N << " N";
  }
}

TEST(Transparency, TheShippedGripFeelsTheJointsCoulombFrictionWhileTheHandleSlides) {
  // data/impedance.json as shipped (its 200 N/m grip, its friction law's 0.01 rad/s smoothing),
  // without friction compensation. Along each axis the handle keeps to the line (by symmetry along
  // x; within microns along y and z), so the friction felt while it slides is f_c ‖J⁻¹ n‖₁ (0.5045
  // N along x). Near each reversal the soft grip holds it still, where the friction is static and
  // lower: a fit over the whole motion read 0.412 N along x (18 % low), and 15 % and 20 % low
  // along y and z. The fit is over sliding samples; the energy lost per metre of path, less the
  // fitted damping's share, checks it.
  const LoadedConfig config = load_config(kImpedanceConfig, {R"(controller.compensation={"gravity": true, "friction": false})"});
  const TransparencyOutcome outcome = free_space_only(config);
  ASSERT_TRUE(outcome.ok());
  for (const AxisTransparency& axis : outcome.compensated) {
    const double expected = line_friction(config, axis.direction);
    EXPECT_NEAR(axis.free_space.friction_N / expected, 1.0, 0.03) << axis.direction.transpose() << ": " << axis.free_space.friction_N
                                                                  << " N against " << expected << " N";
    EXPECT_NEAR(axis.free_space.friction_from_energy_N / axis.free_space.friction_N, 1.0, 0.05)
        << axis.direction.transpose() << ": by energy " << axis.free_space.friction_from_energy_N << " N";
  }
  EXPECT_NEAR(outcome.compensated[0].free_space.friction_N, 0.5045, 0.015);
}

TEST(Transparency, ASaturatedFreeSpaceMotionGivesNoFeltMass) {
  // data/impedance.json with inertia compensation at 1 kHz and its 100 Hz acceleration estimate:
  // the loop is unstable and the free-space motions along x reach the torque limit. A fit of such
  // a run read −0.016 kg as a "felt mass"; now nothing is reported, with the reason.
  TransparencyRequest request;
  request.frequencies = 1;
  request.low_hz = request.high_hz = 10;
  request.compare = false;
  request.directions = {Eigen::Vector3d::UnitX()};
  const TransparencyOutcome outcome = measure_transparency(device({"controller.compensation.inertia=true"}), request);
  ASSERT_EQ(outcome.compensated.size(), 1u);
  const AxisTransparency& x = outcome.compensated[0];
  EXPECT_TRUE(x.saturated);
  EXPECT_TRUE(std::isnan(x.free_space.mass_kg)) << x.free_space.mass_kg;
  EXPECT_TRUE(std::isnan(x.free_space.friction_N)) << x.free_space.friction_N;
  EXPECT_NE(x.free_space_note.find("a motor reached its torque limit in the free-space motions"), std::string::npos) << x.free_space_note;
  EXPECT_TRUE(outcome.summary["felt_mass_kg"][0].is_null());
  EXPECT_EQ(outcome.summary["free_space_note"][0].get<std::string>(), x.free_space_note);
}

TEST(Transparency, TheApparentMassOverTheStrokeSaysWhenAFeltMassIsNoSingleNumber) {
  // A device of a lab's own (base 0.15, platform 0.05, arm 0.10, rods 0.30 m, platform 0.3 kg):
  // along x its apparent mass changes by ±28 % over the ±10 mm free-space stroke, so one fitted
  // mass has no single right answer, and the summary says by how much. The shipped device: ±4.3 %
  // along x, under the ±5 % that is warned of.
  TransparencyRequest request;
  request.frequencies = 1;
  request.low_hz = request.high_hz = 10;
  request.compare = false;
  const TransparencyOutcome own = measure_transparency(
      device({"geometry.base_radius=0.15", "geometry.platform_radius=0.05", "geometry.disk_radius=0.10", "geometry.rod_length=0.30",
              "plant.masses.platform=0.3"}),
      request);
  ASSERT_EQ(own.apparent_mass_stroke.size(), 3u);
  const StrokeMass& x = own.apparent_mass_stroke[0];
  EXPECT_GT(x.variation(), 0.2);
  EXPECT_LE(x.least_kg, own.apparent_mass_kg[0]);
  EXPECT_GE(x.largest_kg, own.apparent_mass_kg[0]);
  // The summary states it.
  EXPECT_NEAR(own.summary["apparent_mass_stroke_kg"][0]["variation"].get<double>(), x.variation(), 1e-12);
  const TransparencyOutcome shipped = measure_transparency(device(), request);
  for (const StrokeMass& m : shipped.apparent_mass_stroke) EXPECT_LT(m.variation(), kStrokeMassVariation);
}

// The issue's targets at 10 kHz (about 30 s under ASan, so that pass leaves it out: its code
// paths are the Transparency.* tests there; scripts/setup.sh).
TEST(TransparencyTargets, FrictionAndInertiaCompensationTakeTheDeviceAway) {
  // data/impedance.json's device. Without compensation: the felt mass is the linearised apparent
  // mass 1/(nᵀ J M⁻¹ Jᵀ n) within 3 % (the fit spans ±10 mm of a curved map), and the friction at least 0.25 N. With the exact model's
  // friction and inertia at 10 kHz: felt mass and friction under 2 % of that, and the spring
  // within ±1 dB and ±10° to 10 Hz. The same inertia compensation at 1 kHz misses by more than
  // 6 dB: the acceleration estimate's delay is negative damping m ω² τ (docs/haptics.md).
  // x and z (y is z's mirror image), 1 to 10 Hz (the low frequencies are the massless test's).
  // The device without compensation is measured beside the 1 kHz run (the same device).
  TransparencyRequest request;
  request.frequencies = 4;
  request.low_hz = 1;
  request.high_hz = 10;
  request.directions = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()};
  const TransparencyOutcome slow = measure_transparency(device({"controller.compensation.inertia=true"}), request);
  request.compare = false;
  const TransparencyOutcome fast =
      measure_transparency(device({"controller.period=0.0001", "controller.compensation.inertia=true",
                                   "controller.compensation.acceleration_cutoff_hz=3000"}),
                           request);
  ASSERT_TRUE(fast.ok()) << fast.summary.dump();
  ASSERT_EQ(slow.uncompensated.size(), 2u);
  for (std::size_t a = 0; a < 2; ++a) {
    const AxisTransparency &with = fast.compensated[a], &without = slow.uncompensated[a];
    EXPECT_NEAR(without.free_space.mass_kg / slow.apparent_mass_kg[a], 1.0, 0.03) << a;
    EXPECT_GT(without.free_space.friction_N, 0.25) << a;
    EXPECT_LT(std::abs(with.free_space.mass_kg), 0.02 * without.free_space.mass_kg) << a;
    EXPECT_LT(std::abs(with.free_space.friction_N), 0.02 * without.free_space.friction_N) << a;
    EXPECT_LT(with.max_error_db_to_10hz, 1.0) << a;
    EXPECT_LT(with.max_error_deg_to_10hz, 10.0) << a;
    EXPECT_GT(without.max_error_db_to_10hz, 6.0) << a;
    EXPECT_GT(slow.compensated[a].max_error_db_to_10hz, 6.0) << a;  // 1 kHz inertia compensation
  }
}

TEST(Transparency, TheCommandWritesItsFilesAndTheBodeFigureDrawsThem) {
  const std::filesystem::path dir = scratch("transparency");
  const Result result = run("transparency " + kImpedanceConfig.string() + " --axis x --axis 0,3,4 --frequencies 4 --band 1,30 --out " + (dir / "t").string(), dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("felt mass [kg]"), std::string::npos) << result.out;
  const nlohmann::json summary = read_json_file(dir / "t" / "transparency-summary.json");
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["axes"][0], "x");
  EXPECT_NEAR(summary["directions"][1][2].get<double>(), 0.8, 1e-12);  // 0,3,4 normalised
  EXPECT_EQ(summary["felt_mass_kg"].size(), 2u);
  EXPECT_EQ(summary["uncompensated"]["felt_friction_N"].size(), 2u);
  EXPECT_EQ(summary["compensation"]["friction"], true);
  // 2 directions × (as configured, without) × 4 frequencies.
  const CsvRecords table = read_csv_records(dir / "t" / "transparency.csv");
  EXPECT_EQ(table.header, transparency_columns());
  ASSERT_EQ(table.rows.size(), 16u);
  const std::vector<Figure> figures = transparency_figures(table);
  ASSERT_EQ(figures.size(), 1u);
  // Per direction: felt, felt without, rendered: 6 data blocks of 4 rows each.
  const std::string& script = figures[0].commands;
  EXPECT_NE(script.find("$t5 << EOD"), std::string::npos);
  EXPECT_EQ(script.find("$t6 << EOD"), std::string::npos);
  EXPECT_NE(script.find("'along x'"), std::string::npos);
  EXPECT_NE(script.find("'along (0, 0.6, 0.8)'"), std::string::npos);
  const std::size_t first = script.find("$t0 << EOD\n") + 11;
  EXPECT_EQ(std::count(script.begin() + static_cast<std::ptrdiff_t>(first),
                       script.begin() + static_cast<std::ptrdiff_t>(script.find("EOD\n", first)), '\n'),
            4);
}

TEST(Transparency, RunsThatLoseTheHandleAreNamedAndTheRestIsWritten) {
  // A 10 Hz acceleration estimate loses the handle (a singularity): those runs' numbers are null,
  // each failure has a line saying which run and why, the rest is written, exit 1.
  const std::filesystem::path dir = scratch("transparency-failed");
  const Result result = run("transparency " + kImpedanceConfig.string() +
                                " --axis x --frequencies 3 --band 1,30 --set controller.compensation.inertia=true"
                                " --set controller.compensation.acceleration_cutoff_hz=10 --out " + (dir / "t").string(), dir);
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_NE(result.err.find("x, the free-space motion at 0.5 Hz: t = "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("runs failed (their numbers are null; the rest is written)"), std::string::npos) << result.err;
  const nlohmann::json summary = read_json_file(dir / "t" / "transparency-summary.json");
  EXPECT_EQ(summary["status"], "failed");
  EXPECT_TRUE(summary["felt_mass_kg"][0].is_null());
  EXPECT_GT(summary["uncompensated"]["felt_mass_kg"][0].get<double>(), 0.4);  // measured without the compensation
  EXPECT_EQ(summary["failures"].size(), summary["failed_runs"].get<std::size_t>());
}

TEST(Transparency, WhatItCannotMeasureIsRefusedInOneLine) {
  const std::filesystem::path dir = scratch("transparency-refusals");
  struct Case {
    std::string arguments, expected;
  };
  const std::string wall = (kSourceDir / "data" / "wall.json").string(), config = kImpedanceConfig.string();
  for (const Case& c : {Case{wall, "transparency measures the impedance controller"},
                        Case{config + " --set plant.hand=null", "plant.hand: missing"},
                        Case{config + " --axis w", "--axis w: expected x, y, z or a direction X,Y,Z"},
                        Case{config + " --axis 0,0,0", "--axis 0,0,0: expected"},
                        Case{config + " --band 10,1", "expected LOW,HIGH with LOW <= HIGH"}}) {
    const Result result = run("transparency " + c.arguments + " --out " + (dir / "t").string(), dir);
    EXPECT_EQ(result.exit_code, 2) << c.arguments;
    EXPECT_NE(result.err.find(c.expected), std::string::npos) << c.arguments << ": " << result.err;
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "t" / "transparency.csv")) << c.arguments;
  }
}

TEST(TransparencySweep, EachPointIsMeasuredResumedAndMergedByItsRequest) {
  // A sweep with `transparency`: each point's folder holds its measurement, results.csv its
  // numbers per axis; a second invocation measures nothing again, another request measures
  // again, two shards merge into the same rows, and a base that is no impedance controller
  // is refused before anything runs.
  const std::filesystem::path dir = scratch("transparency-sweep");
  const std::string sweep = R"({"base": ")" + kImpedanceConfig.string() +
                            R"(", "parameters": {"controller.compensation.friction": [false, true]}, "transparency": {"axes": ["x"], "frequencies": 1, "band": [10, 10], "compare": false}})";
  write(dir, "sweep.json", sweep);
  auto in = [&](const std::string& name) { return (dir / name).string(); };
  const Result first = run("sweep " + in("sweep.json") + " --out " + in("all"), dir);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const CsvRecords results = read_csv_records(dir / "all" / "results.csv");
  const std::vector<std::string> header{"run", "status", "controller.compensation.friction", "felt_mass_kg_x", "felt_friction_N_x",
                                        "max_error_db_to_10hz_x", "max_error_deg_to_10hz_x", "wall_time_s", "error"};
  EXPECT_EQ(results.header, header);
  ASSERT_EQ(results.rows.size(), 2u);
  const double without = std::stod(results.rows[0][4]), with = std::stod(results.rows[1][4]);
  EXPECT_GT(without, 0.25);  // the device's Coulomb friction, felt
  EXPECT_LT(with, 0.05 * without);
  const nlohmann::json measured = read_json_file(dir / "all" / "run-0000" / "transparency-summary.json");
  EXPECT_NEAR(measured["felt_friction_N"][0].get<double>(), without, 1e-12 * without);
  EXPECT_TRUE(measured.contains("config_hash"));
  EXPECT_TRUE(std::filesystem::exists(dir / "all" / "run-0001" / "transparency.csv"));
  const Result again = run("sweep " + in("sweep.json") + " --out " + in("all"), dir);
  EXPECT_NE(again.err.find("2 of 2 runs already complete"), std::string::npos) << again.err;
  std::string other = sweep;
  other.replace(other.find(R"("band": [10, 10])"), 16, R"("band": [5, 5.0])");
  write(dir, "other.json", other);
  const Result remeasured = run("sweep " + in("other.json") + " --out " + in("all"), dir);
  EXPECT_EQ(remeasured.err.find("already complete"), std::string::npos) << remeasured.err;
  ASSERT_EQ(run("sweep " + in("sweep.json") + " --shard 0/2 --out " + in("a"), dir).exit_code, 0);
  ASSERT_EQ(run("sweep " + in("sweep.json") + " --shard 1/2 --out " + in("b"), dir).exit_code, 0);
  const Result merged = run("sweep --merge " + in("a") + " " + in("b") + " --out " + in("merged"), dir);
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  const CsvRecords joined = read_csv_records(dir / "merged" / "results.csv");
  ASSERT_EQ(joined.rows.size(), 2u);
  for (std::size_t r = 0; r < 2; ++r) {
    for (std::size_t c = 0; c < 7; ++c) EXPECT_EQ(joined.rows[r][c], results.rows[r][c]) << r << " " << c;
  }
  std::string wall = sweep;
  wall.replace(wall.find(kImpedanceConfig.string()), kImpedanceConfig.string().size(), (kSourceDir / "data/wall.json").string());
  wall.replace(wall.find("controller.compensation.friction"), 32, "controller.wall.stiffness");
  wall.replace(wall.find("[false, true]"), 13, "[500, 1000]");
  write(dir, "wall.json", wall);
  const Result refused = run("sweep " + in("wall.json") + " --out " + in("refused"), dir);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("transparency measures the impedance controller with a hand"), std::string::npos) << refused.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "refused" / "results.csv"));
  // Its results draw as any sweep's, by the metric's name.
  SweepPlotOptions plot;
  plot.metric = "felt_friction_N_x";
  plot.x = "controller.compensation.friction";
  const std::vector<Figure> figures = sweep_figures(results, plot);
  EXPECT_EQ(figures.size(), 1u);
  // The shipped example reads: three points of model error, measured along x.
  const SweepDefinition example = read_sweep(kSourceDir / "examples/transparency-sweep.json");
  EXPECT_EQ(SweepPoints(example).size(), 3u);
  EXPECT_EQ(example.transparency["axes"], nlohmann::json::array({"x"}));
}

}  // namespace
}  // namespace delta
