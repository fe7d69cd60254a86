#include "delta/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "delta/errors.hpp"

namespace delta {

DesiredMotion CartesianTrajectory::at(const Geometry& geometry, double t) const {
  DesiredMotion desired;
  desired.cartesian = cartesian(t);
  Eigen::Vector3d cos_theta, sin_theta;
  if (solve_inverse_kinematics(geometry, desired.cartesian.position, desired.joint.theta, &cos_theta, &sin_theta) >= 0) {
    inverse_kinematics(geometry, desired.cartesian.position);  // throws, naming the arm
  }
  joint_rates(geometry, desired.joint.theta, cos_theta, sin_theta, desired.cartesian.position,
              desired.cartesian.velocity, desired.cartesian.acceleration, desired.joint.dtheta, desired.joint.ddtheta);
  return desired;
}

SinusoidTrajectory::SinusoidTrajectory(const Eigen::Vector3d& center_m,
                                       const Eigen::Vector3d& amplitude_m,
                                       const Eigen::Vector3d& frequency_hz,
                                       const Eigen::Vector3d& phase_deg)
    : center_(center_m),
      amplitude_(amplitude_m),
      angular_frequency_(2.0 * std::numbers::pi * frequency_hz),
      phase_rad_(phase_deg * (std::numbers::pi / 180.0)) {}

CartesianSample SinusoidTrajectory::cartesian(double t) const {
  CartesianSample sample;
  for (int k = 0; k < 3; ++k) {
    if (amplitude_[k] == 0.0) {  // a still axis (the paper's x): no trigonometry
      sample.position[k] = center_[k];
      continue;
    }
    const double w = angular_frequency_[k];
    const double arg = w * t + phase_rad_[k];
    sample.position[k] = center_[k] + amplitude_[k] * std::sin(arg);
    sample.velocity[k] = amplitude_[k] * w * std::cos(arg);
    sample.acceleration[k] = -amplitude_[k] * w * w * std::sin(arg);
  }
  return sample;
}

ChirpTrajectory::ChirpTrajectory(const Eigen::Vector3d& center_m, const Eigen::Vector3d& amplitude_m, double start_hz,
                                 double end_hz, double sweep_time_s, double ramp_time_s, bool logarithmic)
    : center_(center_m),
      amplitude_(amplitude_m),
      start_hz_(start_hz),
      end_hz_(end_hz),
      sweep_time_s_(sweep_time_s),
      ramp_time_s_(ramp_time_s),
      logarithmic_(logarithmic && start_hz != end_hz) {}

double ChirpTrajectory::frequency_hz(double t) const {
  if (t <= 0 || sweep_time_s_ <= 0) return t <= 0 ? start_hz_ : end_hz_;
  const double s = std::min(t / sweep_time_s_, 1.0);
  return logarithmic_ ? start_hz_ * std::pow(end_hz_ / start_hz_, s) : start_hz_ + (end_hz_ - start_hz_) * s;
}

CartesianSample ChirpTrajectory::cartesian(double t) const {
  // The phase φ(t) = 2π ∫₀ᵗ f, its rate 2π f and its acceleration 2π ḟ, in closed form.
  const double two_pi = 2.0 * std::numbers::pi;
  const double swept = std::clamp(t, 0.0, sweep_time_s_);
  double phase = 0, rate_of_frequency = 0;
  if (sweep_time_s_ <= 0 || start_hz_ == end_hz_) {
    phase = two_pi * start_hz_ * std::max(t, 0.0);
  } else if (logarithmic_) {
    const double growth = std::log(end_hz_ / start_hz_) / sweep_time_s_;  // f = f₀ e^{growth t}
    phase = two_pi * start_hz_ * std::expm1(growth * swept) / growth;
    if (t > 0 && t < sweep_time_s_) rate_of_frequency = growth * frequency_hz(t);
  } else {
    const double slope = (end_hz_ - start_hz_) / sweep_time_s_;
    phase = two_pi * (start_hz_ * swept + 0.5 * slope * swept * swept);
    if (t > 0 && t < sweep_time_s_) rate_of_frequency = slope;
  }
  if (t > sweep_time_s_ && sweep_time_s_ > 0) phase += two_pi * end_hz_ * (t - sweep_time_s_);
  const double omega = two_pi * frequency_hz(t), omega_dot = two_pi * rate_of_frequency;
  double w = 1, w_dot = 0, w_ddot = 0;
  if (t < ramp_time_s_) {
    const double a = std::numbers::pi / ramp_time_s_;
    const double u = std::max(t, 0.0);
    w = 0.5 * (1 - std::cos(a * u));
    w_dot = t > 0 ? 0.5 * a * std::sin(a * u) : 0.0;
    w_ddot = t > 0 ? 0.5 * a * a * std::cos(a * u) : 0.0;
  }
  const double s = std::sin(phase), c = std::cos(phase);
  CartesianSample sample;
  sample.position = center_ + amplitude_ * (w * s);
  sample.velocity = amplitude_ * (w_dot * s + w * omega * c);
  sample.acceleration = amplitude_ * (w_ddot * s + 2 * w_dot * omega * c + w * (omega_dot * c - omega * omega * s));
  return sample;
}

PointToPointTrajectory::PointToPointTrajectory(std::vector<Eigen::Vector3d> points,
                                               std::vector<double> durations_s,
                                               double start_time_s)
    : points_(std::move(points)) {
  start_times_.push_back(start_time_s);
  for (double duration : durations_s) start_times_.push_back(start_times_.back() + duration);
}

CartesianSample PointToPointTrajectory::cartesian(double t) const {
  CartesianSample sample;
  if (t <= start_times_.front()) {
    sample.position = points_.front();
    return sample;
  }
  if (t >= start_times_.back()) {
    sample.position = points_.back();
    return sample;
  }
  const auto segment = static_cast<std::size_t>(
      std::upper_bound(start_times_.begin(), start_times_.end(), t) - start_times_.begin() - 1);
  const double duration = start_times_[segment + 1] - start_times_[segment];
  const double s = (t - start_times_[segment]) / duration;
  // Minimum jerk: p = 10 s³ - 15 s⁴ + 6 s⁵ and its derivatives in s.
  const double s2 = s * s, s3 = s2 * s;
  const double p = s3 * (10.0 - 15.0 * s + 6.0 * s2);
  const double dp = 30.0 * s2 * (1.0 - 2.0 * s + s2);
  const double ddp = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2);
  const Eigen::Vector3d delta = points_[segment + 1] - points_[segment];
  sample.position = points_[segment] + p * delta;
  sample.velocity = dp / duration * delta;
  sample.acceleration = ddp / (duration * duration) * delta;
  return sample;
}

