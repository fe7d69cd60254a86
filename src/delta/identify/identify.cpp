#include "delta/identify/identify.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "delta/errors.hpp"
#include "delta/io/json_reader.hpp"
#include "delta/model/kinematics.hpp"
#include "delta/identify/robust_covariance.hpp"
#include "delta/identify/streaming_least_squares.hpp"

namespace delta {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kZ95 = 1.959963984540054;  // two-sided 95% normal quantile
// The share of the torque rms a free lumped fit may leave unexplained before its split is no
// evidence: the shipped logs leave 0.5-2.8 % (model error and noise), a log of another device or
// with wrong columns far more.
constexpr double kMisfitShare = 0.05;
// The same for the rigid-body model of the mechanism given: a real device is a rigid-body one, and
// a simulated lumped device (the paper's model taken literally) differs from it by up to 15 % on
// the shipped excitations; beyond 20 % the mechanism given is not the device's.
constexpr double kRigidMisfitShare = 0.20;

std::string format(double value, int precision = 4) { return format_number(value, precision); }

// What makes column j of Y non-zero, for "not excited" messages.
std::string excited_by(int j) {
  switch (j) {
    case 0: return "platform acceleration";
    case 1: return "gravity (g > 0)";
    case 2: return "joint acceleration";
    case 3: case 4: return "arm angles under gravity";
    default: return "joint velocity";
  }
}

std::string vector_text(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(6);
  out << '(' << v[0] << ", " << v[1] << ", " << v[2] << ')';
  return out.str();
}

// Condition number of A with its columns scaled to unit norm, and the right singular vector
// of its smallest singular value (from the scaled Gram matrix: accurate to about 1e7).
struct ScaledSpectrum {
  double condition = 1;
  Eigen::VectorXd weakest;
};
ScaledSpectrum scaled_spectrum(Eigen::MatrixXd gram) {
  ScaledSpectrum spectrum;
  if (gram.cols() == 0) return spectrum;
  const Eigen::VectorXd scale = gram.diagonal().cwiseSqrt().cwiseInverse();
  gram = scale.asDiagonal() * gram * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(gram);
  const Eigen::VectorXd lambda = eigen.eigenvalues();  // ascending
  spectrum.condition = lambda[0] > 0 ? std::sqrt(lambda[lambda.size() - 1] / lambda[0]) : kInfinity;
  spectrum.weakest = eigen.eigenvectors().col(0);
  return spectrum;
}

// R C: a fit's columns through the factor of all rows, so that |Z C x − Z c| = |R C x − R c|.
Eigen::MatrixXd factored_design(const RegressionFactors& factors, const FitDesign& fit) {
  Eigen::MatrixXd kept(static_cast<long>(factors.columns.size()), fit.columns.cols());
  for (Eigen::Index c = 0; c < fit.columns.cols(); ++c) kept.col(c) = factors.kept(fit.columns.col(c));
  return factors.all * kept;
}

// (Z C)ᵀ (Z C) from the factors.
Eigen::MatrixXd gram(const RegressionFactors& factors, const FitDesign& fit) {
  const Eigen::MatrixXd design = factored_design(factors, fit);
  return design.transpose() * design;
}

// The verdict rule of docs/model.md §5 on one split estimate.
SplitEstimate judge_split(double value, double std, double std_ordinary, double tolerance) {
  SplitEstimate split;
  split.value = value;
  split.std = std;
  split.std_ordinary = std_ordinary;
  split.ci95_low = value - kZ95 * std;
  split.ci95_high = value + kZ95 * std;
  split.ci95_ordinary_low = value - kZ95 * std_ordinary;
  split.ci95_ordinary_high = value + kZ95 * std_ordinary;
  if (!std::isfinite(value) || !std::isfinite(std) || kZ95 * std > 0.5) {
    split.reason = "its 95% interval (+-" + format(kZ95 * std) +
                   ") is wider than half the physical range [0, 1]";
    return split;
  }
  split.identifiable = true;
  if (split.ci95_high < 0 || split.ci95_low > 1) {  // no mass distribution along a rod gives it
    split.verdict = "impossible";
    split.reason = "its 95% interval [" + format(split.ci95_low, 4) + ", " + format(split.ci95_high, 4) +
                   "] lies outside [0, 1], where every split of a rod's mass between its ends is";
    return split;
  }
  split.verdict = std::abs(value - kPaperRodSplit) <= std::max(kZ95 * std, tolerance) ? "consistent"
                                                                                      : "rejected";
  return split;
}

SplitEstimate not_identifiable(const std::string& reason) {
  SplitEstimate split;
  split.reason = reason;
  return split;
}

// A solved fit and its standard errors (honest: Newey–West; ordinary: independent residuals).
struct SolvedFit {
  FitDesign design;
  LinearSolution solution;
  Eigen::MatrixXd honest;  // set once the honest covariances are computed
  double std(long i) const {
    return solution.covariance_ok && std::isfinite(honest(i, i)) ? std::sqrt(std::max(honest(i, i), 0.0)) : kInfinity;
  }
  double std_ordinary(long i) const {
    return solution.covariance_ok ? std::sqrt(std::max(solution.covariance(i, i), 0.0)) : kInfinity;
  }
};

RegressionVector unit(int column) { return RegressionVector::Unit(column); }

RegressionVector padded(const ParameterVector& pi) {
  RegressionVector v = RegressionVector::Zero();
  v.head<kParameterCount>() = pi;
  return v;
}

// The columns of Z numbered in `columns`, as a fit's C.
FitDesign selection(const std::vector<int>& columns, const RegressionVector& target, int unbounded = 0) {
  FitDesign fit;
  fit.columns = Eigen::Matrix<double, kRegressionColumns, Eigen::Dynamic>::Zero(kRegressionColumns, static_cast<long>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) fit.columns(columns[c], static_cast<long>(c)) = 1.0;
  fit.target = target;
  fit.unbounded = unbounded;
  return fit;
}

// Given columns (as combinations of Z's), then the friction columns.
FitDesign with_friction(const std::vector<RegressionVector>& leading, const std::vector<int>& friction,
                        const RegressionVector& target, int unbounded) {
  FitDesign fit = selection(friction, target, unbounded);
  Eigen::Matrix<double, kRegressionColumns, Eigen::Dynamic> columns(kRegressionColumns, static_cast<long>(leading.size()) + fit.columns.cols());
  for (std::size_t c = 0; c < leading.size(); ++c) columns.col(static_cast<long>(c)) = leading[c];
  columns.rightCols(fit.columns.cols()) = fit.columns;
  fit.columns = columns;
  return fit;
}

Eigen::VectorXd lower_bounds(const FitDesign& fit) {
  Eigen::VectorXd lower = Eigen::VectorXd::Zero(fit.columns.cols());
  lower.head(fit.unbounded).setConstant(-kInfinity);
  return lower;
}

// The three columns kept of Z in use with or without friction.
std::vector<int> regression_columns(bool friction) {
  std::vector<int> columns;
  for (int j = 0; j < kRegressionColumns; ++j) {
    if (friction || j < kMassParameterCount || j >= kParameterCount) columns.push_back(j);
  }
  return columns;
}

// The factors of rows added one sample at a time.
class FactorBuilder {
 public:
  explicit FactorBuilder(bool friction) : columns_(regression_columns(friction)) {
    for (TriangularFactor& joint : joints_) joint = TriangularFactor(static_cast<int>(columns_.size()));
  }
  void add(const RegressionRows& z) {
    Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kRegressionColumns> row(static_cast<long>(columns_.size()));
    for (int j = 0; j < 3; ++j) {
      for (std::size_t c = 0; c < columns_.size(); ++c) row[static_cast<long>(c)] = z(j, columns_[c]);
      joints_[static_cast<std::size_t>(j)].add(row);
    }
    ++samples_;
  }
  RegressionFactors finish() {
    RegressionFactors factors;
    factors.columns = columns_;
    factors.samples = samples_;
    TriangularFactor all(static_cast<int>(columns_.size()));
    for (std::size_t j = 0; j < 3; ++j) {
      factors.joint[j] = joints_[j].factor();
      all.merge(factors.joint[j]);
    }
    factors.all = all.factor();
    return factors;
  }

