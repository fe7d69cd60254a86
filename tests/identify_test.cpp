// Identification: the regressor against the model and finite differences, the differentiator,
// the Ceres fit against plain least squares, and the golden logs against their true parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "delta/commands/config.hpp"
#include "delta/errors.hpp"
#include "delta/identify/identification_data.hpp"
#include "delta/commands/identify_command.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/identify/row_spool.hpp"
#include "delta/identify/streaming_least_squares.hpp"
#include "delta/loop/simulation.hpp"
#include "test_support.hpp"

namespace delta {
namespace {

namespace fs = std::filesystem;
using test::kSourceDir;
const fs::path kGolden = kSourceDir / "tests/data/identify";

Eigen::Vector3d random_rate(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

// ---------------------------------------------------------------------------------------------
// The regressor.

TEST(Regressor, TimesParametersIsTheModelsInverseDynamics) {
  const Geometry geometry = test::default_geometry();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> split(0.2, 0.9);
  ActuatorParameters actuator;
  actuator.viscous_friction = {0.002, 0.003, 0.004};
  actuator.coulomb_friction = {0.01, 0.02, 0.015};
  actuator.coulomb_velocity = 0.05;
  for (const Eigen::Vector3d& p : test::workspace_grid()) {
    const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
    const ChainState chain = evaluate_chain(geometry, theta, random_rate(rng, 3.0));
    const Eigen::Vector3d ddtheta = random_rate(rng, 30.0);
    const RegressorRows y = regressor(geometry, 9.81, chain, ddtheta, actuator.coulomb_velocity);
    const Eigen::Vector3d friction = friction_torque(actuator, chain.dtheta);

    const DynamicModel lumped{geometry, lumped_parameters(geometry, MassProperties{}, RodSplit{split(rng), split(rng)}, {}), 9.81};
    const Eigen::Vector3d expected_lumped = inverse_dynamics(lumped, chain, ddtheta) + friction;
    EXPECT_LT((y * parameter_vector(lumped.parameters, actuator) - expected_lumped).norm(), 1e-13 * expected_lumped.norm())
        << "at P = " << p.transpose();

    // The rigid model too, with its rod coupling column.
    const DynamicModel rigid{geometry, rigid_parameters(geometry, MassProperties{}, {}), 9.81};
    const Eigen::Vector3d expected_rigid = inverse_dynamics(rigid, chain, ddtheta) + friction;
    const Eigen::Vector3d predicted = y * parameter_vector(rigid.parameters, actuator) +
                                      rigid.parameters.rod_coupling * rod_coupling_column(geometry, chain, ddtheta);
    EXPECT_LT((predicted - expected_rigid).norm(), 1e-13 * expected_rigid.norm()) << "at P = " << p.transpose();
  }
}

TEST(Regressor, ColumnsAgreeWithFiniteDifferencesOfTheKinematics) {
  // m_e column = Jᵀ P̈ with P̈ from second differences of FK along θ(t) = θ + θ̇ t + ½ θ̈ t²;
  // m_e_grav column = g ∂z_P/∂θ from central differences of FK. Step h = 1e-4 s (rad):
  // truncation ~h² P'''' ≈ 1e-8, roundoff ~1e-16·|P|/h² ≈ 3e-9, so a 1e-6 tolerance.
  const Geometry geometry = test::default_geometry();
  std::mt19937 rng(5);
  const double h = 1e-4;
  for (const Eigen::Vector3d& p : test::workspace_grid()) {
    const Eigen::Vector3d theta = inverse_kinematics(geometry, p);
    const Eigen::Vector3d dtheta = random_rate(rng, 2.0);
    const Eigen::Vector3d ddtheta = random_rate(rng, 20.0);
    const ChainState chain = evaluate_chain(geometry, theta, dtheta);
    const RegressorRows y = regressor(geometry, 9.81, chain, ddtheta, 0.01);
    auto path = [&](double t) { return forward_kinematics(geometry, theta + dtheta * t + 0.5 * ddtheta * t * t); };
    const Eigen::Vector3d acceleration = (path(h) - 2.0 * path(0.0) + path(-h)) / (h * h);
    EXPECT_LT((y.col(0) - chain.jacobian.transpose() * acceleration).norm(), 1e-6) << "at P = " << p.transpose();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d step = Eigen::Vector3d::Unit(i) * h;
      const double dz = (forward_kinematics(geometry, theta + step).z() - forward_kinematics(geometry, theta - step).z()) / (2 * h);
      EXPECT_NEAR(y(i, 1), 9.81 * dz, 1e-7) << "joint " << i << " at P = " << p.transpose();
    }
    EXPECT_EQ(y.col(2), ddtheta);
  }
}

// ---------------------------------------------------------------------------------------------
// The Savitzky–Golay differentiator.

TEST(SavitzkyGolay, IsExactForPolynomialsUpToItsOrder) {
  const SavitzkyGolay filter({12, 4});
  const double dt = 0.002;
  std::vector<double> x(101);
  auto f = [](double t) { return 0.3 - 1.2 * t + 4.0 * t * t - 7.0 * t * t * t + 2.5 * t * t * t * t; };
  auto df = [](double t) { return -1.2 + 8.0 * t - 21.0 * t * t + 10.0 * t * t * t; };
  auto ddf = [](double t) { return 8.0 - 42.0 * t + 30.0 * t * t; };
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = f(static_cast<double>(k) * dt);
  for (long k = 12; k < 89; k += 7) {
    const double t = static_cast<double>(k) * dt;
    EXPECT_NEAR(filter.apply(x.data(), k, 0, dt), f(t), 1e-12);
    EXPECT_NEAR(filter.apply(x.data(), k, 1, dt), df(t), 1e-9);
    EXPECT_NEAR(filter.apply(x.data(), k, 2, dt), ddf(t), 1e-6);
  }
}

TEST(SavitzkyGolay, ReportedCutOffIsWhereASinusoidLosesThreeDecibels) {
  const double dt = 0.001;
  const SavitzkyGolay filter({40, 4});
  const double cutoff = filter.cutoff_hz(dt);
  EXPECT_GT(cutoff, 15.0);
  EXPECT_LT(cutoff, 30.0);
  // Filter a unit sinusoid at the cut-off and measure the output amplitude directly.
  auto amplitude_after_filter = [&](double frequency) {
    std::vector<double> x(4000);
    for (std::size_t k = 0; k < x.size(); ++k) x[k] = std::sin(2 * M_PI * frequency * static_cast<double>(k) * dt);
    double peak = 0;
    for (long k = 1000; k < 3000; ++k) peak = std::max(peak, std::abs(filter.apply(x.data(), k, 0, dt)));
    return peak;
  };
  EXPECT_NEAR(amplitude_after_filter(cutoff), std::sqrt(0.5), 2e-3);
  EXPECT_NEAR(amplitude_after_filter(1.0), 1.0, 1e-4);  // the excitation's band passes
  EXPECT_LT(SavitzkyGolay({80, 4}).cutoff_hz(dt), cutoff);  // wider window, lower cut-off
}

TEST(SavitzkyGolay, TheWidestDocumentedWindowIsBuiltInLittleMemoryWithTheClosedFormWeights) {
  // M = 100000 (the documented maximum): the pseudo-inverse would be (2M+1)^2 doubles, 320 GB.
  const long m = 100000;
  const SavitzkyGolay filter({static_cast<int>(m), 2});
  // Order 2, first derivative: w_k = k / sum_j j^2 with sum_j j^2 = M(M+1)(2M+1)/3 (unit spacing).
  std::vector<double> ramp(2 * m + 1), parabola(2 * m + 1);
  for (long k = 0; k <= 2 * m; ++k) {
    ramp[k] = static_cast<double>(k - m);
    parabola[k] = 0.5 * static_cast<double>((k - m) * (k - m));
  }
  const double sum_squares = static_cast<double>(m) * (m + 1) * (2 * m + 1) / 3.0;
  std::vector<double> unit(2 * m + 1, 0.0);
  unit[2 * m] = 1.0;  // picks the last weight, k = M
  EXPECT_NEAR(filter.apply(unit.data(), m, 1, 1.0), static_cast<double>(m) / sum_squares, 1e-12 * m / sum_squares);
  EXPECT_NEAR(filter.apply(ramp.data(), m, 1, 1.0), 1.0, 1e-9);
  EXPECT_NEAR(filter.apply(parabola.data(), m, 2, 1.0), 1.0, 1e-6);
}

TEST(SavitzkyGolay, RejectsImpossibleSettings) {
  EXPECT_THROW(SavitzkyGolay({0, 4}), InputError);
  EXPECT_THROW(SavitzkyGolay({2, 5}), InputError);
  EXPECT_THROW(SavitzkyGolay({10, 1}), InputError);
}

// ---------------------------------------------------------------------------------------------
// The Ceres fit.

struct RandomProblem {
  LinearProblem problem;
  Eigen::VectorXd truth;
};
RandomProblem random_problem(long samples, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  RandomProblem r;
  const long p = 4;
  r.truth = Eigen::Vector4d(0.5, 2.0, 0.01, 3.0);
  r.problem.design.resize(3 * samples, p);
  for (long i = 0; i < r.problem.design.rows(); ++i) {
    for (long j = 0; j < p; ++j) r.problem.design(i, j) = normal(rng) * std::pow(10.0, static_cast<double>(j % 3));
  }
  r.problem.target = r.problem.design * r.truth;
  for (long i = 0; i < r.problem.target.size(); ++i) r.problem.target[i] += noise * normal(rng);
  r.problem.lower = Eigen::VectorXd::Constant(p, -std::numeric_limits<double>::infinity());
  return r;
}

TEST(LinearFit, CeresFromAColdStartMatchesPlainLeastSquares) {
  RandomProblem r = random_problem(500, 0.1, 11);
  r.problem.start = Eigen::VectorXd::Zero(4);  // make Ceres do the work
  const Eigen::VectorXd plain = r.problem.design.colPivHouseholderQr().solve(r.problem.target);
  for (const LossSettings& loss : {LossSettings{}, LossSettings{LossSettings::Type::huber, 1e3}}) {
    const LinearSolution ceres = solve_linear(r.problem, loss);
    EXPECT_LT((ceres.value - plain).norm(), 1e-9 * plain.norm()) << loss_name(loss);
    // Covariance: σ̂² (AᵀA)⁻¹ computed here independently.
    const double rss = (r.problem.design * plain - r.problem.target).squaredNorm();
    const Eigen::MatrixXd expected =
        rss / static_cast<double>(r.problem.design.rows() - 4) *
        (r.problem.design.transpose() * r.problem.design).inverse();
    ASSERT_TRUE(ceres.covariance_ok);
    EXPECT_LT((ceres.covariance - expected).norm(), 1e-6 * expected.norm()) << loss_name(loss);
  }
}

TEST(LinearFit, ActiveBoundsGiveTheConstrainedOptimum) {
  RandomProblem r = random_problem(300, 0.05, 12);
  r.truth[2] = -0.5;  // the data want a negative value; the bound holds it at 0
  r.problem.target = r.problem.design * r.truth;
  r.problem.lower = Eigen::VectorXd::Zero(4);
  // Default start. From x = 0 on an active bound, Ceres' projected trust-region steps stall
  // after two iterations (tried: cost 1.0035e6 vs the optimum's 1.0018e6); solve_linear
  // detects that by the KKT conditions and restarts Ceres from the active-set optimum.
  for (const LossSettings& loss : {LossSettings{}, LossSettings{LossSettings::Type::huber, 1e9}}) {
    const LinearSolution s = solve_linear(r.problem, loss);
    EXPECT_EQ(s.value[2], 0.0);
    // KKT: zero gradient in the free parameters, a gradient pushing against the bound in the held one.
    const Eigen::VectorXd gradient = r.problem.design.transpose() * (r.problem.design * s.value - r.problem.target);
    for (int j : {0, 1, 3}) EXPECT_LT(std::abs(gradient[j]), 1e-6 * r.problem.target.norm()) << j << " " << loss_name(loss);
    EXPECT_GT(gradient[2], 0.0);
  }
}

TEST(LinearFit, HuberLossResistsOutliers) {
  RandomProblem r = random_problem(400, 0.01, 13);
  for (long i = 0; i < r.problem.target.size(); i += 37) r.problem.target[i] += 50.0;  // gross outliers
  const LinearSolution l2 = solve_linear(r.problem, {});
  const LinearSolution huber = solve_linear(r.problem, parse_loss("huber:0.05"));
  EXPECT_GT((l2.value - r.truth).norm(), 0.05);
  EXPECT_LT((huber.value - r.truth).norm(), 0.01);
}

TEST(LinearFit, ParsesLossSettings) {
  EXPECT_EQ(parse_loss("none").type, LossSettings::Type::none);
  EXPECT_EQ(parse_loss("huber:0.01").scale, 0.01);
  EXPECT_EQ(parse_loss("cauchy:2").type, LossSettings::Type::cauchy);
  for (const char* bad : {"huber", "huber:", "huber:-1", "huber:abc", "l1:0.1", "huber:0.1x"}) {
    EXPECT_THROW(parse_loss(bad), InputError) << bad;
  }
}

// ---------------------------------------------------------------------------------------------
// Reading logs.

fs::path write_file(const std::string& name, const std::string& content) {
  const fs::path file = fs::temp_directory_path() / ("delta_identify_test_" + name);
  std::ofstream(file) << content;
  return file;
}

std::string message_of(const fs::path& file, const LogReadOptions& options = {}) {
  try {
    read_identification_log(file, options);
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

std::string encoder_log(int rows, double spacing_jitter_at_row = -1) {
  std::string text = "t,theta1,theta2,theta3,tau1,tau2,tau3\n";
  for (int k = 0; k < rows; ++k) {
    double t = 0.001 * k;
    if (k == spacing_jitter_at_row) t += 0.0003;
    text += std::to_string(t) + ",0.3,0.3,0.3,0.1,0.1,0.1\n";
  }
  return text;
}

TEST(IdentificationLog, ErrorsNameTheLineAndTheColumn) {
  EXPECT_NE(message_of(write_file("missing.csv", "t,theta1,theta2,tau1,tau2,tau3\n0,0,0,0,0,0\n"))
                .find("missing column(s) theta3"), std::string::npos);
  EXPECT_NE(message_of(write_file("nan.csv", "t,theta1,theta2,theta3,tau1,tau2,tau3\n0,0,0,0,0,0,0\n0.001,0,0,0,nan,0,0\n"))
                .find("nan.csv:3: column tau1"), std::string::npos);
  EXPECT_NE(message_of(write_file("backwards.csv", "t,theta1,theta2,theta3,tau1,tau2,tau3\n0,0,0,0,0,0,0\n0.002,0,0,0,0,0,0\n0.001,0,0,0,0,0,0\n"))
                .find("backwards.csv:4: column t = 0.001: must be greater"), std::string::npos);
  EXPECT_NE(message_of(write_file("uneven.csv", encoder_log(300, 150))).find("uneven.csv:152: column t"),
            std::string::npos);
  EXPECT_NE(message_of(write_file("short.csv", encoder_log(60))).find("needs at least"), std::string::npos);
  LogReadOptions window;
  window.from_s = 0.2;
  window.to_s = 0.21;
  EXPECT_NE(message_of(write_file("window.csv", encoder_log(400)), window).find("in the window [0.2, 0.21] s"),
            std::string::npos);
  EXPECT_NE(message_of(write_file("empty.csv", "")).find("empty file"), std::string::npos);
}

TEST(IdentificationLog, APoseTheMechanismCannotTakeNamesTheLine) {
  IdentificationSamples samples;
  samples.source = "log.csv";
  samples.push_back(0.0, Eigen::Vector3d(0.3, 0.3, 0.3), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                    Eigen::Vector3d::Zero(), 2);
  samples.push_back(0.001, Eigen::Vector3d(1.5, -1.5, 0.0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                    Eigen::Vector3d::Zero(), 3);
  Mechanism mechanism;
  GeometryParameters short_rods;
  short_rods.rod_length = 0.12;  // too short to close at either pose
  mechanism.geometry = make_geometry(short_rods);
  try {
    build_regression(samples, mechanism);
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("log.csv:2: theta = (0.3, 0.3, 0.3) rad is not a regular pose"),
              std::string::npos) << error.what();
  }
}

TEST(IdentificationLog, ReadsColumnsInAnyOrderAndIgnoresExtras) {
  const fs::path file = write_file("shuffled.csv",
                                   "note,tau3,theta3,t,tau1,theta1,tau2,theta2\n"
                                   "1,0.3,0.03,0,0.1,0.01,0.2,0.02\n2,0.6,0.06,0.5,0.4,0.04,0.5,0.05\n");
  LogReadOptions options;
  options.minimum_samples = 2;
  options.estimate_derivatives = false;
  // No derivative columns: the differentiator is needed, and two rows are far too few.
  EXPECT_NE(message_of(file, options).find("needs at least"), std::string::npos);
  const fs::path full = write_file("full.csv",
                                   "ddtheta3,t,theta1,theta2,theta3,dtheta1,dtheta2,dtheta3,ddtheta1,ddtheta2,tau1,tau2,tau3,extra\n"
                                   "9,0,1,2,3,4,5,6,7,8,10,11,12,99\n9,1,1,2,3,4,5,6,7,8,10,11,12,99\n");
  const IdentificationSamples samples = read_identification_log(full, options);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples.derivatives, DerivativeSource::logged);
  EXPECT_EQ(samples.theta[1], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(samples.ddtheta[0], Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(samples.tau[0], Eigen::Vector3d(10, 11, 12));
  EXPECT_EQ(samples.lines[1], 3);
}

// ---------------------------------------------------------------------------------------------
// Golden logs (tests/data/identify, true parameters in truth.json).

nlohmann::json truth() {
  std::ifstream in(kGolden / "truth.json");
  return nlohmann::json::parse(in);
}

IdentifyOutcome identify_golden(const std::string& log, const std::string& config, bool estimate = false) {
  IdentifyRequest request;
  request.log = kGolden / log;
  request.config = kSourceDir / config;
  request.read.estimate_derivatives = estimate;
  return run_identification(request);
}

const ModelFit& model(const IdentificationResult& r, const std::string& name) {
  for (const ModelFit& m : r.models) {
    if (m.name == name) return m;
  }
  throw std::runtime_error("no model " + name);
}

TEST(GoldenLogs, TruthFileAgreesWithTheModelFormulas) {
  const nlohmann::json t = truth();
  const Geometry geometry = test::default_geometry();
  const BaseParameters rigid = rigid_parameters(geometry, MassProperties{}, {});
  const nlohmann::json& r = t["logs"]["rigid.csv"]["parameters"];
  EXPECT_NEAR(r["m_e"].get<double>(), rigid.end_effector_mass, 1e-15);
  EXPECT_NEAR(r["m_e_grav"].get<double>(), rigid.end_effector_mass_gravity, 1e-15);
  EXPECT_NEAR(r["I_arm"].get<double>(), rigid.arm_inertia, 1e-15);
  EXPECT_NEAR(r["g_arm"].get<double>(), rigid.arm_gravity_moment, 1e-15);
  EXPECT_NEAR(r["g_disk"].get<double>(), rigid.disk_gravity_moment, 1e-15);
  EXPECT_NEAR(r["k"].get<double>(), rigid.rod_coupling, 1e-15);
  const BaseParameters lumped = lumped_parameters(geometry, MassProperties{}, RodSplit{0.6, 0.6}, {});
  const nlohmann::json& l = t["logs"]["lumped-0.60.csv"]["parameters"];
  EXPECT_NEAR(l["m_e"].get<double>(), lumped.end_effector_mass, 1e-15);
  EXPECT_NEAR(l["I_arm"].get<double>(), lumped.arm_inertia, 1e-15);
  EXPECT_NEAR(l["g_arm"].get<double>(), lumped.arm_gravity_moment, 1e-15);
}

void expect_parameters_within_intervals(const IdentificationResult& r, const nlohmann::json& truth_parameters) {
  const auto& info = parameter_info();
  for (int j = 0; j < kMassParameterCount; ++j) {
    const ParameterEstimate& p = r.parameters[static_cast<std::size_t>(j)];
    const double expected = truth_parameters[std::string(info[static_cast<std::size_t>(j)].name)].get<double>();
    ASSERT_TRUE(p.identifiable) << info[static_cast<std::size_t>(j)].name;
    EXPECT_LE(std::abs(p.value - expected), 3.0 * p.std)
        << info[static_cast<std::size_t>(j)].name << " = " << p.value << " +- " << p.std << ", true " << expected;
  }
}

TEST(GoldenLogs, LumpedSplitOfPointSixIsRecoveredAndTwoThirdsRejected) {
  const IdentificationResult r = identify_golden("lumped-0.60.csv", "data/identify-lumped-0.60.json").result;
  EXPECT_EQ(r.samples, 2001);
  EXPECT_LE(r.joint.ci95_low, 0.60);
  EXPECT_GE(r.joint.ci95_high, 0.60);
  EXPECT_LT(r.joint.ci95_high - r.joint.ci95_low, 0.005);
  EXPECT_EQ(r.joint.verdict, "rejected");
  for (const SplitEstimate* s : {&r.inertial, &r.gravity}) {
    EXPECT_LE(s->ci95_low, 0.60);
    EXPECT_GE(s->ci95_high, 0.60);
    EXPECT_EQ(s->verdict, "rejected");
  }
  expect_parameters_within_intervals(r, truth()["logs"]["lumped-0.60.csv"]["parameters"]);
  EXPECT_LT(r.condition_number, 30.0);
  // Residual = the 2 mN·m torque noise; the paper's split leaves a much larger one.
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(r.residual_rms[j], 0.002, 0.0003);
  EXPECT_GT(model(r, "paper_split").relative_rms, 3.0 * model(r, "fitted_split").relative_rms);
  EXPECT_NE(r.split_statement.find("reject"), std::string::npos);
}

TEST(GoldenLogs, PaperSplitIsConsistent) {
  const IdentificationResult r = identify_golden("lumped-paper.csv", "data/identify-lumped-paper.json").result;
  EXPECT_LE(r.joint.ci95_low, 2.0 / 3.0);
  EXPECT_GE(r.joint.ci95_high, 2.0 / 3.0);
  EXPECT_EQ(r.joint.verdict, "consistent");
  EXPECT_EQ(r.inertial.verdict, "consistent");
  EXPECT_EQ(r.gravity.verdict, "consistent");
  expect_parameters_within_intervals(r, truth()["logs"]["lumped-paper.csv"]["parameters"]);
  EXPECT_NE(r.split_statement.find("consistent"), std::string::npos);
}

TEST(GoldenLogs, RigidPlantHasAGravitySplitOfOneHalf) {
  const IdentifyOutcome outcome = identify_golden("rigid.csv", "data/identify-rigid.json");
  const IdentificationResult& r = outcome.result;
  ASSERT_TRUE(r.gravity.identifiable);
  EXPECT_NEAR(r.gravity.value, 0.5, 1e-3);  // model error, not noise: a bias of ~4e-4
  EXPECT_EQ(r.joint.verdict, "rejected");
  ASSERT_TRUE(r.inertial.identifiable);  // what the motion makes of the exact rod energy
  EXPECT_GT(r.inertial.value, 0.55);
  EXPECT_LT(r.inertial.value, 0.8);
  bool stated = false;
  for (const std::string& s : r.statements) stated = stated || s.find("inertial alpha_I") != std::string::npos;
  EXPECT_TRUE(stated);
  // The rigid-body model with the config's masses is the plant: it explains the torque exactly.
  EXPECT_LT(model(r, "rigid_body").relative_rms, 1e-12);
  EXPECT_GT(model(r, "paper_split").relative_rms, 10.0 * model(r, "fitted_split_pair").relative_rms);
  // m_e_grav is a gravity term: the rigid value m_m + 3 m_sp + 3 m_lp.
  // The free fit absorbs some of the unmodelled rod coupling: measured 0.9% off.
  EXPECT_NEAR(r.parameters[1].value, truth()["logs"]["rigid.csv"]["parameters"]["m_e_grav"].get<double>(), 4e-3);
}

TEST(GoldenLogs, RigidLogWithoutDerivativesGivesTheSameEstimates) {
  const IdentificationResult logged = identify_golden("rigid.csv", "data/identify-rigid.json").result;
  const IdentifyOutcome estimated_outcome = identify_golden("rigid-no-derivatives.csv", "data/identify-rigid.json");
  const IdentificationResult& estimated = estimated_outcome.result;
  EXPECT_EQ(estimated_outcome.report["derivatives"]["source"], "savitzky_golay");
  EXPECT_EQ(estimated.samples, 4001 - 2 * 40);  // the differentiator's edges are trimmed
  // Tolerance: 0.5% on every base parameter, 0.005 on the splits (measured: 0.15%, 0.0023).
  for (int j = 0; j < kMassParameterCount; ++j) {
    const double a = logged.parameters[static_cast<std::size_t>(j)].value;
    const double b = estimated.parameters[static_cast<std::size_t>(j)].value;
    EXPECT_LT(std::abs(b - a), 5e-3 * std::abs(a)) << parameter_info()[static_cast<std::size_t>(j)].name;
  }
  EXPECT_NEAR(estimated.gravity.value, logged.gravity.value, 1e-3);
  EXPECT_NEAR(estimated.inertial.value, logged.inertial.value, 5e-3);
  EXPECT_NEAR(estimated.joint.value, logged.joint.value, 2e-3);
}

TEST(GoldenLogs, NoMotionIsNotIdentifiable) {
  const IdentifyOutcome outcome = identify_golden("still.csv", "data/identify-still.json");
  const IdentificationResult& r = outcome.result;
  EXPECT_EQ(r.joint.verdict, "not identifiable");
  EXPECT_EQ(r.inertial.verdict, "not identifiable");
  EXPECT_FALSE(r.parameters[0].identifiable);  // m_e
  EXPECT_FALSE(r.parameters[2].identifiable);  // I_arm
  EXPECT_NE(r.split_statement.find("cannot be tested"), std::string::npos);
  const nlohmann::json& report = outcome.report;
  EXPECT_TRUE(report["parameters"]["m_e"]["value"].is_null());
  EXPECT_TRUE(report["rod_split"]["joint"]["value"].is_null());
  EXPECT_EQ(report["rod_split"]["verdict"], "not identifiable");
  EXPECT_GE(report["not_identifiable"].size(), 2u);
}

TEST(GoldenLogs, ValidationOnAnotherExcitation) {
  IdentifyRequest request;
  request.log = kGolden / "rigid.csv";
  request.config = kSourceDir / "data/identify-rigid.json";
  request.validate = kGolden / "rigid-validate.csv";
  const IdentifyOutcome outcome = run_identification(request);
  ASSERT_TRUE(outcome.validation.has_value());
  EXPECT_EQ(outcome.validation_samples, 1001);
  for (const ModelFit& m : *outcome.validation) {
    if (m.name == "rigid_body") {
      EXPECT_LT(m.relative_rms, 1e-12);
    } else if (m.name == "free_lumped") {
      EXPECT_LT(m.relative_rms, 0.02);
    } else if (m.name == "paper_split") {
      EXPECT_GT(m.relative_rms, 0.1);
    }
  }
  EXPECT_TRUE(outcome.report.contains("validation"));
}

// ---------------------------------------------------------------------------------------------
// Friction, on a log simulated here: noise-free lumped data are an exact regression.

class SampleSink final : public LogSink {
 public:
  void write(const LogRow& row) override {
    samples.push_back(row.t, row.theta, row.dtheta, row.ddtheta, row.tau, static_cast<long>(samples.size()) + 2);
  }
  IdentificationSamples samples;
};

TEST(Identify, RecoversFrictionFromNoiseFreeLumpedData) {
  const LoadedConfig config = load_config(
      kSourceDir / "data/identify-rigid.json",
      {"plant.model=lumped", "plant.rod_split=0.62", "plant.actuator.viscous_friction=[0.002,0.003,0.001]",
       "plant.actuator.coulomb_friction=[0.004,0.002,0.003]", "plant.actuator.coulomb_velocity=0.05",
       "plant.integrator.method=dopri5", "duration=2"});
  SampleSink sink;
  sink.samples.source = "simulated";
  ASSERT_TRUE(simulate(config.scenario, &sink).ok);
  Mechanism mechanism = load_mechanism(kSourceDir / "data/identify-rigid.json");
  mechanism.coulomb_velocity = 0.05;
  IdentifyOptions options;
  options.friction = true;
  const IdentificationResult r = identify(sink.samples, mechanism, options);
  ParameterVector expected = parameter_vector(config.scenario.plant.model.parameters, config.scenario.plant.actuator);
  for (int j = 0; j < kParameterCount; ++j) {
    EXPECT_NEAR(r.parameters[static_cast<std::size_t>(j)].value, expected[j], 1e-9 + 1e-7 * std::abs(expected[j]))
        << parameter_info()[static_cast<std::size_t>(j)].name;
  }
  EXPECT_NEAR(r.joint.value, 0.62, 1e-8);
}

// The start-up transient: an error that decays onto a plateau settles where it enters twice the
// plateau; a flat error, a small bump, or a log without theta_d has none.
TEST(StartupTransient, SettlesWhereTheErrorEntersTwiceItsLevelOverTheLastHalf) {
  IdentificationSamples samples;
  for (int k = 0; k <= 4000; ++k) {
    const double t = 1e-3 * k;
    samples.push_back(t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                      Eigen::Vector3d::Zero(), k + 2);
    samples.tracking_error.push_back(0.01 + 0.5 * std::exp(-t / 0.1));  // 0.51 rad, then 0.01
  }
  const std::optional<StartupTransient> found = find_startup_transient(samples);
  ASSERT_TRUE(found.has_value());
  // 0.5 exp(-t/0.1) <= 0.01 (the band 2 * 0.01 less the plateau): t = 0.1 ln 50 = 0.391 s.
  EXPECT_NEAR(found->settles_at_s, 0.1 * std::log(50.0), 1e-3);
  EXPECT_NEAR(found->settled_rad, 0.01, 1e-8);
  EXPECT_NEAR(found->peak_rad, 0.51, 1e-9);
  EXPECT_NEAR(found->suggested_from_s, 0.40, 1e-12);  // 0.3912 rounded up to 2 digits
  EXPECT_EQ(samples.from(found->suggested_from_s).t.front(), 0.4);
  EXPECT_EQ(samples.from(found->suggested_from_s).size(), 3601u);

  for (std::size_t k = 0; k < samples.size(); ++k) {  // a bump of at most 6 times the level
    samples.tracking_error[k] = 0.01 + 0.05 * std::exp(-samples.t[k] / 0.1);
  }
  EXPECT_FALSE(find_startup_transient(samples).has_value());
  samples.tracking_error.clear();
  EXPECT_FALSE(find_startup_transient(samples).has_value());
}

TEST(SplitAgreement, ChiSquareOfTheEstimatesAboutTheirWeightedMean) {
  SplitEstimate a, b, c;
  for (SplitEstimate* e : {&a, &b, &c}) e->identifiable = true;
  a.value = 0.50, a.std = 0.01;
  b.value = 0.52, b.std = 0.01;
  const SplitAgreement two = split_agreement({&a, &b}, 0.001);
  ASSERT_TRUE(two.tested);
  EXPECT_NEAR(two.weighted_mean, 0.51, 1e-15);
  EXPECT_NEAR(two.chi2, 2.0, 1e-12);
  EXPECT_EQ(two.degrees_of_freedom, 1);
  EXPECT_NEAR(two.p_value, 0.157299207050285, 1e-12);  // P(chi2_1 > 2) = erfc(1)
  EXPECT_TRUE(two.consistent);
  c.value = 0.60, c.std = 0.005;  // weight 4: mean (50 + 52 + 4*60)/6 = 57
  const SplitAgreement three = split_agreement({&a, &b, &c}, 0.001);
  EXPECT_NEAR(three.weighted_mean, 0.57, 1e-14);
  EXPECT_NEAR(three.chi2, 49.0 + 25.0 + 36.0, 1e-9);
  EXPECT_FALSE(three.consistent);
  EXPECT_TRUE(split_agreement({&a, &b, &c}, 0.2).consistent);  // all within the tolerance of each other
  SplitEstimate unknown;
  EXPECT_FALSE(split_agreement({&a, &unknown}, 0.01).tested);
}


// ---------------------------------------------------------------------------------------------
// Streaming least squares: each piece against the direct computation it replaces.

namespace streaming {

TEST(StreamingLeastSquares, TheTriangularFactorOfRowsAddedOneByOneHasTheirGramMatrix) {
  std::mt19937 random(7);
  std::normal_distribution<double> normal;
  const int columns = 7;
  const long rows = 3 * TriangularFactor::kPendingRows + 123;  // several compressions and a partial one
  Eigen::MatrixXd a(rows, columns);
  for (long i = 0; i < rows; ++i) {
    for (int j = 0; j < columns; ++j) a(i, j) = normal(random) * std::pow(10.0, j - 3);  // columns 1e-3 .. 1e3
  }
  TriangularFactor factor(columns);
  for (long i = 0; i < rows; ++i) factor.add(a.row(i));
  const Eigen::MatrixXd r = factor.factor();
  EXPECT_TRUE(r.isUpperTriangular());
  const Eigen::MatrixXd gram = a.transpose() * a;
  const Eigen::MatrixXd scale = gram.diagonal().cwiseSqrt().cwiseInverse().asDiagonal();
  EXPECT_LT((scale * (r.transpose() * r - gram) * scale).cwiseAbs().maxCoeff(), 1e-13);
  // Merging two halves' factors is the factor of all rows.
  TriangularFactor first(columns), second(columns);
  for (long i = 0; i < rows; ++i) (i < rows / 3 ? first : second).add(a.row(i));
  TriangularFactor merged(columns);
  merged.merge(first.factor());
  merged.merge(second.factor());
  const Eigen::MatrixXd m = merged.factor();
  EXPECT_LT((scale * (m.transpose() * m - gram) * scale).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(StreamingLeastSquares, TheMovingSumMeatIsTheBartlettLagSum) {
  // Scores with some autocorrelation; the meat by moving sums against the lag sums of
  // newey_west_covariance's definition, for lags 0 .. n/4.
  std::mt19937 random(11);
  std::normal_distribution<double> normal;
  const int p = 4;
  const long n = 5000;
  Eigen::MatrixXd scores(n, p);
  Eigen::RowVectorXd previous = Eigen::RowVectorXd::Zero(p);
  for (long k = 0; k < n; ++k) {
    for (int j = 0; j < p; ++j) scores(k, j) = 0.8 * previous[j] + normal(random) * (1 + j);
    previous = scores.row(k);
  }
  for (const long lag : {0L, 1L, 7L, 80L, n / 4}) {
    NeweyWestAccumulator accumulator(p, lag);
    for (long k = 0; k < n; ++k) accumulator.add(scores.row(k).transpose());
    Eigen::MatrixXd direct = scores.transpose() * scores;
    for (long l = 1; l <= lag; ++l) {
      const Eigen::MatrixXd gamma = scores.topRows(n - l).transpose() * scores.bottomRows(n - l);
      direct += (1.0 - static_cast<double>(l) / static_cast<double>(lag + 1)) * (gamma + gamma.transpose());
    }
    const Eigen::MatrixXd meat = accumulator.meat();
    EXPECT_LT((meat - direct).cwiseAbs().maxCoeff(), 1e-11 * direct.cwiseAbs().maxCoeff()) << "lag " << lag;
    EXPECT_EQ(accumulator.count(), n);
  }
}

TEST(StreamingLeastSquares, TheSpoolGivesBackEveryRowInOrderFromMemoryAndFromItsFile) {
  const int width = 9;
  const long rows = static_cast<long>(RowSpool::kMemoryBytes / sizeof(double) / width) * 2 + 17;  // spills twice
  RowSpool spool(width, "test");
  std::vector<double> row(width);
  for (long r = 0; r < rows; ++r) {
    for (int c = 0; c < width; ++c) row[static_cast<std::size_t>(c)] = static_cast<double>(r) + 0.1 * c;
    spool.append(row.data());
  }
  EXPECT_TRUE(spool.on_disk());
  EXPECT_EQ(spool.rows(), rows);
  for (int pass = 0; pass < 2; ++pass) {
    long next = 0;
    bool in_order = true;
    spool.read([&](const double* block, long count) {
      for (long r = 0; r < count; ++r, ++next) {
        for (int c = 0; c < width; ++c) in_order = in_order && block[r * width + c] == static_cast<double>(next) + 0.1 * c;
      }
    });
    EXPECT_EQ(next, rows);
    EXPECT_TRUE(in_order);
  }
}

TEST(StreamingLeastSquares, StreamingAndInMemoryIdentificationAgree) {
  // The streaming fit (factors, moving sums) against the in-memory one (every row, the lag sums)
  // on a golden log, with friction and estimated derivatives (the Savitzky–Golay correlation lag).
  const Mechanism mechanism = load_mechanism(kSourceDir / "data/identify-rigid.json");
  LogReadOptions read;
  read.estimate_derivatives = true;
  const IdentificationLog log(kGolden / "rigid.csv", read);
  IdentifyOptions options;
  options.friction = true;
  const IdentificationResult streamed = identify(StreamingRegression({&log}, mechanism, true), mechanism, options);
  const IdentificationResult direct = identify(log.collect(), mechanism, options);
  EXPECT_EQ(streamed.samples, direct.samples);
  EXPECT_EQ(streamed.covariance_lag, direct.covariance_lag);
  EXPECT_EQ(streamed.covariance_correlated, 80);
  for (std::size_t j = 0; j < streamed.parameters.size(); ++j) {
    const ParameterEstimate &s = streamed.parameters[j], &d = direct.parameters[j];
    EXPECT_EQ(s.identifiable, d.identifiable) << j;
    EXPECT_NEAR(s.value, d.value, 1e-10 * std::abs(d.value) + 1e-15) << j;
    EXPECT_NEAR(s.std, d.std, 1e-10 * d.std) << j;
    EXPECT_NEAR(s.std_ordinary, d.std_ordinary, 1e-10 * d.std_ordinary) << j;
  }
  for (const auto& [s, d] : {std::pair{&streamed.joint, &direct.joint}, {&streamed.inertial, &direct.inertial},
                              {&streamed.gravity, &direct.gravity}}) {
    EXPECT_NEAR(s->value, d->value, 1e-10 * std::abs(d->value));
    EXPECT_NEAR(s->std, d->std, 1e-10 * d->std);
  }
  ASSERT_EQ(streamed.models.size(), direct.models.size());
  for (std::size_t m = 0; m < streamed.models.size(); ++m) {
    EXPECT_NEAR(streamed.models[m].relative_rms, direct.models[m].relative_rms, 1e-10 * direct.models[m].relative_rms + 1e-13)
        << streamed.models[m].name;
  }
}

}  // namespace streaming

}  // namespace
}  // namespace delta
