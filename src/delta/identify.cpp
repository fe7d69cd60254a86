#include "delta/identify.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "delta/errors.hpp"
#include "delta/json_reader.hpp"
#include "delta/kinematics.hpp"
#include "delta/robust_covariance.hpp"

namespace delta {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kZ95 = 1.959963984540054;  // two-sided 95% normal quantile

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

Eigen::Vector3d joint_rms(const Eigen::VectorXd& residual) {
  const long n = residual.size() / 3;
  const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> r(residual.data(), 3, n);
  return (r.rowwise().squaredNorm() / static_cast<double>(std::max(n, 1L))).cwiseSqrt();
}

// The regressor restricted to some columns, as a fresh matrix.
RowMajorMatrix select_columns(const RowMajorMatrix& design, const std::vector<int>& columns) {
  RowMajorMatrix out(design.rows(), static_cast<long>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) out.col(static_cast<long>(c)) = design.col(columns[c]);
  return out;
}

// Condition number of A with its columns scaled to unit norm, and the right singular vector
// of its smallest singular value (from the scaled Gram matrix: accurate to about 1e7).
struct ScaledSpectrum {
  double condition = 1;
  Eigen::VectorXd weakest;
};
ScaledSpectrum scaled_spectrum(const RowMajorMatrix& a) {
  ScaledSpectrum spectrum;
  if (a.cols() == 0) return spectrum;
  Eigen::MatrixXd gram = a.transpose() * a;
  const Eigen::VectorXd scale = gram.diagonal().cwiseSqrt().cwiseInverse();
  gram = scale.asDiagonal() * gram * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(gram);
  const Eigen::VectorXd lambda = eigen.eigenvalues();  // ascending
  spectrum.condition = lambda[0] > 0 ? std::sqrt(lambda[lambda.size() - 1] / lambda[0]) : kInfinity;
  spectrum.weakest = eigen.eigenvectors().col(0);
  return spectrum;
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
  split.verdict = std::abs(value - kPaperRodSplit) <= std::max(kZ95 * std, tolerance) ? "consistent"
                                                                                      : "rejected";
  return split;
}

SplitEstimate not_identifiable(const std::string& reason) {
  SplitEstimate split;
  split.reason = reason;
  return split;
}

// Fits free columns (split columns, then friction) to a target by Ceres; friction ≥ 0.
struct ColumnFit {
  LinearSolution solution;
  Eigen::VectorXd residual;
  Eigen::MatrixXd honest_covariance;  // Newey–West, at the fit's lag
  /// Honest and ordinary standard errors of parameter i (infinite when the covariance is singular).
  double std(long i) const {
    return solution.covariance_ok && std::isfinite(honest_covariance(i, i)) ? std::sqrt(std::max(honest_covariance(i, i), 0.0))
                                                                            : kInfinity;
  }
  double std_ordinary(long i) const {
    return solution.covariance_ok ? std::sqrt(std::max(solution.covariance(i, i), 0.0)) : kInfinity;
  }
};
ColumnFit fit_columns(const RowMajorMatrix& columns, const Eigen::VectorXd& target, int unbounded,
                      const LossSettings& loss, long lag) {
  LinearProblem problem;
  problem.design = columns;
  problem.target = target;
  problem.lower = Eigen::VectorXd::Zero(columns.cols());
  problem.lower.head(unbounded).setConstant(-kInfinity);
  ColumnFit fit;
  fit.solution = solve_linear(problem, loss);
  fit.residual = target - columns * fit.solution.value;
  fit.honest_covariance = newey_west_covariance(columns, fit.residual, problem.rows_per_block, lag, loss);
  return fit;
}

}  // namespace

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
  for (long k = 0; k < n; ++k) {
    const auto s = static_cast<std::size_t>(k);
    ChainState chain;
    try {
      chain = evaluate_chain(mechanism.geometry, samples.theta[s], samples.dtheta[s]);
    } catch (const KinematicError& error) {
      throw InputError(samples.source + ":" + std::to_string(samples.lines[s]) + ": theta = " +
                       vector_text(samples.theta[s]) + " rad is not a regular pose of this mechanism (" +
                       error.what() + "); is --config the mechanism that made the log?");
    }
    data.design.middleRows<3>(3 * k) =
        regressor(mechanism.geometry, mechanism.gravity, chain, samples.ddtheta[s], mechanism.coulomb_velocity);
    data.coupling.segment<3>(3 * k) = rod_coupling_column(mechanism.geometry, chain, samples.ddtheta[s]);
    data.torque.segment<3>(3 * k) = samples.tau[s];
  }
  return data;
}