 private:
  std::vector<int> columns_;
  std::array<TriangularFactor, 3> joints_;
  long samples_ = 0;
};

SampleSpan span_of(const std::vector<const IdentificationLog*>& logs, long samples, double t_from, double t_to) {
  SampleSpan span;
  span.samples = samples;
  span.t_from = t_from;
  span.t_to = t_to;
  // Residuals of derivatives from a Savitzky–Golay window of 2M+1 samples share errors up to
  // 2M samples apart (docs/identification.md, "Intervals").
  for (const IdentificationLog* log : logs) {
    if (log->derivatives() == DerivativeSource::estimated) span.correlated = std::max(span.correlated, 2L * log->differentiator().half_width);
  }
  return span;
}

// Calls add(rows) for each sample of the logs with t >= from, and returns their span.
template <class Add>
SampleSpan each_sample(const std::vector<const IdentificationLog*>& logs, const Mechanism& mechanism, double from, Add&& add) {
  long samples = 0;
  double t_from = 0, t_to = 0;
  for (const IdentificationLog* log : logs) {
    log->for_each([&](const IdentificationSample* block, long count) {
      for (long i = 0; i < count; ++i) {
        if (samples == 0) t_from = block[i].t;
        t_to = block[i].t;
        ++samples;
        add(regression_rows(mechanism, block[i], log->source()));
      }
    }, from);
  }
  return span_of(logs, samples, t_from, t_to);
}

}  // namespace

RegressionRows regression_rows(const Mechanism& mechanism, const IdentificationSample& sample, const std::string& source) {
  ChainState chain;
  try {
    chain = evaluate_chain(mechanism.geometry, sample.theta, sample.dtheta);
  } catch (const KinematicError& error) {
    throw InputError(source + ":" + std::to_string(sample.line) + ": theta = " + vector_text(sample.theta) +
                     " rad is not a regular pose of this mechanism (" + error.what() +
                     "); is --config the mechanism that made the log?");
  }
  RegressionRows z;
  z.leftCols<kParameterCount>() = regressor(mechanism.geometry, mechanism.gravity, chain, sample.ddtheta, mechanism.coulomb_velocity);
  z.col(kCouplingColumn) = rod_coupling_column(mechanism.geometry, chain, sample.ddtheta);
  z.col(kTorqueColumn) = sample.tau;
  return z;
}

