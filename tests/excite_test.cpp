// delta-sim excite: the designed excitation starts at rest at the initial pose, keeps every limit
// (checked here by sampling the trajectory 40 times finer than the optimiser did), beats the
// shipped excitation, and with the split criterion gives narrower split intervals.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/commands/config.hpp"
#include "delta/model/dynamics.hpp"
#include "delta/design/excite.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/sim/trajectory.hpp"

namespace delta {
namespace {

using namespace delta::test;
const std::string kRigid = (kSourceDir / "data/identify-rigid.json").string();
const std::string kLumped = (kSourceDir / "data/identify-lumped-0.60.json").string();

ExciteOptions small_budget(ExcitationCriterion criterion = ExcitationCriterion::condition) {
  ExciteOptions options;
  options.criterion = criterion;
  options.starts = 3;
  options.evaluations = 800;
  return options;
}

TEST(Excite, TheDesignStartsAtRestAtTheInitialPoseAndKeepsEveryLimit) {
  for (const std::string& file : {kRigid, kPaper}) {
    SCOPED_TRACE(file);
    const LoadedConfig config = load_config(file);
    const ExciteOutcome outcome = excite(config, small_budget());
    const FourierCoefficients& f = outcome.best;
    const FourierTrajectory trajectory(f.period_s, f.q0, f.a, f.b);
    const JointSample start = trajectory.joint(0.0);
    EXPECT_LT((start.theta - config.scenario.initial.theta).norm(), 1e-12);
    EXPECT_LT(start.dtheta.norm(), 1e-12);
    const ExcitationLimits& limits = config.excitation;
    const Geometry& geometry = config.scenario.plant.model.geometry;
    for (int k = 0; k <= 4000; ++k) {
      const double t = f.period_s * k / 4000;
      const JointSample s = trajectory.joint(t);
      const ChainState chain = evaluate_chain(geometry, s.theta, s.dtheta);  // throws if unreachable or singular
      ASSERT_LE(s.dtheta.cwiseAbs().maxCoeff(), limits.max_joint_speed * 1.01) << "t = " << t;
      ASSERT_LE(inverse_dynamics(config.scenario.controller.model, chain, s.ddtheta).cwiseAbs().maxCoeff(), limits.max_torque * 1.01) << t;
      const Eigen::Vector3d sigma = Eigen::JacobiSVD<Eigen::Matrix3d>(chain.jacobian).singularValues();
      ASSERT_LE(sigma[0] / sigma[2], limits.max_jacobian_condition * 1.01) << t;
      ASSERT_GE(s.theta.minCoeff() * 180 / M_PI, limits.min_theta_deg - 1.1) << t;
      ASSERT_LE(s.theta.maxCoeff() * 180 / M_PI, limits.max_theta_deg + 1.1) << t;
    }
    // The written config runs the new trajectory from the same pose.
    EXPECT_EQ(outcome.config["trajectory"]["type"], "fourier");
    EXPECT_EQ(outcome.config["initial"], config.resolved["initial"]);
  }
}

TEST(Excite, ItBeatsTheShippedExcitationsConditionNumberUnderTheSameLimits) {
  const LoadedConfig config = load_config(kRigid);
  const ExciteOutcome outcome = excite(config, small_budget());
  ASSERT_TRUE(outcome.before.has_value());
  EXPECT_TRUE(outcome.before->within(config.excitation, 0.01)) << describe_excitation(*outcome.before);
  EXPECT_NEAR(outcome.before->condition, 17.15, 0.01);  // what identify reports for the shipped logs
  EXPECT_LT(outcome.after.condition, 0.8 * outcome.before->condition) << describe_excitation(outcome.after);
  EXPECT_GE(outcome.feasible_starts, 1);
  EXPECT_GE(outcome.starts_at_best, 1);
}

TEST(Excite, TheSplitCriterionNarrowsEverySplitIntervalOfARun) {
  // On the lumped plant with torque noise: the shipped excitation against the designed one, each
  // run and identified; the honest 95 % half-widths of the joint, inertial and gravity splits.
  const fs::path dir = scratch("excite_split");
  const Result designed = run("excite " + kLumped + " --criterion split --set excitation.max_regressor_condition=12 --out " +
                                  (dir / "designed.json").string(), dir);
  ASSERT_EQ(designed.exit_code, 0) << designed.err;
  EXPECT_NE(designed.out.find("  before (the config's trajectory): condition number 17.15"), std::string::npos) << designed.out;
  auto half_widths = [&](const std::string& config, const std::string& name) {
    EXPECT_EQ(run("run " + config + " -q --out " + (dir / name).string(), dir).exit_code, 0);
    const Result r = run("identify " + (dir / name / "log.csv").string() + " -q --out " + (dir / (name + ".json")).string(), dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json report = nlohmann::json::parse(slurp(dir / (name + ".json")));
    Eigen::Vector3d widths;
    int i = 0;
    for (const char* split : {"joint", "inertial", "gravity"}) {
      widths[i++] = report["rod_split"][split]["ci95"][1].get<double>() - report["rod_split"][split]["value"].get<double>();
    }
    if (name == "designed") {
      EXPECT_LT(report["condition_number"].get<double>(), 12.1);  // the limit it was given
    }
    return widths;
  };
  const Eigen::Vector3d shipped = half_widths(kLumped, "shipped");
  const Eigen::Vector3d better = half_widths((dir / "designed.json").string(), "designed");
  for (int i = 0; i < 3; ++i) EXPECT_LT(better[i], shipped[i]) << "split " << i << ": " << better.transpose() << " vs " << shipped.transpose();
}

TEST(Excite, LimitsNoStartCanMeetAreBadInputNamingTheLimit) {
  const fs::path dir = scratch("excite_limits");
  const Result r = run("excite " + kRigid + " --starts 1 --evaluations 50 --set excitation.max_torque=1e-6 --out " +
                           (dir / "x.json").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no start met the excitation limits"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("excitation.max_torque"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.json"));
}

}  // namespace
}  // namespace delta
