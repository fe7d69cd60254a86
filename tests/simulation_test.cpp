// Closed-loop runs: the paper's < 3 mm, the error dynamics with a perfect model, PD versus
// computed torque, energy conservation, integrator order, sensors, and replay.
#include "delta/loop/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using test::RecordingSink;
const std::string kPaper = std::string(DELTA_SOURCE_DIR) + "/data/paper.json";

// Total energy T + V of the plant at each logged row (ideal sensors: logged = true state).
std::vector<double> energies(const Scenario& scenario, const std::vector<LogRow>& rows) {
  std::vector<double> e;
  for (const LogRow& row : rows) {
    const ChainState chain = evaluate_chain(scenario.plant.model.geometry, row.theta, row.dtheta);
    double kinetic = kinetic_energy(scenario.plant.model, chain) +
                     0.5 * row.dtheta.dot(scenario.plant.actuator.rotor_inertia.cwiseProduct(row.dtheta));
    e.push_back(kinetic + potential_energy(scenario.plant.model, chain));
  }
  return e;
}

double relative_energy_drift(const Scenario& scenario, const std::vector<LogRow>& rows) {
  const std::vector<double> e = energies(scenario, rows);
  double max_kinetic = 0, drift = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const ChainState chain = evaluate_chain(scenario.plant.model.geometry, rows[k].theta, rows[k].dtheta);
    max_kinetic = std::max(max_kinetic, kinetic_energy(scenario.plant.model, chain));
    drift = std::max(drift, std::abs(e[k] - e[0]));
  }
  return drift / max_kinetic;  // docs/model.md §1: relative to the largest kinetic energy of the run
}

// The mechanism coasting without gravity or torque from an initial velocity, on top of `extra`.
std::vector<std::string> coasting(const std::string& duration, std::vector<std::string> extra) {
  std::vector<std::string> overrides{"gravity=0", "controller.type=\"none\"", "duration=" + duration,
                                     "initial.dtheta=[1.5,-1.0,0.8]", "plant.integrator.method=\"dopri5\""};
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  return overrides;
}

TEST(Simulation, PaperScenarioSettlesBelowThreeMillimetres) {
  const LoadedConfig config = load_config(kPaper);
  check_scenario(config.scenario);
  const RunOutcome outcome = simulate(config.scenario, nullptr);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  EXPECT_EQ(outcome.steps, 5000);
  // The paper: errors "converge to a value less than 3 mm" (rigid plant, lumped 2/3 model).
  EXPECT_LT(outcome.metrics.settled_max, 3e-3);
  // Model mismatch leaves a visible error: this is not a perfect-model run.
  EXPECT_GT(outcome.metrics.settled_max, 1e-5);
  std::printf("paper scenario: settled max %.4f mm, settled rms %.4f mm\n",
              1e3 * outcome.metrics.settled_max, 1e3 * outcome.metrics.settled_rms);
}

TEST(Simulation, PerfectModelErrorDecaysAsTheErrorDynamicsPredict) {
  // Plant = the controller's model: ë + K_d ė + K_p e = 0 up to the 1 ms zero-order hold.
  // ζ ω_n = K_d/2 = 5 1/s, so the initial error (~0.1 m) decays by e^-10 by t = 2 s.
  const LoadedConfig config = load_config(kPaper, {"plant.model=\"lumped\""});
  const RunOutcome outcome = simulate(config.scenario, nullptr);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  EXPECT_LT(outcome.metrics.settled_max, 2e-5);  // well below 0.1 mm (ZOH lag ~0.015 mm)
  const LoadedConfig rigid = load_config(kPaper);
  EXPECT_LT(outcome.metrics.settled_max, 0.1 * simulate(rigid.scenario, nullptr).metrics.settled_max);
  std::printf("perfect model: settled max %.3g mm\n", 1e3 * outcome.metrics.settled_max);
}