Eigen::VectorXd RegressionFactors::kept(const RegressionVector& v) const {
  Eigen::VectorXd out(static_cast<long>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) out[static_cast<long>(c)] = v[columns[c]];
  return out;
}

double RegressionFactors::norm(const RegressionVector& v) const { return (all * kept(v)).norm(); }

Eigen::Vector3d RegressionFactors::joint_rms(const RegressionVector& v) const {
  const Eigen::VectorXd w = kept(v);
  Eigen::Vector3d rms;
  for (std::size_t j = 0; j < 3; ++j) rms[static_cast<long>(j)] = (joint[j] * w).norm();
  return rms / std::sqrt(static_cast<double>(std::max(samples, 1L)));
}

StreamingRegression::StreamingRegression(std::vector<const IdentificationLog*> logs, const Mechanism& mechanism,
                                         bool friction, double from)
    : logs_(std::move(logs)), mechanism_(&mechanism), from_(from) {
  FactorBuilder builder(friction);
  span_ = each_sample(logs_, mechanism, from_, [&builder](const RegressionRows& z) { builder.add(z); });
  factors_ = builder.finish();
}

StreamingRegression::StreamingRegression(const std::vector<const StreamingRegression*>& parts)
    : mechanism_(parts.front()->mechanism_), from_(parts.front()->from_) {
  const RegressionFactors& first = parts.front()->factors_;
  factors_.columns = first.columns;
  const int c = static_cast<int>(first.columns.size());
  std::array<TriangularFactor, 3> joints{TriangularFactor(c), TriangularFactor(c), TriangularFactor(c)};
  TriangularFactor all(c);
  for (const StreamingRegression* part : parts) {
    logs_.insert(logs_.end(), part->logs_.begin(), part->logs_.end());
    for (std::size_t j = 0; j < 3; ++j) joints[j].merge(part->factors_.joint[j]);
    all.merge(part->factors_.all);
    factors_.samples += part->factors_.samples;
  }
  for (std::size_t j = 0; j < 3; ++j) factors_.joint[j] = joints[j].factor();
  factors_.all = all.factor();
  span_ = span_of(logs_, factors_.samples, parts.front()->span_.t_from, parts.back()->span_.t_to);
}

LinearSolution StreamingRegression::solve(const FitDesign& fit, const LossSettings& loss) const {
  if (loss.type != LossSettings::Type::none) throw RunError("a robust loss needs the samples in memory (InMemoryRegression)");
  LinearProblem problem;
  problem.design = factored_design(factors_, fit);
  problem.target = factors_.all * factors_.kept(fit.target);
  problem.lower = lower_bounds(fit);
  problem.observations = 3 * factors_.samples;
  return solve_linear(problem, loss);
}

namespace {

// Each fit's score at each sample, visit(f, g_k), in sample order. The fit's residual is Z w,
// w = c − C x̂, and its score at sample k is Cᵀ Z_kᵀ Z_k w.
template <typename Visit>
void each_score(const std::vector<const IdentificationLog*>& logs, const Mechanism& mechanism, double from,
                const std::vector<const FitDesign*>& fits, const std::vector<const LinearSolution*>& solutions, Visit&& visit) {
  std::vector<RegressionVector> weights;
  for (std::size_t f = 0; f < fits.size(); ++f) weights.push_back(fits[f]->target - fits[f]->columns * solutions[f]->value);
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kRegressionColumns, 1> score;
  each_sample(logs, mechanism, from, [&](const RegressionRows& z) {
    for (std::size_t f = 0; f < fits.size(); ++f) {
      const RegressionVector u = z.transpose() * (z * weights[f]);
      const auto& columns = fits[f]->columns;
      score.resize(columns.cols());
      for (Eigen::Index i = 0; i < columns.cols(); ++i) score[i] = columns.col(i).dot(u);
      visit(f, score);
    }
  });
}

void refuse_robust_loss(const LossSettings& loss) {
  if (loss.type != LossSettings::Type::none) throw RunError("a robust loss needs the samples in memory (InMemoryRegression)");
}

}  // namespace

std::vector<Eigen::MatrixXd> StreamingRegression::honest_covariances(const std::vector<const FitDesign*>& fits,
                                                                     const std::vector<const LinearSolution*>& solutions,
                                                                     long lag, const LossSettings& loss) const {
  refuse_robust_loss(loss);
  std::vector<NeweyWestAccumulator> meats;
  for (const FitDesign* fit : fits) meats.emplace_back(static_cast<int>(fit->columns.cols()), lag);
  each_score(logs_, *mechanism_, from_, fits, solutions, [&](std::size_t f, const auto& score) { meats[f].add(score); });
  std::vector<Eigen::MatrixXd> covariances;
  for (std::size_t f = 0; f < fits.size(); ++f) {
    covariances.push_back(
        newey_west_sandwich(gram(factors_, *fits[f]), meats[f].meat(), meats[f].white_meat(), factors_.samples, lag));
  }
  return covariances;
}

double StreamingRegression::score_bandwidth(const std::vector<const FitDesign*>& fits,
                                            const std::vector<const LinearSolution*>& solutions, const LossSettings& loss) const {
  refuse_robust_loss(loss);
  std::vector<ScoreAutocorrelation> scores;
  for (const FitDesign* fit : fits) scores.emplace_back(static_cast<int>(fit->columns.cols()));
  each_score(logs_, *mechanism_, from_, fits, solutions, [&](std::size_t f, const auto& score) { scores[f].add(score); });
  double largest = 0;
  for (const ScoreAutocorrelation& s : scores) largest = std::max(largest, s.bandwidth());
  return largest;
}

