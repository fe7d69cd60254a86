#pragma once
// Identification (docs/model.md §5): the lumped model's base parameters fitted to logged torques,
// the rod split α tested against the paper's 2/3, and the fitted models compared.
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "delta/model/dynamics.hpp"
#include "delta/identify/identification_data.hpp"
#include "delta/identify/linear_fit.hpp"
#include "delta/model/regressor.hpp"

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
  std::optional<double> control_period_s;  // the config's controller.period when it states one [s]: the default torque hold
  std::vector<std::string> warnings;       // the config's likely unit slips (commands/plausibility.hpp)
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
  std::string verdict = "not identifiable";  // "consistent" | "rejected" | "impossible" | "not identifiable"
                                             // impossible: the 95% interval lies outside [0, 1]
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

/// The regression matrix Z = [Y | ∂τ/∂k | τ], three rows (joints) a sample: the regressor, the
/// rigid model's rod coupling column and the measured torque. Every fit identify makes is
/// min |Z (C x − c)| for some columns C and target c in these 13 coordinates.
inline constexpr int kCouplingColumn = kParameterCount;
inline constexpr int kTorqueColumn = kParameterCount + 1;
inline constexpr int kRegressionColumns = kParameterCount + 2;
using RegressionVector = Eigen::Matrix<double, kRegressionColumns, 1>;
using RegressionRows = Eigen::Matrix<double, 3, kRegressionColumns, Eigen::RowMajor>;

/// Z's three rows at a sample. Throws InputError (naming `source`, the line and the pose) at a
/// singular or unreachable logged pose.
RegressionRows regression_rows(const Mechanism& mechanism, const IdentificationSample& sample, const std::string& source);

/// A set of samples turned into regression data, in memory (plots; docs/identification.md).
struct RegressionData {
  RowMajorMatrix design;           // 3N × kParameterCount, Y of each sample stacked
  Eigen::VectorXd coupling;        // 3N, ∂τ/∂k (the rigid model's rod coupling column)
  Eigen::VectorXd torque;          // 3N, τ
};
/// Throws InputError (naming the file and line) at a singular or unreachable logged pose.
RegressionData build_regression(const IdentificationSamples& samples, const Mechanism& mechanism);

/// Everything least squares needs of Z, whatever the number of samples: per joint j the upper
/// triangular R_j with R_jᵀ R_j = Z_jᵀ Z_j (Z_j: the rows of joint j), over the columns in use
/// (the friction columns only when friction is fitted).
struct RegressionFactors {
  std::vector<int> columns;              // Z's columns kept, ascending
  std::array<Eigen::MatrixXd, 3> joint;  // R_j
  Eigen::MatrixXd all;                   // R of all rows
  long samples = 0;
  /// v on the kept columns (its entries on the others must be zero: they are dropped).
  Eigen::VectorXd kept(const RegressionVector& v) const;
  double norm(const RegressionVector& v) const;           // |Z v|
  Eigen::Vector3d joint_rms(const RegressionVector& v) const;  // rms of Z v over the samples, per joint
};

/// One least-squares fit: min |Z (C x − c)| with x_i >= 0 for i >= unbounded.
struct FitDesign {
  Eigen::Matrix<double, kRegressionColumns, Eigen::Dynamic> columns;  // C
  RegressionVector target;                                            // c
  int unbounded = 0;
};

/// Which samples identify fits, and where their errors are shared.
struct SampleSpan {
  long samples = 0;
  double t_from = 0, t_to = 0;  // [s]
  long correlated = 0;  // samples apart that share an error by construction (2M for Savitzky–Golay derivatives)
};

/// What identify needs of its samples: their factors, the fits, and each fit's honest covariance.
class RegressionSource {
 public:
  virtual ~RegressionSource() = default;
  virtual const RegressionFactors& factors() const = 0;
  virtual const SampleSpan& span() const = 0;
  virtual LinearSolution solve(const FitDesign& fit, const LossSettings& loss) const = 0;
  /// The Newey–West covariance (robust_covariance.hpp) of each fit at its solution, at `lag`.
  virtual std::vector<Eigen::MatrixXd> honest_covariances(const std::vector<const FitDesign*>& fits,
                                                          const std::vector<const LinearSolution*>& solutions,
                                                          long lag, const LossSettings& loss) const = 0;
  /// Andrews' bandwidth of the fits' scores at their solutions (ScoreAutocorrelation), the
  /// largest over the fits [samples].
  virtual double score_bandwidth(const std::vector<const FitDesign*>& fits,
                                 const std::vector<const LinearSolution*>& solutions, const LossSettings& loss) const = 0;
};