TEST(Simulation, ComputedTorqueBeatsPdWithTheSameNominalBandwidth) {
  // PD gains = the computed-torque gains times the model's inertia at home, per joint
  // (K_p = 1900 M̂_ii(0) N·m/rad, K_d = 10 M̂_ii(0) N·m·s/rad), as in data/paper-pd.json.
  const LoadedConfig ct = load_config(kPaper);
  const ChainState home = evaluate_chain(ct.scenario.controller.model.geometry, Eigen::Vector3d::Zero());
  const Eigen::Vector3d inertia = mass_matrix(ct.scenario.controller.model, home).diagonal();
  auto list = [](const Eigen::Vector3d& v) {
    std::ostringstream out;
    out.precision(17);
    out << '[' << v[0] << ',' << v[1] << ',' << v[2] << ']';
    return out.str();
  };
  const LoadedConfig pd = load_config(kPaper, {"controller.type=\"pd\"", "controller.kp=" + list(1900 * inertia),
                                               "controller.kd=" + list(10 * inertia)});
  const RunOutcome ct_outcome = simulate(ct.scenario, nullptr);
  const RunOutcome pd_outcome = simulate(pd.scenario, nullptr);
  ASSERT_TRUE(ct_outcome.ok && pd_outcome.ok) << ct_outcome.error << pd_outcome.error;
  const double ratio = pd_outcome.metrics.settled_max / ct_outcome.metrics.settled_max;
  std::printf("PD gains kp = %s, kd = %s\n", list(1900 * inertia).c_str(), list(10 * inertia).c_str());
  std::printf("settled max: pd %.3f mm, computed torque %.3f mm, ratio %.1f; settled rms ratio %.1f\n",
              1e3 * pd_outcome.metrics.settled_max, 1e3 * ct_outcome.metrics.settled_max, ratio,
              pd_outcome.metrics.settled_rms / ct_outcome.metrics.settled_rms);
  EXPECT_GT(ratio, 3.0);
}

TEST(Simulation, EnergyIsConservedWithoutGravityTorqueOrFriction) {
  // Zero gravity, no torque, an initial velocity: T is constant. Tight tolerance (docs/model.md §1: drift
  // < 1e-6 relative over 1 s).
  const LoadedConfig config = load_config(
      kPaper, coasting("1", {"plant.integrator.abs_tol=1e-12", "plant.integrator.rel_tol=1e-12"}));
  RecordingSink sink;
  const RunOutcome outcome = simulate(config.scenario, &sink);
  ASSERT_TRUE(outcome.ok) << outcome.error;
  const double drift = relative_energy_drift(config.scenario, sink.rows);
  std::printf("energy drift, zero gravity, 1 s, dopri5 1e-12: %.3g\n", drift);
  EXPECT_LT(drift, 1e-6);
  // The motion is not trivial: the arms moved.
  EXPECT_GT((sink.rows.back().theta - sink.rows.front().theta).norm(), 0.1);
}

TEST(Simulation, EnergyIsConservedUnderGravityBeforeTheSingularity) {
  // Released from rest under gravity the mechanism falls toward a parallel singularity
  // (~0.35 s); until then T + V is constant. The default RK4 holds it to 1e-6 as well.
  for (const std::string method : {"\"dopri5\"", "\"rk4\""}) {
    const LoadedConfig config = load_config(
        kPaper, {"controller.type=\"none\"", "duration=0.2", "plant.integrator.method=" + method,
                 "plant.integrator.abs_tol=1e-12", "plant.integrator.rel_tol=1e-12"});
    RecordingSink sink;
    const RunOutcome outcome = simulate(config.scenario, &sink);
    ASSERT_TRUE(outcome.ok) << outcome.error;
    const double drift = relative_energy_drift(config.scenario, sink.rows);
    std::printf("energy drift under gravity, 0.2 s, %s: %.3g\n", method.c_str(), drift);
    EXPECT_LT(drift, 1e-6);
  }
}

TEST(Simulation, FreeReleaseReachesAParallelSingularityAndStopsWithAReason) {
  const LoadedConfig config = load_config(kPaper, {"controller.type=\"none\"", "duration=1"});
  RecordingSink sink;
  const RunOutcome outcome = simulate(config.scenario, &sink);
  ASSERT_FALSE(outcome.ok);
  EXPECT_NE(outcome.error.find("singularity"), std::string::npos) << outcome.error;
  EXPECT_LT(outcome.simulated_s, 0.5);
  EXPECT_GT(outcome.simulated_s, 0.2);
  EXPECT_GE(static_cast<long>(sink.rows.size()), outcome.steps);  // rows up to the failure
}