InMemoryRegression::InMemoryRegression(const IdentificationSamples& samples, const Mechanism& mechanism, bool friction) {
  const long n = static_cast<long>(samples.size());
  rows_.reserve(static_cast<std::size_t>(3 * kRegressionColumns * n));
  IdentificationSample sample;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    sample.t = samples.t[k];
    sample.line = samples.lines[k];
    sample.theta = samples.theta[k];
    sample.dtheta = samples.dtheta[k];
    sample.ddtheta = samples.ddtheta[k];
    sample.tau = samples.tau[k];
    add(regression_rows(mechanism, sample, samples.source));
  }
  span_.samples = n;
  if (n > 0) {
    span_.t_from = samples.t.front();
    span_.t_to = samples.t.back();
  }
  span_.correlated = samples.derivatives == DerivativeSource::estimated ? 2L * samples.differentiator.half_width : 0L;
  finish(friction);
}

InMemoryRegression::InMemoryRegression(const std::vector<const IdentificationLog*>& logs, const Mechanism& mechanism,
                                       bool friction, double from) {
  span_ = each_sample(logs, mechanism, from, [this](const RegressionRows& z) { add(z); });
  finish(friction);
}

void InMemoryRegression::add(const RegressionRows& rows) { rows_.insert(rows_.end(), rows.data(), rows.data() + rows.size()); }

void InMemoryRegression::finish(bool friction) {
  FactorBuilder builder(friction);
  const long n = static_cast<long>(rows_.size()) / (3 * kRegressionColumns);
  for (long k = 0; k < n; ++k) builder.add(Eigen::Map<const RegressionRows>(rows_.data() + 3 * kRegressionColumns * k));
  factors_ = builder.finish();
}

namespace {

// Z C and Z c of a fit, from Z's rows.
std::pair<RowMajorMatrix, Eigen::VectorXd> design_and_target(const std::vector<double>& rows, const FitDesign& fit) {
  const long n = static_cast<long>(rows.size()) / kRegressionColumns;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, kRegressionColumns, Eigen::RowMajor>> z(rows.data(), n, kRegressionColumns);
  return {z * fit.columns, z * fit.target};
}

}  // namespace

LinearSolution InMemoryRegression::solve(const FitDesign& fit, const LossSettings& loss) const {
  auto [design, target] = design_and_target(rows_, fit);
  LinearProblem problem;
  problem.design = std::move(design);
  problem.target = std::move(target);
  problem.lower = lower_bounds(fit);
  return solve_linear(problem, loss);
}

double InMemoryRegression::score_bandwidth(const std::vector<const FitDesign*>& fits,
                                           const std::vector<const LinearSolution*>& solutions, const LossSettings& loss) const {
  double largest = 0;
  for (std::size_t f = 0; f < fits.size(); ++f) {
    const auto [design, target] = design_and_target(rows_, *fits[f]);
    ScoreAutocorrelation scores(static_cast<int>(design.cols()));
    add_scores(design, target - design * solutions[f]->value, 3, loss, scores);
    largest = std::max(largest, scores.bandwidth());
  }
  return largest;
}

std::vector<Eigen::MatrixXd> InMemoryRegression::honest_covariances(const std::vector<const FitDesign*>& fits,
                                                                    const std::vector<const LinearSolution*>& solutions,
                                                                    long lag, const LossSettings& loss) const {
  std::vector<Eigen::MatrixXd> covariances;
  for (std::size_t f = 0; f < fits.size(); ++f) {
    const auto [design, target] = design_and_target(rows_, *fits[f]);
    covariances.push_back(newey_west_covariance(design, target - design * solutions[f]->value, 3, lag, loss));
  }
  return covariances;
}

ParameterVector split_parameters(const Mechanism& mechanism, double inertial, double gravity) {
  ParameterVector pi = parameter_vector(
      lumped_parameters(mechanism.geometry, mechanism.masses, RodSplit{inertial, gravity}, mechanism.disk),
      ActuatorParameters{});
  pi[2] += mechanism.rotor_inertia;
  return pi;
}

RegressionData build_regression(const IdentificationSamples& samples, const Mechanism& mechanism) {
  const long n = static_cast<long>(samples.size());
  RegressionData data;
  data.design.resize(3 * n, kParameterCount);
  data.coupling.resize(3 * n);
  data.torque.resize(3 * n);
  IdentificationSample sample;
  for (long k = 0; k < n; ++k) {
    const auto s = static_cast<std::size_t>(k);
    sample.line = samples.lines[s];
    sample.theta = samples.theta[s];
    sample.dtheta = samples.dtheta[s];
    sample.ddtheta = samples.ddtheta[s];
    sample.tau = samples.tau[s];
    const RegressionRows z = regression_rows(mechanism, sample, samples.source);
    data.design.middleRows<3>(3 * k) = z.leftCols<kParameterCount>();
    data.coupling.segment<3>(3 * k) = z.col(kCouplingColumn);
    data.torque.segment<3>(3 * k) = samples.tau[s];
  }
  return data;
}

