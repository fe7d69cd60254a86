#pragma once
// Identification (docs/model.md §5): the lumped model's base parameters fitted to logged torques,
// the rod split α tested against the paper's 2/3, and the fitted models compared.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "delta/dynamics.hpp"
#include "delta/identification_data.hpp"
#include "delta/linear_fit.hpp"
#include "delta/regressor.hpp"

namespace delta {

/// What identification knows of the mechanism: geometry and gravity for the regressor, the
/// component masses and half-disk terms for the split test.
struct Mechanism {
  Geometry geometry;
  double gravity = 9.81;          // [m/s²]
  MassProperties masses;
  DiskOverrides disk;
  double rotor_inertia = 0;       // n² J_m [kg·m²], added to the known part of I_arm
  double coulomb_velocity = 0.01; // ω_s [rad/s] of the f_c tanh(θ̇/ω_s) columns
  std::string source;             // where it came from, for the report
};

struct IdentifyOptions {
  bool friction = false;          // fit b_i and f_c,i too
  double split_tolerance = 0.01;  // docs/model.md §5 verdict rule
  LossSettings loss;
};

/// The paper's rod split.
inline constexpr double kPaperRodSplit = 2.0 / 3.0;

/// Regressor columns whose norm is below this fraction of the largest are "not excited".
inline constexpr double kExcitationThreshold = 1e-8;
/// A column-scaled regressor with a larger condition number has a parameter combination
/// the data cannot separate; the most involved parameter is declared not identifiable.
inline constexpr double kConditionLimit = 1e6;
/// A split whose torque column is below this fraction of the torque norm is not excited.
inline constexpr double kSplitExcitationThreshold = 1e-6;

struct ParameterEstimate {
  bool fitted = false;        // part of this fit (friction only with IdentifyOptions::friction)
  bool identifiable = false;  // false: value and std are meaningless and not reported
  double value = 0;
  double std = 0;             // honest (Newey–West, correlated residuals): what intervals use
  double std_ordinary = 0;    // σ̂ √((AᵀA)⁻¹): independent residuals assumed
  bool at_bound = false;      // held at its lower bound (0): std is that of the free quadratic
  std::string reason;         // why not identifiable
};

struct SplitEstimate {
  bool identifiable = false;
  double value = 0, std = 0;           // std: honest (Newey–West); the verdict uses it
  double ci95_low = 0, ci95_high = 0;
  double std_ordinary = 0;             // independent residuals assumed, for comparison
  double ci95_ordinary_low = 0, ci95_ordinary_high = 0;
  std::string verdict = "not identifiable";  // "consistent" | "rejected" | "not identifiable"
  std::string reason;
};

/// One model's torque prediction τ = Y π + k y_k and how well it fits.
struct ModelFit {
  std::string name;
  std::string description;
  int fitted_parameters = 0;
  ParameterVector parameters = ParameterVector::Zero();  // π (friction included)
  double rod_coupling = 0;                               // k [kg] (rigid-body model only)
  Eigen::Vector3d torque_rms = Eigen::Vector3d::Zero();  // residual RMS per joint [N·m]
  double relative_rms = 0;  // residual RMS / torque RMS, all joints
};

/// A set of samples turned into regression data (built once, used by every fit).
struct RegressionData {
  RowMajorMatrix design;           // 3N × kParameterCount, Y of each sample stacked
  Eigen::VectorXd coupling;        // 3N, ∂τ/∂k (the rigid model's rod coupling column)
  Eigen::VectorXd torque;          // 3N, τ
};
/// Throws InputError (naming the file and line) at a singular or unreachable logged pose.
RegressionData build_regression(const IdentificationSamples& samples, const Mechanism& mechanism);

struct IdentificationResult {
  long samples = 0;
  double t_from = 0, t_to = 0;  // window of the samples used [s]
  long covariance_lag = 0;         // Newey–West bandwidth of every interval [samples] (newey_west_lag)
  long covariance_correlated = 0;  // samples apart that share an error by construction (2M for SG derivatives)
  std::array<ParameterEstimate, kParameterCount> parameters;
  double condition_number = 0;  // column-scaled regressor of the excited, fitted columns
  Eigen::Vector3d residual_rms = Eigen::Vector3d::Zero();  // free lumped fit [N·m]
  Eigen::Vector3d torque_rms = Eigen::Vector3d::Zero();    // of the data [N·m]
  SplitEstimate joint, inertial, gravity;
  std::string split_statement;  // one line: is the paper's 2/3 consistent with the data?
  std::vector<std::string> statements;  // not-identifiable parameters and other findings
  std::vector<ModelFit> models;  // paper_split, fitted_split, fitted_split_pair, free_lumped, rigid_body
  int ceres_iterations = 0;      // of the free lumped fit
  bool ceres_restarted = false;  // Ceres stalled on a bound and was restarted (see linear_fit.hpp)
};

/// π of the lumped model with the mechanism's component masses and a split (α_I in the inertial,
/// α_G in the gravity terms); rotor inertia included, no friction.
ParameterVector split_parameters(const Mechanism& mechanism, double inertial, double gravity);

IdentificationResult identify(const IdentificationSamples& samples, const Mechanism& mechanism,
                              const IdentifyOptions& options);

/// Residual RMS per joint [N·m] and relative RMS of a model on other data (validation).
ModelFit evaluate_model(const ModelFit& model, const RegressionData& data);

}  // namespace delta