SplineTrajectory::SplineTrajectory(std::vector<double> times_s,
                                   std::vector<Eigen::Vector3d> positions_m, std::string source)
    : times_(std::move(times_s)), positions_(std::move(positions_m)), source_(std::move(source)) {
  // Natural spline moments by the tridiagonal (Thomas) algorithm, all three axes at once.
  const std::size_t n = times_.size();
  second_derivatives_.assign(n, Eigen::Vector3d::Zero());
  if (n < 3) return;
  std::vector<double> diagonal(n, 0.0), upper(n, 0.0);
  std::vector<Eigen::Vector3d> rhs(n, Eigen::Vector3d::Zero());
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = times_[i] - times_[i - 1];
    const double h1 = times_[i + 1] - times_[i];
    const Eigen::Vector3d slope =
        (positions_[i + 1] - positions_[i]) / h1 - (positions_[i] - positions_[i - 1]) / h0;
    const double lower = h0;
    diagonal[i] = 2.0 * (h0 + h1);
    upper[i] = h1;
    rhs[i] = 6.0 * slope;
    if (i > 1) {
      const double factor = lower / diagonal[i - 1];
      diagonal[i] -= factor * upper[i - 1];
      rhs[i] -= factor * rhs[i - 1];
    }
  }
  for (std::size_t i = n - 2; i >= 1; --i) {
    second_derivatives_[i] = (rhs[i] - upper[i] * second_derivatives_[i + 1]) / diagonal[i];
  }
}

CartesianSample SplineTrajectory::cartesian(double t) const {
  const double span = times_.back() - times_.front();
  const double slack = 1e-9 * std::max(1.0, span);
  if (t < times_.front() - slack || t > times_.back() + slack) {
    std::ostringstream message;
    message << source_ << ": trajectory samples cover t in [" << times_.front() << ", "
            << times_.back() << "] s, the run needs t = " << t << " s";
    throw InputError(message.str());
  }
  t = std::clamp(t, times_.front(), times_.back());
  std::size_t k = static_cast<std::size_t>(
      std::upper_bound(times_.begin(), times_.end(), t) - times_.begin());
  k = std::clamp<std::size_t>(k, 1, times_.size() - 1) - 1;
  const double h = times_[k + 1] - times_[k];
  const double a = (times_[k + 1] - t) / h;
  const double b = (t - times_[k]) / h;
  const Eigen::Vector3d& m0 = second_derivatives_[k];
  const Eigen::Vector3d& m1 = second_derivatives_[k + 1];
  const Eigen::Vector3d& y0 = positions_[k];
  const Eigen::Vector3d& y1 = positions_[k + 1];
  CartesianSample sample;
  sample.position = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h / 6.0);
  sample.velocity = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * (h / 6.0);
  sample.acceleration = a * m0 + b * m1;
  return sample;
}

FourierTrajectory::FourierTrajectory(double period_s, const Eigen::Vector3d& q0_rad,
                                     Eigen::MatrixXd a, Eigen::MatrixXd b)
    : angular_frequency_(2.0 * std::numbers::pi / period_s),
      q0_(q0_rad),
      a_(std::move(a)),
      b_(std::move(b)) {}

JointSample FourierTrajectory::joint(double t) const {
  JointSample sample;
  sample.theta = q0_;
  for (Eigen::Index l = 0; l < a_.cols(); ++l) {
    const double w = static_cast<double>(l + 1) * angular_frequency_;
    const double s = std::sin(w * t), c = std::cos(w * t);
    for (int i = 0; i < 3; ++i) {
      const double a = a_(i, l), b = b_(i, l);
      sample.theta[i] += (a * s - b * c) / w;
      sample.dtheta[i] += a * c + b * s;
      sample.ddtheta[i] += w * (-a * s + b * c);
    }
  }
  return sample;
}

DesiredMotion FourierTrajectory::at(const Geometry& geometry, double t) const {
  DesiredMotion desired;
  desired.joint = joint(t);
  const ChainState& chain = desired.chain.emplace(evaluate_chain(geometry, desired.joint.theta, desired.joint.dtheta));
  desired.cartesian.position = chain.position;
  desired.cartesian.velocity = chain.velocity;
  desired.cartesian.acceleration = chain.jacobian * desired.joint.ddtheta + chain.jacobian_dot_dtheta;
  return desired;
}

}  // namespace delta