ModelFit evaluate_model(const ModelFit& model, const RegressionFactors& data) {
  ModelFit result = model;
  // The residual τ − Y π − k ∂τ/∂k is Z w.
  RegressionVector w = -padded(model.parameters);
  w[kCouplingColumn] = -model.rod_coupling;
  w[kTorqueColumn] = 1.0;
  result.torque_rms = data.joint_rms(w);
  const double torque_norm = data.norm(unit(kTorqueColumn));
  result.relative_rms = torque_norm > 0 ? data.norm(w) / torque_norm : 0.0;
  return result;
}

IdentificationResult identify(const IdentificationSamples& samples, const Mechanism& mechanism,
                              const IdentifyOptions& options) {
  return identify(InMemoryRegression(samples, mechanism, options.friction), mechanism, options);
}

namespace {

// What the steps of identify() share: the data, and the fits as they are made.
struct IdentifyWork {
  IdentifyWork(const RegressionSource& source_, const Mechanism& mechanism_, const IdentifyOptions& options_)
      : source(source_), mechanism(mechanism_), options(options_), data(source_.factors()), torque(unit(kTorqueColumn)) {}

  const RegressionSource& source;
  const Mechanism& mechanism;
  const IdentifyOptions& options;
  const RegressionFactors& data;
  RegressionVector torque;             // unit(kTorqueColumn): the target τ
  std::vector<int> columns;            // the fitted base (and friction) parameters that stay identifiable
  std::vector<int> friction_columns;   // the friction parameters among them
  std::optional<SolvedFit> free_fit, joint_fit, pair_fit;
  bool inertial_excited = false, gravity_excited = false, still_and_silent = false, pair_separable = true;
  ParameterVector paper_friction = ParameterVector::Zero();  // friction fitted beside the paper's split
  ModelFit rigid;