ModelFit evaluate_model(const ModelFit& model, const RegressionData& data) {
  ModelFit result = model;
  const Eigen::VectorXd residual =
      data.torque - data.design * model.parameters - model.rod_coupling * data.coupling;
  result.torque_rms = joint_rms(residual);
  const double torque_norm = data.torque.norm();
  result.relative_rms = torque_norm > 0 ? residual.norm() / torque_norm : 0.0;
  return result;
}

IdentificationResult identify(const IdentificationSamples& samples, const Mechanism& mechanism,
                              const IdentifyOptions& options) {
  const RegressionData data = build_regression(samples, mechanism);
  IdentificationResult result;
  result.samples = static_cast<long>(samples.size());
  result.t_from = samples.t.front();
  result.t_to = samples.t.back();
  // Residuals of derivatives from a Savitzky–Golay window of 2M+1 samples share errors up to
  // 2M samples apart (docs/identification.md, "Intervals").
  const long correlated = samples.derivatives == DerivativeSource::estimated ? 2L * samples.differentiator.half_width : 0L;
  const long lag = newey_west_lag(static_cast<long>(samples.size()), correlated);
  result.covariance_lag = lag;
  result.covariance_correlated = correlated;
  result.torque_rms = joint_rms(data.torque);
  result.residual_rms = result.torque_rms;  // until a fit explains some of it
  const auto& info = parameter_info();

  // 1. Which parameters the data excite and can separate.
  const int fitted_count = options.friction ? kParameterCount : kMassParameterCount;
  std::vector<int> columns;
  double largest = 0.0;
  for (int j = 0; j < fitted_count; ++j) largest = std::max(largest, data.design.col(j).norm());
  for (int j = 0; j < fitted_count; ++j) {
    ParameterEstimate& p = result.parameters[static_cast<std::size_t>(j)];
    p.fitted = true;
    if (data.design.col(j).norm() <= kExcitationThreshold * largest) {
      p.reason = "not excited by these data (its regressor column is zero: no " + excited_by(j) + ")";
    } else {
      columns.push_back(j);
    }
  }
  bool first = true;
  while (!columns.empty()) {
    const ScaledSpectrum spectrum = scaled_spectrum(select_columns(data.design, columns));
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
        partners.push_back(columns[static_cast<std::size_t>(c)]);
        partner_names += (partner_names.empty() ? "" : ", ") +
                         std::string(info[static_cast<std::size_t>(partners.back())].name);
      }
    }
    const int dropped = columns[static_cast<std::size_t>(worst)];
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
    columns.erase(columns.begin() + worst);
  }
  for (int j = 0; j < fitted_count; ++j) {
    const ParameterEstimate& p = result.parameters[static_cast<std::size_t>(j)];
    if (!p.reason.empty()) result.statements.push_back(std::string(info[static_cast<std::size_t>(j)].name) + ": not identifiable: " + p.reason);
  }

  // 2. The free lumped fit: all identifiable base parameters ≥ 0.
  ModelFit free_lumped;
  free_lumped.name = "free_lumped";
  free_lumped.description = "lumped model, every identifiable base parameter fitted";
  if (!columns.empty()) {
    LinearProblem problem;
    problem.design = select_columns(data.design, columns);
    problem.target = data.torque;
    problem.lower = Eigen::VectorXd::Zero(static_cast<long>(columns.size()));
    const LinearSolution solution = solve_linear(problem, options.loss);
    const Eigen::MatrixXd honest = newey_west_covariance(problem.design, problem.target - problem.design * solution.value,
                                                         problem.rows_per_block, lag, options.loss);
    result.ceres_iterations = solution.iterations;
    result.ceres_restarted = solution.restarted;
    for (std::size_t c = 0; c < columns.size(); ++c) {
      ParameterEstimate& p = result.parameters[static_cast<std::size_t>(columns[c])];
      const auto i = static_cast<long>(c);
      p.value = solution.value[i];
      p.std = std::sqrt(std::max(honest(i, i), 0.0));
      p.std_ordinary = std::sqrt(std::max(solution.covariance(i, i), 0.0));
      p.at_bound = solution.value[i] <= problem.lower[i];
      if (!solution.covariance_ok && p.reason.empty()) p.reason = "the covariance is singular";
      // A result is never a non-finite number: say why instead.
      if (p.reason.empty() && !(std::isfinite(p.value) && std::isfinite(p.std))) {
        p.reason = "the fit gave a non-finite value or standard error (the data overflow the least-squares problem)";
      }
      p.identifiable = solution.covariance_ok && p.reason.empty();
      free_lumped.parameters[columns[c]] = solution.value[i];
      if (p.at_bound && p.identifiable) {
        result.statements.push_back(std::string(info[static_cast<std::size_t>(columns[c])].name) +
                                    ": held at its bound 0 (the unconstrained fit is negative)");
      }
    }
    free_lumped.fitted_parameters = static_cast<int>(columns.size());
  }

  // 3. The rod split, with the mechanism's component masses (docs/model.md §5).
  const ParameterVector base = split_parameters(mechanism, 0.0, 0.0);
  const ParameterVector d_inertial = split_parameters(mechanism, 1.0, 0.0) - base;
  const ParameterVector d_gravity = split_parameters(mechanism, 0.0, 1.0) - base;
  const Eigen::VectorXd split_target = data.torque - data.design * base;
  const Eigen::VectorXd y_inertial = data.design * d_inertial;
  const Eigen::VectorXd y_gravity = data.design * d_gravity;
  std::vector<int> friction_columns;  // friction parameters that remain identifiable
  for (int j : columns) {
    if (j >= kMassParameterCount) friction_columns.push_back(j);
  }
  const RowMajorMatrix friction_design = select_columns(data.design, friction_columns);
  auto with_friction = [&](std::initializer_list<const Eigen::VectorXd*> split_columns) {
    RowMajorMatrix m(data.design.rows(), static_cast<long>(split_columns.size() + friction_columns.size()));
    long c = 0;
    for (const Eigen::VectorXd* column : split_columns) m.col(c++) = *column;
    if (!friction_columns.empty()) m.rightCols(static_cast<long>(friction_columns.size())) = friction_design;
    return m;
  };
  auto friction_of = [&](const LinearSolution& solution, int split_count) {
    ParameterVector pi = ParameterVector::Zero();
    for (std::size_t f = 0; f < friction_columns.size(); ++f) {
      pi[friction_columns[f]] = solution.value[split_count + static_cast<long>(f)];
    }
    return pi;
  };
  auto split_model = [&](const std::string& name, const std::string& description, double inertial,
                         double gravity, const ParameterVector& friction, int fitted) {
    ModelFit model;
    model.name = name;
    model.description = description;
    model.parameters = split_parameters(mechanism, inertial, gravity) + friction;
    model.fitted_parameters = fitted;
    return model;
  };

  const double torque_norm = data.torque.norm();
  const bool inertial_excited = y_inertial.norm() > kSplitExcitationThreshold * torque_norm;
  const bool gravity_excited = y_gravity.norm() > kSplitExcitationThreshold * torque_norm;
  const std::string no_inertial = "the data do not excite the inertial terms that carry it (no acceleration)";
  const std::string no_gravity = "the data do not excite the gravity terms that carry it";
  const double tolerance = options.split_tolerance;
  std::vector<ModelFit> split_models;

  // Paper split: α = 2/3 everywhere, only friction fitted.
  {
    const Eigen::VectorXd target = data.torque - data.design * split_parameters(mechanism, kPaperRodSplit, kPaperRodSplit);
    ParameterVector friction = ParameterVector::Zero();
    if (!friction_columns.empty()) friction = friction_of(fit_columns(friction_design, target, 0, options.loss, lag).solution, 0);
    split_models.push_back(split_model("paper_split", "lumped model, the paper's alpha = 2/3, component masses from the mechanism",
                                       kPaperRodSplit, kPaperRodSplit, friction, static_cast<int>(friction_columns.size())));
  }
  // Joint split: one α in every term.
  if (inertial_excited && gravity_excited) {
    const Eigen::VectorXd y_joint = y_inertial + y_gravity;
    const ColumnFit fit = fit_columns(with_friction({&y_joint}), split_target, 1, options.loss, lag);
    result.joint = judge_split(fit.solution.value[0], fit.std(0), fit.std_ordinary(0), tolerance);
    if (result.joint.identifiable) {
      split_models.push_back(split_model("fitted_split", "lumped model, one fitted alpha in every term",
                                         result.joint.value, result.joint.value, friction_of(fit.solution, 1),
                                         1 + static_cast<int>(friction_columns.size())));
    }
  } else {
    result.joint = not_identifiable(!inertial_excited ? no_inertial : no_gravity);
  }
  // Pair: α_I in the inertial terms, α_G in the gravity terms, fitted together.
  {
    std::vector<const Eigen::VectorXd*> pair;
    if (inertial_excited) pair.push_back(&y_inertial);
    if (gravity_excited) pair.push_back(&y_gravity);
    if (pair.size() == 2 && scaled_spectrum(with_friction({&y_inertial, &y_gravity})).condition > kConditionLimit) {
      const std::string reason = "the data cannot separate the inertial from the gravity split";
      result.inertial = not_identifiable(reason);
      result.gravity = not_identifiable(reason);
    } else if (!pair.empty()) {
      const RowMajorMatrix design = pair.size() == 2 ? with_friction({pair[0], pair[1]}) : with_friction({pair[0]});
      const ColumnFit fit = fit_columns(design, split_target, static_cast<int>(pair.size()), options.loss, lag);
      long index = 0;
      double inertial_value = kPaperRodSplit, gravity_value = kPaperRodSplit;
      if (inertial_excited) {
        result.inertial = judge_split(fit.solution.value[index], fit.std(index), fit.std_ordinary(index), tolerance);
        inertial_value = fit.solution.value[index++];
      } else {
        result.inertial = not_identifiable(no_inertial);
      }
      if (gravity_excited) {
        result.gravity = judge_split(fit.solution.value[index], fit.std(index), fit.std_ordinary(index), tolerance);
        gravity_value = fit.solution.value[index++];
      } else {
        result.gravity = not_identifiable(no_gravity);
      }
      if (result.inertial.identifiable && result.gravity.identifiable) {
        split_models.push_back(split_model("fitted_split_pair",
                                           "lumped model, alpha_I in the inertial and alpha_G in the gravity terms",
                                           inertial_value, gravity_value, friction_of(fit.solution, static_cast<int>(index)),
                                           static_cast<int>(index + static_cast<long>(friction_columns.size()))));
      }
    } else {
      result.inertial = not_identifiable(no_inertial);
      result.gravity = not_identifiable(no_gravity);
    }
  }

  // The one-line answer.
  const SplitEstimate& joint = result.joint;
  if (joint.verdict == "not identifiable") {
    result.split_statement = "The paper's rod split 2/3 cannot be tested on these data: " + joint.reason + ".";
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

  // 4. Models compared on these data.
  result.models = split_models;
  {
    ModelFit rigid;
    rigid.name = "rigid_body";
    rigid.description = "rigid-body model (exact rod energy), component masses from the mechanism";
    rigid.parameters = parameter_vector(rigid_parameters(mechanism.geometry, mechanism.masses, mechanism.disk),
                                        ActuatorParameters{});
    rigid.parameters[2] += mechanism.rotor_inertia;
    rigid.rod_coupling = mechanism.masses.long_rod / 3.0;
    if (!friction_columns.empty()) {
      const Eigen::VectorXd target = data.torque - data.design * rigid.parameters - rigid.rod_coupling * data.coupling;
      rigid.parameters += friction_of(fit_columns(friction_design, target, 0, options.loss, lag).solution, 0);
      rigid.fitted_parameters = static_cast<int>(friction_columns.size());
    }
    result.models.push_back(rigid);
  }
  if (!columns.empty()) result.models.push_back(free_lumped);
  for (ModelFit& model : result.models) model = evaluate_model(model, data);
  for (const ModelFit& model : result.models) {
    if (model.name == "free_lumped") result.residual_rms = model.torque_rms;
  }
  return result;
}

}  // namespace delta