TEST(Simulation, Rk4ErrorFallsAtFourthOrder) {
  // Global error against a tight RKF78 reference: halving the step divides it by ~2⁴ = 16.
  auto final_state = [](const std::vector<std::string>& integrator) {
    std::vector<std::string> overrides{"controller.type=\"none\"", "duration=0.2", "controller.period=0.01"};
    overrides.insert(overrides.end(), integrator.begin(), integrator.end());
    RecordingSink sink;
    const RunOutcome outcome = simulate(load_config(kPaper, overrides).scenario, &sink);
    EXPECT_TRUE(outcome.ok) << outcome.error;
    return sink.rows.back().theta;
  };
  const Eigen::Vector3d reference = final_state({"plant.integrator.method=\"rkf78\"",
                                                 "plant.integrator.abs_tol=1e-14", "plant.integrator.rel_tol=1e-14"});
  std::vector<double> errors;
  for (int substeps : {1, 2, 4}) {
    errors.push_back((final_state({"plant.integrator.substeps=" + std::to_string(substeps)}) - reference).norm());
  }
  for (std::size_t k = 0; k + 1 < errors.size(); ++k) {
    const double ratio = errors[k] / errors[k + 1];
    std::printf("rk4 error %.3g -> %.3g, ratio %.1f\n", errors[k], errors[k + 1], ratio);
    EXPECT_GT(ratio, 12.0);
    EXPECT_LT(ratio, 20.0);
  }
}

TEST(Simulation, SameSeedSameLogDifferentSeedDifferentLog) {
  const std::vector<std::string> noisy{"duration=0.5", "sensors.theta_noise_std=1e-4",
                                       "sensors.tau_noise_std=1e-3", "sensors.encoder_counts_per_rev=40000"};
  auto run = [&](int seed) {
    std::vector<std::string> overrides = noisy;
    overrides.push_back("sensors.seed=" + std::to_string(seed));
    RecordingSink sink;
    EXPECT_TRUE(simulate(load_config(kPaper, overrides).scenario, &sink).ok);
    std::vector<double> flat;
    for (const LogRow& row : sink.rows) {
      double values[22];
      flatten(row, values);
      flat.insert(flat.end(), values, values + 22);
    }
    return flat;
  };
  const std::vector<double> a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);  // bit for bit
  EXPECT_NE(a, c);
}

TEST(Simulation, EncoderQuantizesTheSensedAngle) {
  const long counts = 4096;
  RecordingSink sink;
  const LoadedConfig config =
      load_config(kPaper, {"duration=0.2", "sensors.encoder_counts_per_rev=" + std::to_string(counts)});
  ASSERT_TRUE(simulate(config.scenario, &sink).ok);
  const double count = 2 * M_PI / counts;
  for (const LogRow& row : sink.rows) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::remainder(row.theta[i], count), 0.0, 1e-12);
  }
}

TEST(Simulation, OpenLoopReplayOfLoggedTorquesReproducesTheRun) {
  // Torques logged by a computed-torque run, replayed open loop on the same plant, give the
  // same motion (same zero-order hold, same integrator), up to the growth of rounding.
  const LoadedConfig closed = load_config(kPaper, {"duration=0.5"});
  RecordingSink sink;
  ASSERT_TRUE(simulate(closed.scenario, &sink).ok);
  LoadedConfig open = load_config(kPaper, {"duration=0.5"});
  open.scenario.controller.type = ControllerType::open_loop;
  for (const LogRow& row : sink.rows) {
    open.scenario.controller.open_loop.times_s.push_back(row.t);
    open.scenario.controller.open_loop.torques_Nm.push_back(row.tau);
  }
  RecordingSink replay;
  ASSERT_TRUE(simulate(open.scenario, &replay).ok);
  double worst = 0;
  for (std::size_t k = 0; k < sink.rows.size(); ++k) {
    worst = std::max(worst, (sink.rows[k].theta - replay.rows[k].theta).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Simulation, TorqueLimitSaturatesTheAppliedTorque) {
  RecordingSink sink;
  const LoadedConfig config = load_config(kPaper, {"duration=0.5", "plant.actuator.torque_limit=0.8"});
  simulate(config.scenario, &sink);
  double peak = 0;
  for (const LogRow& row : sink.rows) peak = std::max(peak, row.tau.cwiseAbs().maxCoeff());
  EXPECT_LE(peak, 0.8);
  EXPECT_GT(peak, 0.79);  // the paper's start-up transient needs more than 0.8 N·m
}

TEST(Simulation, FrictionDissipatesEnergy) {
  const LoadedConfig config = load_config(
      kPaper, coasting("0.5", {"plant.actuator.viscous_friction=0.002", "plant.actuator.coulomb_friction=0.001"}));
  RecordingSink sink;
  ASSERT_TRUE(simulate(config.scenario, &sink).ok);
  const std::vector<double> e = energies(config.scenario, sink.rows);
  for (std::size_t k = 1; k < e.size(); ++k) EXPECT_LE(e[k], e[k - 1] + 1e-12);
  EXPECT_LT(e.back(), 0.5 * e.front());
}

}  // namespace
}  // namespace delta