  SolvedFit solve(FitDesign design) const {
    SolvedFit fit;
    fit.design = std::move(design);
    fit.solution = source.solve(fit.design, options.loss);
    return fit;
  }
  // Friction alone, with the mass terms of a model fixed (target: τ minus that model's torque).
  ParameterVector friction_only(const RegressionVector& target) const {
    ParameterVector pi = ParameterVector::Zero();
    if (friction_columns.empty()) return pi;
    const SolvedFit fit = solve(selection(friction_columns, target));
    for (std::size_t f = 0; f < friction_columns.size(); ++f) pi[friction_columns[f]] = fit.solution.value[static_cast<long>(f)];
    return pi;
  }
};

void choose_columns(IdentifyWork& w, IdentificationResult& result) {
  const auto& info = parameter_info();
  // 1. Which parameters the data excite and can separate.
  const int fitted_count = w.options.friction ? kParameterCount : kMassParameterCount;
  double largest = 0.0;
  for (int j = 0; j < fitted_count; ++j) largest = std::max(largest, w.data.norm(unit(j)));
  for (int j = 0; j < fitted_count; ++j) {
    ParameterEstimate& p = result.parameters[static_cast<std::size_t>(j)];
    p.fitted = true;
    if (w.data.norm(unit(j)) <= kExcitationThreshold * largest) {
      p.reason = "not excited by these data (its regressor column is zero: no " + excited_by(j) + ")";
    } else {
      w.columns.push_back(j);
    }
  }
  bool first = true;
  while (!w.columns.empty()) {
    const ScaledSpectrum spectrum = scaled_spectrum(gram(w.data, selection(w.columns, w.torque)));
    if (first) result.condition_number = spectrum.condition;
    first = false;
    if (spectrum.condition <= kConditionLimit) break;
    // The parameter most involved in the weakest direction leaves the fit; the others in it
    // stay (they carry the combination) but are not identifiable one by one either.
    Eigen::Index worst = 0;
    spectrum.weakest.cwiseAbs().maxCoeff(&worst);
    std::vector<int> partners;
    std::string partner_names;
    for (Eigen::Index c = 0; c < spectrum.weakest.size(); ++c) {
      if (c != worst && std::abs(spectrum.weakest[c]) > 0.1) {
        partners.push_back(w.columns[static_cast<std::size_t>(c)]);
        partner_names += (partner_names.empty() ? "" : ", ") +
                         std::string(info[static_cast<std::size_t>(partners.back())].name);
      }
    }
    const int dropped = w.columns[static_cast<std::size_t>(worst)];
    const std::string dropped_name(info[static_cast<std::size_t>(dropped)].name);
    const std::string condition = "column-scaled condition number " + format(spectrum.condition, 3) +
                                  " > " + format(kConditionLimit, 3);
    result.parameters[static_cast<std::size_t>(dropped)].reason =
        "cannot be separated from " + (partner_names.empty() ? std::string("the other parameters") : partner_names) +
        " by these data (" + condition + "); left out of the fit";
    for (int partner : partners) {
      std::string& reason = result.parameters[static_cast<std::size_t>(partner)].reason;
      if (reason.empty()) {
        reason = "only a combination with " + dropped_name + " is determined by these data (" + condition + ")";
      }
    }
    w.columns.erase(w.columns.begin() + worst);
  }
  for (int j = 0; j < fitted_count; ++j) {
    const ParameterEstimate& p = result.parameters[static_cast<std::size_t>(j)];
    if (!p.reason.empty()) result.statements.push_back(std::string(info[static_cast<std::size_t>(j)].name) + ": not identifiable: " + p.reason);
  }
}

void solve_fits(IdentifyWork& w) {
  // 2. The fits: the free lumped model (every identifiable base parameter >= 0), and the rod split
  // with the mechanism's component masses (docs/model.md §5). All are solved first; their honest
  // covariances then come from one more pass over the samples.
  if (!w.columns.empty()) w.free_fit = w.solve(selection(w.columns, w.torque));

  const RegressionVector base = padded(split_parameters(w.mechanism, 0.0, 0.0));
  const RegressionVector y_inertial = padded(split_parameters(w.mechanism, 1.0, 0.0)) - base;
  const RegressionVector y_gravity = padded(split_parameters(w.mechanism, 0.0, 1.0)) - base;
  const RegressionVector split_target = w.torque - base;
  for (int j : w.columns) {
    if (j >= kMassParameterCount) w.friction_columns.push_back(j);
  }
  const double torque_norm = w.data.norm(w.torque);
  w.inertial_excited = w.data.norm(y_inertial) > kSplitExcitationThreshold * torque_norm;
  // A log that holds still with zero torque throughout (no motion, no load) carries nothing about
  // the masses: the gravity columns would be fitted to zero torque exactly, with a zero interval.
  w.still_and_silent = !w.inertial_excited && torque_norm <= 1e-12 * w.data.norm(y_gravity);
  w.gravity_excited = !w.still_and_silent && w.data.norm(y_gravity) > kSplitExcitationThreshold * torque_norm;
  w.paper_friction = w.friction_only(w.torque - padded(split_parameters(w.mechanism, kPaperRodSplit, kPaperRodSplit)));
  if (w.inertial_excited && w.gravity_excited) w.joint_fit = w.solve(with_friction({y_inertial + y_gravity}, w.friction_columns, split_target, 1));
  std::vector<RegressionVector> pair;
  if (w.inertial_excited) pair.push_back(y_inertial);
  if (w.gravity_excited) pair.push_back(y_gravity);
  w.pair_separable =
      pair.size() < 2 || scaled_spectrum(gram(w.data, with_friction(pair, w.friction_columns, split_target, 2))).condition <= kConditionLimit;
  if (!pair.empty() && w.pair_separable) {
    w.pair_fit = w.solve(with_friction(pair, w.friction_columns, split_target, static_cast<int>(pair.size())));
  }
  w.rigid.name = "rigid_body";
  w.rigid.description = "rigid-body model (exact rod energy), component masses from the mechanism";
  w.rigid.parameters = parameter_vector(rigid_parameters(w.mechanism.geometry, w.mechanism.masses, w.mechanism.disk),
                                      ActuatorParameters{});
  w.rigid.parameters[2] += w.mechanism.rotor_inertia;
  w.rigid.rod_coupling = w.mechanism.masses.long_rod / 3.0;
  if (!w.friction_columns.empty()) {
    RegressionVector target = w.torque - padded(w.rigid.parameters);
    target[kCouplingColumn] = -w.rigid.rod_coupling;
    w.rigid.parameters += w.friction_only(target);
    w.rigid.fitted_parameters = static_cast<int>(w.friction_columns.size());
  }
}

void honest_intervals(IdentifyWork& w, IdentificationResult& result) {
  // 3. The honest covariances of the fits that report intervals.
  {
    std::vector<SolvedFit*> fits;
    for (std::optional<SolvedFit>* fit : {&w.free_fit, &w.joint_fit, &w.pair_fit}) {
      if (*fit) fits.push_back(&**fit);
    }
    std::vector<const FitDesign*> designs;
    std::vector<const LinearSolution*> solutions;
    for (const SolvedFit* fit : fits) {
      designs.push_back(&fit->design);
      solutions.push_back(&fit->solution);
    }
    // The bandwidth from the residuals themselves (coloured noise needs a wider one than the
    // rule's), at least the rule's and the derivative filter's reach.
    // (Not with filtered derivatives, where newey_west_lag uses the filter's reach instead: a pass saved.)
    result.covariance_plug_in =
        fits.empty() || w.source.span().correlated > 0 ? 0.0 : w.source.score_bandwidth(designs, solutions, w.options.loss);
    result.covariance_lag = newey_west_lag(w.source.span().samples, w.source.span().correlated, result.covariance_plug_in);
    const std::vector<Eigen::MatrixXd> honest = w.source.honest_covariances(designs, solutions, result.covariance_lag, w.options.loss);
    for (std::size_t f = 0; f < fits.size(); ++f) fits[f]->honest = honest[f];
  }
}

ModelFit free_lumped_fit(const IdentifyWork& w, IdentificationResult& result) {
  const auto& info = parameter_info();
  // 4. The free lumped fit's parameters.
  ModelFit free_lumped;
  free_lumped.name = "free_lumped";
  free_lumped.description = "lumped model, every identifiable base parameter fitted";
  if (w.free_fit) {
    const LinearSolution& solution = w.free_fit->solution;
    const Eigen::VectorXd lower = lower_bounds(w.free_fit->design);
    result.ceres_iterations = solution.iterations;
    result.ceres_restarted = solution.restarted;
    for (std::size_t c = 0; c < w.columns.size(); ++c) {
      ParameterEstimate& p = result.parameters[static_cast<std::size_t>(w.columns[c])];
      const auto i = static_cast<long>(c);
      p.value = solution.value[i];
      p.std = std::sqrt(std::max(w.free_fit->honest(i, i), 0.0));
      p.std_ordinary = std::sqrt(std::max(solution.covariance(i, i), 0.0));
      p.at_bound = solution.value[i] <= lower[i];
      if (!solution.covariance_ok && p.reason.empty()) p.reason = "the covariance is singular";
      // A result is never a non-finite number: say why instead.
      if (p.reason.empty() && !(std::isfinite(p.value) && std::isfinite(p.std))) {
        p.reason = "the fit gave a non-finite value or standard error (the data overflow the least-squares problem)";
      }
      p.identifiable = solution.covariance_ok && p.reason.empty();
      free_lumped.parameters[w.columns[c]] = solution.value[i];
      if (p.at_bound && p.identifiable) {
        result.statements.push_back(std::string(info[static_cast<std::size_t>(w.columns[c])].name) +
                                    ": held at its bound 0 (the unconstrained fit is negative)");
      }
    }
    free_lumped.fitted_parameters = static_cast<int>(w.columns.size());
  }
  return free_lumped;
}

std::vector<ModelFit> split_verdicts(const IdentifyWork& w, IdentificationResult& result) {
  // 5. The split verdicts and their models.
  const auto friction_of = [&](const LinearSolution& solution, int split_count) {
    ParameterVector pi = ParameterVector::Zero();
    for (std::size_t f = 0; f < w.friction_columns.size(); ++f) {
      pi[w.friction_columns[f]] = solution.value[split_count + static_cast<long>(f)];
    }
    return pi;
  };
  const auto split_model = [&](const std::string& name, const std::string& description, double inertial,
                               double gravity, const ParameterVector& friction, int fitted) {
    ModelFit model;
    model.name = name;
    model.description = description;
    model.parameters = split_parameters(w.mechanism, inertial, gravity) + friction;
    model.fitted_parameters = fitted;
    return model;
  };
  const std::string no_inertial = "the data do not excite the inertial terms that carry it (no acceleration)";
  const std::string no_gravity = w.still_and_silent ? "the log holds still with zero torque throughout: there is no load to weigh the rods by"
                                                  : "the data do not excite the gravity terms that carry it";
  const double tolerance = w.options.split_tolerance;
  std::vector<ModelFit> split_models;
  // Paper split: α = 2/3 everywhere, only friction fitted.
  split_models.push_back(split_model("paper_split", "lumped model, the paper's alpha = 2/3, component masses from the mechanism",
                                     kPaperRodSplit, kPaperRodSplit, w.paper_friction, static_cast<int>(w.friction_columns.size())));
  // Joint split: one α in every term.
  if (w.joint_fit) {
    const SolvedFit& fit = *w.joint_fit;
    result.joint = judge_split(fit.solution.value[0], fit.std(0), fit.std_ordinary(0), tolerance);
    if (result.joint.identifiable) {
      split_models.push_back(split_model("fitted_split", "lumped model, one fitted alpha in every term",
                                         result.joint.value, result.joint.value, friction_of(fit.solution, 1),
                                         1 + static_cast<int>(w.friction_columns.size())));
    }
  } else {
    result.joint = not_identifiable(!w.inertial_excited ? no_inertial : no_gravity);
  }
  // Pair: α_I in the inertial terms, α_G in the gravity terms, fitted together.
  if (!w.pair_separable) {
    const std::string reason = "the data cannot separate the inertial from the gravity split";
    result.inertial = not_identifiable(reason);
    result.gravity = not_identifiable(reason);
  } else if (w.pair_fit) {
    const SolvedFit& fit = *w.pair_fit;
    long index = 0;
    double inertial_value = kPaperRodSplit, gravity_value = kPaperRodSplit;
    if (w.inertial_excited) {
      result.inertial = judge_split(fit.solution.value[index], fit.std(index), fit.std_ordinary(index), tolerance);
      inertial_value = fit.solution.value[index++];
    } else {
      result.inertial = not_identifiable(no_inertial);
    }
    if (w.gravity_excited) {
      result.gravity = judge_split(fit.solution.value[index], fit.std(index), fit.std_ordinary(index), tolerance);
      gravity_value = fit.solution.value[index++];
    } else {
      result.gravity = not_identifiable(no_gravity);
    }
    if (result.inertial.identifiable && result.gravity.identifiable) {
      split_models.push_back(split_model("fitted_split_pair",
                                         "lumped model, alpha_I in the inertial and alpha_G in the gravity terms",
                                         inertial_value, gravity_value, friction_of(fit.solution, static_cast<int>(index)),
                                         static_cast<int>(index + static_cast<long>(w.friction_columns.size()))));
    }
  } else {
    result.inertial = not_identifiable(no_inertial);
    result.gravity = not_identifiable(no_gravity);
  }
  return split_models;
}

// The one-line answer, and the split by term.
void split_statements(IdentificationResult& result, double tolerance) {
  const SplitEstimate& joint = result.joint;
  if (joint.verdict == "not identifiable") {
    result.split_statement = "The paper's rod split 2/3 cannot be tested on these data: " + joint.reason + ".";
  } else if (joint.verdict == "impossible") {
    result.split_statement = "The fitted split is alpha = " + format(joint.value, 5) + " +- " + format(kZ95 * joint.std, 2) + " (95%).";
  } else {
    const std::string estimate = "alpha = " + format(joint.value, 5) + " +- " + format(kZ95 * joint.std, 2) +
                                 " (95%)";
    const std::string rule = "max(1.96 sigma, tolerance " + format(tolerance, 3) + ") = " +
                             format(std::max(kZ95 * joint.std, tolerance), 3);
    const std::string gap = "|alpha - 2/3| = " + format(std::abs(joint.value - kPaperRodSplit), 3);
    result.split_statement = joint.verdict == "consistent"
                                 ? "The data are consistent with the paper's rod split 2/3: " + estimate + ", " + gap + " <= " + rule + "."
                                 : "The data reject the paper's rod split 2/3: " + estimate + ", " + gap + " > " + rule + ".";
  }
  if (result.inertial.identifiable && result.gravity.identifiable) {
    result.statements.push_back(
        "split by term: inertial alpha_I = " + format(result.inertial.value, 4) + " (" + result.inertial.verdict +
        "), gravity alpha_G = " + format(result.gravity.value, 4) + " (" + result.gravity.verdict +
        "); a rigid rod's centre of mass gives alpha_G = 1/2, while its effective inertial split depends on the motion (docs/model.md §2b)");
  }
}

// What makes this fit no evidence about the split, said before its verdict (docs/identification.md,
// "When the answer is not about the split"): an impossible split or mass, or a lumped model that
// leaves much of the torque unexplained even with every parameter free.
void state_doubts(IdentificationResult& result) {
  // First whether the models explain the data at all; a log that excites nothing leaves its
  // torque unexplained, so only where a split is tested.
  for (const char* wanted : {"free_lumped", "rigid_body"}) {
    for (const ModelFit& model : result.models) {
      if (!result.joint.identifiable || model.name != wanted) continue;
      if (model.name == "free_lumped" && model.relative_rms > kMisfitShare) {
        result.doubts.push_back("the lumped model leaves " + format(100 * model.relative_rms, 3) +
                                " % of the torque rms unexplained even with every parameter free (over " + format(100 * kMisfitShare, 2) +
                                " %: the model, the log's columns or the mechanism do not describe this device)");
      }
      if (model.name == "rigid_body" && model.relative_rms > kRigidMisfitShare) {
        result.doubts.push_back("the rigid-body model of the mechanism given misses " + format(100 * model.relative_rms, 3) +
                                " % of the torque rms (over " + format(100 * kRigidMisfitShare, 2) +
                                " %: a real device is a rigid-body one, so its masses or geometry are not the ones given)");
      } else if (model.name == "rigid_body" && model.relative_rms > kMisfitShare) {
        result.statements.push_back("the rigid-body model of the mechanism given misses " + format(100 * model.relative_rms, 3) +
                                    " % of the torque rms: if the log is from a rigid device, its masses or geometry are not the ones given");
      }
    }
  }
  for (const auto& [name, split] : {std::pair{"alpha", &result.joint}, std::pair{"alpha_I", &result.inertial},
                                    std::pair{"alpha_G", &result.gravity}}) {
    if (split->verdict == "impossible") {
      result.doubts.push_back(std::string(name) + " = " + format(split->value, 4) + " (95% interval [" + format(split->ci95_low, 4) +
                              ", " + format(split->ci95_high, 4) + "]) is outside [0, 1], where a rod's mass split must be");
    }
  }
  const auto& info = parameter_info();
  for (int j = 0; j < kParameterCount; ++j) {  // a device has mass and inertia
    const ParameterEstimate& p = result.parameters[static_cast<std::size_t>(j)];
    const std::string name(info[static_cast<std::size_t>(j)].name);
    if (p.fitted && p.identifiable && p.at_bound && (name == "m_e" || name == "m_e_grav" || name == "I_arm")) {
      result.doubts.push_back(name + " is held at 0 (the unconstrained fit is negative), which no device has");
    }
  }
  if (result.doubts.empty()) return;
  const std::size_t more = result.doubts.size() - 1;
  result.split_statement = "Not a finding about the paper's rod split: " + result.doubts.front() +
                           (more ? " (and " + std::to_string(more) + " more doubt" + (more > 1 ? "s" : "") + ", listed in the report)" : "") +
                           ". As fitted: " + result.split_statement;
}

}  // namespace

IdentificationResult identify(const RegressionSource& source, const Mechanism& mechanism,
                              const IdentifyOptions& options) {
  const RegressionFactors& data = source.factors();
  const SampleSpan& span = source.span();
  IdentificationResult result;
  result.samples = span.samples;
  result.t_from = span.t_from;
  result.t_to = span.t_to;
  result.covariance_correlated = span.correlated;
  IdentifyWork w(source, mechanism, options);
  result.torque_rms = data.joint_rms(w.torque);
  result.residual_rms = result.torque_rms;  // until a fit explains some of it
  choose_columns(w, result);
  solve_fits(w);
  honest_intervals(w, result);
  const ModelFit free_lumped = free_lumped_fit(w, result);
  const std::vector<ModelFit> split_models = split_verdicts(w, result);
  split_statements(result, options.split_tolerance);
  // 6. Models compared on these data.
  result.models = split_models;
  result.models.push_back(w.rigid);
  if (!w.columns.empty()) result.models.push_back(free_lumped);
  for (ModelFit& model : result.models) model = evaluate_model(model, w.data);
  for (const ModelFit& model : result.models) {
    if (model.name == "free_lumped") result.residual_rms = model.torque_rms;
  }
  state_doubts(result);
  return result;
}

}  // namespace delta
