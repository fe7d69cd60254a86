// The MuJoCo plant against the project's own rigid-body plant: the generated model and its
// consistent initial pose, free motion, the paper's scenario, inverse dynamics along a smooth
// trajectory, and identification from a MuJoCo log. Built only with MuJoCo (DELTA_HAVE_MUJOCO).
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <cmath>
#include <vector>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/mujoco/mujoco_model.hpp"
#include "delta/mujoco/mujoco_plant.hpp"
#include "delta/commands/run.hpp"
#include "delta/loop/simulation.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

using namespace delta::test;

struct Trace {
  RunOutcome outcome;
  std::vector<LogRow> rows;
};

Trace simulate_config(const std::string& config, std::vector<std::string> overrides) {
  const LoadedConfig loaded = load_config(config, overrides);
  Trace run;
  RecordingSink sink;
  run.outcome = simulate(loaded.scenario, &sink);
  run.rows = std::move(sink.rows);
  return run;
}

double max_angle_difference(const Trace& a, const Trace& b) {
  EXPECT_EQ(a.rows.size(), b.rows.size());
  double worst = 0;
  for (std::size_t k = 0; k < std::min(a.rows.size(), b.rows.size()); ++k) {
    worst = std::max(worst, (a.rows[k].theta - b.rows[k].theta).cwiseAbs().maxCoeff());
  }
  return worst;
}

const std::vector<std::string> kReference = {"plant.integrator.method=rkf78", "plant.integrator.abs_tol=1e-12",
                                             "plant.integrator.rel_tol=1e-12"};

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