namespace delta {
namespace {

TEST(Controllers, FeedforwardWithAPerfectModelTracksFromAMatchedStart) {
  // Codourey's feedforward on a plant equal to its model, started on the trajectory: the
  // feedforward does the work, the weak PD only fights the 1 ms hold.
  const std::vector<std::string> common{"plant.model=\"lumped\"", "initial.theta_deg=null", "initial.position=[0.2,0.08,0]",
                                        "controller.kp=0.5", "controller.kd=0.01", "duration=2"};
  std::vector<std::string> feedforward = common, pd = common;
  feedforward.push_back("controller.type=\"feedforward\"");
  pd.push_back("controller.type=\"pd\"");
  auto matched_start = [](LoadedConfig config) {  // at rest is not on the trajectory: ż_d(0) = 0.5 m/s
    const DesiredMotion start = config.scenario.trajectory->at(config.scenario.plant.model.geometry, 0.0);
    config.scenario.initial.theta = start.joint.theta;
    config.scenario.initial.dtheta = start.joint.dtheta;
    return config.scenario;
  };
  const RunOutcome ff_outcome = simulate(matched_start(load_config(kPaper, feedforward)), nullptr);
  const RunOutcome pd_outcome = simulate(matched_start(load_config(kPaper, pd)), nullptr);
  std::printf("matched start, weak PD: feedforward max %.3g mm, pd max %.3g mm\n",
              1e3 * ff_outcome.metrics.max, 1e3 * pd_outcome.metrics.max);
  ASSERT_TRUE(ff_outcome.ok) << ff_outcome.error;
  EXPECT_LT(ff_outcome.metrics.max, 1e-3);
  EXPECT_GT(pd_outcome.metrics.max, 10 * ff_outcome.metrics.max);
}

TEST(Controllers, GravityCompensationRemovesTheStaticSag) {
  // Hold a point: pd sags under gravity, pd_gravity (with the plant's own model) does not.
  const std::vector<std::string> common{
      "plant.model=\"lumped\"", "trajectory.type=\"point_to_point\"",
      "trajectory.points=[[0.2,0.02,0.03],[0.2,0.02,0.03]]", "trajectory.durations=1",
      "trajectory.center=null", "trajectory.amplitude=null", "trajectory.frequency_hz=null",
      "trajectory.phase_deg=null", "initial.theta_deg=null", "initial.position=[0.2,0.02,0.03]", "controller.kp=5",
      "controller.kd=0.1", "duration=3"};
  auto settled = [&](const std::string& type) {
    std::vector<std::string> overrides = common;
    overrides.push_back("controller.type=\"" + type + "\"");
    const RunOutcome outcome = simulate(load_config(kPaper, overrides).scenario, nullptr);
    EXPECT_TRUE(outcome.ok) << outcome.error;
    return outcome.metrics.settled_max;
  };
  const double sag = settled("pd");
  const double compensated = settled("pd_gravity");
  std::printf("static error: pd %.3f mm, pd_gravity %.2g mm\n", 1e3 * sag, 1e3 * compensated);
  EXPECT_GT(sag, 1e-3);
  EXPECT_LT(compensated, 1e-6);
}

}  // namespace
}  // namespace delta