/// Samples of one or more logs (one after the other, as one record) with t >= from, in memory that
/// does not grow with them: one pass now for the factors (Ceres fits the small triangular
/// problems they give), one later for all the honest covariances. Least squares only.
class StreamingRegression final : public RegressionSource {
 public:
  StreamingRegression(std::vector<const IdentificationLog*> logs, const Mechanism& mechanism, bool friction,
                      double from = -std::numeric_limits<double>::infinity());
  /// The logs of several parts, pooled: their factors merged, no pass over the samples.
  StreamingRegression(const std::vector<const StreamingRegression*>& parts);
  const RegressionFactors& factors() const override { return factors_; }
  const SampleSpan& span() const override { return span_; }
  LinearSolution solve(const FitDesign& fit, const LossSettings& loss) const override;
  std::vector<Eigen::MatrixXd> honest_covariances(const std::vector<const FitDesign*>& fits,
                                                  const std::vector<const LinearSolution*>& solutions, long lag,
                                                  const LossSettings& loss) const override;
  double score_bandwidth(const std::vector<const FitDesign*>& fits, const std::vector<const LinearSolution*>& solutions,
                         const LossSettings& loss) const override;

 private:
  std::vector<const IdentificationLog*> logs_;
  const Mechanism* mechanism_;
  double from_;
  RegressionFactors factors_;
  SampleSpan span_;
};

/// The same with Z's rows held in memory: every sample is a residual block (robust losses), and
/// the fits and covariances are computed from the rows directly (the independent check of the
/// streaming path).
class InMemoryRegression final : public RegressionSource {
 public:
  InMemoryRegression(const IdentificationSamples& samples, const Mechanism& mechanism, bool friction);
  /// The samples of logs, with t >= from.
  InMemoryRegression(const std::vector<const IdentificationLog*>& logs, const Mechanism& mechanism, bool friction,
                     double from = -std::numeric_limits<double>::infinity());
  const RegressionFactors& factors() const override { return factors_; }
  const SampleSpan& span() const override { return span_; }
  LinearSolution solve(const FitDesign& fit, const LossSettings& loss) const override;
  std::vector<Eigen::MatrixXd> honest_covariances(const std::vector<const FitDesign*>& fits,
                                                  const std::vector<const LinearSolution*>& solutions, long lag,
                                                  const LossSettings& loss) const override;
  double score_bandwidth(const std::vector<const FitDesign*>& fits, const std::vector<const LinearSolution*>& solutions,
                         const LossSettings& loss) const override;

 private:
  void add(const RegressionRows& rows);
  void finish(bool friction);
  std::vector<double> rows_;  // Z, row-major, 3 rows of kRegressionColumns a sample
  RegressionFactors factors_;
  SampleSpan span_;
};

struct IdentificationResult {
  long samples = 0;
  double t_from = 0, t_to = 0;  // window of the samples used [s]
  long covariance_lag = 0;         // Newey–West bandwidth of every interval [samples] (newey_west_lag)
  double covariance_plug_in = 0;   // Andrews' bandwidth of the fits' scores [samples], one input to it
  long covariance_correlated = 0;  // samples apart that share an error by construction (2M for SG derivatives)
  std::array<ParameterEstimate, kParameterCount> parameters;
  double condition_number = 0;  // column-scaled regressor of the excited, fitted columns
  Eigen::Vector3d residual_rms = Eigen::Vector3d::Zero();  // free lumped fit [N·m]
  Eigen::Vector3d torque_rms = Eigen::Vector3d::Zero();    // of the data [N·m]
  SplitEstimate joint, inertial, gravity;
  std::string split_statement;  // one line: is the paper's 2/3 consistent with the data?
  std::vector<std::string> doubts;  // why the fit is not evidence about the split (an impossible
                                    // estimate, a model that does not explain the data); first in
                                    // split_statement when there is one
  std::vector<std::string> statements;  // not-identifiable parameters and other findings
  std::vector<ModelFit> models;  // paper_split, fitted_split, fitted_split_pair, free_lumped, rigid_body
  int ceres_iterations = 0;      // of the free lumped fit
  bool ceres_restarted = false;  // Ceres stalled on a bound and was restarted (see linear_fit.hpp)
};

/// π of the lumped model with the mechanism's component masses and a split (α_I in the inertial,
/// α_G in the gravity terms); rotor inertia included, no friction.
ParameterVector split_parameters(const Mechanism& mechanism, double inertial, double gravity);

IdentificationResult identify(const RegressionSource& source, const Mechanism& mechanism,
                              const IdentifyOptions& options);
/// The same on samples in memory (InMemoryRegression).
IdentificationResult identify(const IdentificationSamples& samples, const Mechanism& mechanism,
                              const IdentifyOptions& options);

/// Residual RMS per joint [N·m] and relative RMS of a model on other data (validation).
ModelFit evaluate_model(const ModelFit& model, const RegressionFactors& data);

}  // namespace delta