// The exported model loads in MuJoCo, and its keyframe closes every loop: the connect
// constraints' position and velocity residuals are zero at a non-home pose moving at speed.
TEST(Mujoco, TheExportedModelLoadsAndItsInitialStateClosesTheLoops) {
  const fs::path dir = scratch("mujoco_export");
  const Result r = run("export-mjcf " + kPaper + " --set initial.theta_deg=[10,-5,15] --set initial.dtheta=[1,-2,0.5] -o " +
                           (dir / "delta.xml").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  char error[1000] = "";
  mjModel* model = mj_loadXML((dir / "delta.xml").c_str(), nullptr, error, sizeof error);
  ASSERT_NE(model, nullptr) << error;
  EXPECT_EQ(model->nq, 18);
  EXPECT_EQ(model->nv, 15);
  EXPECT_EQ(model->neq, 3);
  mjData* data = mj_makeData(model);
  mj_resetDataKeyframe(model, data, 0);
  mj_forward(model, data);
  ASSERT_EQ(data->nefc, 9);  // 3 connect constraints x 3 rows
  for (int row = 0; row < data->nefc; ++row) {
    EXPECT_NEAR(data->efc_pos[row], 0.0, 1e-15) << row;
    EXPECT_NEAR(data->efc_vel[row], 0.0, 1e-13) << row;
  }
  // The platform is where the project's forward kinematics puts it.
  const Eigen::Vector3d theta = Eigen::Vector3d(10, -5, 15) * kDegree;
  const Eigen::Vector3d p = forward_kinematics(load_config(kPaper).scenario.plant.model.geometry, theta);
  const int platform = mj_name2id(model, mjOBJ_BODY, "platform");
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(data->xpos[3 * platform + k], p[k], 1e-15);
  // The masses add up to the mechanism's: 3 (m_d + m_sp) + 6 m_lp + m_m + 3 m_sp.
  double total = 0;
  for (int body = 1; body < model->nbody; ++body) total += model->body_mass[body];
  EXPECT_NEAR(total, 3 * (0.15 + 0.01) + 6 * 0.03 + 0.10 + 3 * 0.01, 1e-15);
  mj_deleteData(data);
  mj_deleteModel(model);
}

// Zero torque from a non-home pose, 0.3 s of free fall (the arms swing through 100 degrees):
// the two plants agree to within a few times MuJoCo's own loop-closure error seen at the arm
// (violation / R), and the difference falls about fourfold when the constraints' time constant
// and the step halve (second order in the time constant, as the soft constraints predict).
TEST(Mujoco, FreeMotionAgreesWithTheRigidPlantWithinItsConstraintError) {
  const std::vector<std::string> free = {"controller.type=none", "duration=0.3", "initial.theta_deg=[10,-5,15]"};
  const Trace rigid = simulate_config(kPaper, with(free, kReference));
  ASSERT_TRUE(rigid.outcome.ok) << rigid.outcome.error;
  const Trace coarse = simulate_config(kPaper, with(free, {"plant.model=mujoco"}));
  const Trace fine = simulate_config(kPaper, with(free, {"plant.model=mujoco", "plant.mujoco.timestep=1e-4",
                                                       "plant.mujoco.solref=[0.0002,1]"}));
  ASSERT_TRUE(coarse.outcome.ok) << coarse.outcome.error;
  const double difference = max_angle_difference(coarse, rigid);
  const double tolerance = 3 * coarse.outcome.constraint_violation_m / 0.12;
  std::printf("free motion: max |dtheta| %.3g rad (tolerance %.3g = 3 x violation %.3g m / R), finer %.3g rad\n",
              difference, tolerance, coarse.outcome.constraint_violation_m, max_angle_difference(fine, rigid));
  EXPECT_GT(coarse.rows.back().theta.cwiseAbs().maxCoeff(), 1.5);  // it really moved
  EXPECT_LT(difference, tolerance);
  EXPECT_GT(coarse.outcome.constraint_violation_m, 0.0);
  EXPECT_LT(coarse.outcome.constraint_violation_m, 1e-5);
  const double ratio = difference / max_angle_difference(fine, rigid);
  EXPECT_GT(ratio, 3.0);
  EXPECT_LT(ratio, 5.5);
}

TEST(Mujoco, ThePaperScenarioMeetsTheSameSettledErrorAsTheRigidPlant) {
  const Trace rigid = simulate_config(kPaper, kReference);
  const Trace mujoco = simulate_config(kPaper, {"plant.model=mujoco"});
  ASSERT_TRUE(mujoco.outcome.ok) << mujoco.outcome.error;
  EXPECT_LT(mujoco.outcome.metrics.settled_max, 3e-3);
  EXPECT_NEAR(mujoco.outcome.metrics.settled_max, rigid.outcome.metrics.settled_max, 1e-3 * rigid.outcome.metrics.settled_max);
  EXPECT_LT(max_angle_difference(mujoco, rigid), 1e-4);  // the default settings' promise
}

// Feedforward on the rigid model, starting on a smooth joint-space trajectory: the torque the
// controller applies is the rigid model's inverse dynamics plus a weak feedback (K_p = 2 N*m/rad).
// On the MuJoCo plant it is the same torque, and the motion the same, as on the rigid plant; a 10 %
// heavier rod in the plant shows as a tracking error 40 times larger, so the check can fail.
TEST(Mujoco, InverseDynamicsAlongASmoothTrajectoryAgreeWithTheRigidModel) {
  const std::string config = (kSourceDir / "data/identify-rigid.json").string();
  const std::vector<std::string> feedforward = {"controller.type=feedforward", "controller.kp=2", "controller.kd=0.05",
                                                "controller.model.type=rigid", "controller.model.rod_split=null",
                                                "controller.model.masses.long_rod=0.03", "duration=2"};
  const Trace mujoco = simulate_config(config, with(feedforward, {"plant.model=mujoco"}));
  const Trace rigid = simulate_config(config, with(feedforward, kReference));
  const Trace heavier = simulate_config(config, with(feedforward, {"plant.masses.long_rod=0.033"}));
  ASSERT_TRUE(mujoco.outcome.ok) << mujoco.outcome.error;
  const LoadedConfig loaded = load_config(config, feedforward);
  const DynamicModel& model = loaded.scenario.plant.model;
  double to_inverse_dynamics = 0, to_rigid_plant = 0, largest = 0;
  auto tracking = [](const Trace& trace) {
    double worst = 0;
    for (const LogRow& row : trace.rows) worst = std::max(worst, (row.theta - row.theta_d).cwiseAbs().maxCoeff());
    return worst;
  };
  for (std::size_t k = 0; k < mujoco.rows.size(); ++k) {
    const LogRow& row = mujoco.rows[k];
    const DesiredMotion desired = loaded.scenario.trajectory->at(model.geometry, row.t);
    const ChainState chain = evaluate_chain(model.geometry, desired.joint.theta, desired.joint.dtheta);
    const Eigen::Vector3d tau = inverse_dynamics(model, chain, desired.joint.ddtheta);
    to_inverse_dynamics = std::max(to_inverse_dynamics, (row.tau - tau).cwiseAbs().maxCoeff());
    to_rigid_plant = std::max(to_rigid_plant, (row.tau - rigid.rows[k].tau).cwiseAbs().maxCoeff());
    largest = std::max(largest, tau.cwiseAbs().maxCoeff());
  }
  std::printf("inverse dynamics: max |tau_mujoco - ID_rigid| %.3g N*m, |tau_mujoco - tau_rigid plant| %.3g N*m, "
              "max |ID| %.3g N*m; tracking: mujoco %.4g, rigid %.4g, rigid with a 10%% heavier rod %.4g rad\n",
              to_inverse_dynamics, to_rigid_plant, largest, tracking(mujoco), tracking(rigid), tracking(heavier));
  EXPECT_GT(largest, 0.2);
  EXPECT_LT(to_inverse_dynamics, 3e-3 * largest);  // the feedback's share (the 1 ms hold)
  EXPECT_LT(to_rigid_plant, 1e-5 * largest);
  EXPECT_LT(max_angle_difference(mujoco, rigid), 1e-5);
  EXPECT_GT(tracking(heavier), 20 * tracking(mujoco));
}

// identify on a MuJoCo log: the splits agree with those from the rigid plant's log of the same
// excitation (the gravity split 1/2 of a rod's centre of mass, the motion's inertial split).
TEST(Mujoco, IdentifyGivesTheSameSplitsFromAMujocoLogAsFromTheRigidPlants) {
  const fs::path dir = scratch("mujoco_identify");
  const std::string config = (kSourceDir / "data/identify-rigid.json").string();
  nlohmann::json splits[2];
  int k = 0;
  for (const char* plant : {"rigid", "mujoco"}) {
    const LoadedConfig loaded = load_config(config, {std::string("plant.model=") + plant});
    const RunReport report = run_to_directory(loaded, dir / plant);
    ASSERT_TRUE(report.outcome.ok) << report.outcome.error;
    IdentifyRequest request;
    request.log = report.log_file;
    request.config = config;
    splits[k++] = run_identification(request).report["rod_split"];
  }
  for (const char* split : {"joint", "inertial", "gravity"}) {
    const double rigid = splits[0][split]["value"], mujoco = splits[1][split]["value"];
    std::printf("%s split: rigid %.5f, mujoco %.5f\n", split, rigid, mujoco);
    EXPECT_NEAR(mujoco, rigid, 2e-3) << split;
  }
  EXPECT_NEAR(splits[1]["gravity"]["value"].get<double>(), 0.5, 2e-3);
  EXPECT_EQ(splits[1]["verdict"], splits[0]["verdict"]);
}

TEST(Mujoco, ImpossibleBodiesAreRefusedWithTheReason) {
  const fs::path dir = scratch("mujoco_bad");
  Result r = run("run " + kPaper + " --set plant.model=mujoco --set plant.disk_inertia=1e-5 --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is below m_d r_c^2"), std::string::npos) << r.err;
  r = run("run " + kPaper + " --set plant.model=mujoco --set plant.mujoco.timestep=3e-4 --out " + (dir / "o").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("must be a whole number of it"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

// The cable in MuJoCo (docs/model.md §2d): the rotors as bodies on hinges, each joined to its arm by
// a fixed tendon with the cable's stiffness and damping, held to the native plant's cable.
TEST(Mujoco, TheCableAsTendonsAgreesWithTheNativePlantsCable) {
  const fs::path dir = scratch("mujoco_cable");
  const std::string cable = (kSourceDir / "data/cable.json").string();
  const std::string no_grip = " --set plant.transmission.pretension=null --set plant.transmission.wraps=null "
                              "--set plant.transmission.friction_coefficient=null -q";
  Result r = run("run " + cable + no_grip + " --out " + (dir / "native").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The cable's 700 Hz mode wants MuJoCo steps of at most 0.5 / (2 pi 701 Hz) = 1.1e-4 s.
  r = run("run " + cable + no_grip + " --set plant.model=mujoco --out " + (dir / "long").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("plant.mujoco.timestep = 0.0002 s is too long for the cable's"), std::string::npos) << r.err;
  r = run("run " + cable + no_grip + " --set plant.model=mujoco --set plant.mujoco.timestep=0.0001 "
          "--set plant.mujoco.solref=[0.0002,1] --out " + (dir / "mujoco").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto native = csv_columns(dir / "native/log.csv", {"theta1", "theta2", "theta3"});
  const auto mujoco = csv_columns(dir / "mujoco/log.csv", {"theta1", "theta2", "theta3"});
  ASSERT_EQ(native.size(), mujoco.size());
  double largest = 0;
  for (std::size_t k = 0; k < native.size(); ++k) {
    for (std::size_t j = 0; j < 3; ++j) largest = std::max(largest, std::abs(native[k][j] - mujoco[k][j]));
  }
  EXPECT_LT(largest, 1e-4) << "rad";
  const nlohmann::json a = nlohmann::json::parse(slurp(dir / "native/summary.json"))["transmission"];
  const nlohmann::json b = nlohmann::json::parse(slurp(dir / "mujoco/summary.json"))["transmission"];
  EXPECT_NEAR(b["max_twist_rad"].get<double>() / a["max_twist_rad"].get<double>(), 1, 0.01);  // measured: 0.06 %
  // A grip is the native plant's: MuJoCo's tendon does not slip.
  r = run("validate " + cable + " --set plant.model=mujoco", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("the MuJoCo plant's cable does not slip"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace delta
