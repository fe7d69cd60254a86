#include "delta/sim/haptics.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "delta/model/dynamics.hpp"
#include "delta/model/kinematics.hpp"

namespace delta {

namespace {

// A per-joint coefficient c_j (a damping or a stiffness, joint side) as the handle feels it along
// n: the handle's matrix is C = J⁻ᵀ diag(c_j) J⁻¹, and a force f n on a handle free in the other
// directions moves it by f C⁻¹ n, so the coefficient along n is 1 / (nᵀ C⁻¹ n) with
// C⁻¹ = J diag(1/c_j) Jᵀ: 1 / Σ_j (Jᵀ n)_j² / c_j. (nᵀ C n, the coefficient when the handle is
// held to move along n only, is never smaller, and agrees only where n is an eigenvector of C,
// e.g. on the symmetry axis.) 0 if a joint that moves along n has c_j = 0.
double along_direction(const Geometry& geometry, const Eigen::Vector3d& per_joint, const Eigen::Vector3d& position,
                       const Eigen::Vector3d& direction) {
  const Eigen::Matrix3d j = jacobian(geometry, inverse_kinematics(geometry, position));
  const Eigen::Vector3d lever = j.transpose() * direction.normalized();  // [m/rad]
  double compliance = 0;  // nᵀ C⁻¹ n
  for (int k = 0; k < 3; ++k) {
    if (lever[k] == 0) continue;
    if (!(per_joint[k] > 0)) return 0.0;
    compliance += lever[k] * lever[k] / per_joint[k];
  }
  return compliance > 0 ? 1.0 / compliance : std::numeric_limits<double>::infinity();
}

}  // namespace

double handle_damping(const Geometry& geometry, const ActuatorParameters& actuator, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& direction) {
  // The damping matrix B = J⁻ᵀ diag(b_j) J⁻¹ (F = -B Ṗ); a wall pushes along n only.
  return along_direction(geometry, actuator.viscous_friction, position, direction);
}

double handle_cable_stiffness(const Geometry& geometry, const Transmission& transmission, const Eigen::Vector3d& position,
                              const Eigen::Vector3d& direction) {
  return along_direction(geometry, transmission.stiffness, position, direction);
}

double colgate_stiffness_limit(double device_damping, double wall_damping, double period_s) {
  return std::max(0.0, 2.0 * (device_damping - std::abs(wall_damping)) / period_s);
}

bool colgate_passive(double device_damping, double wall_stiffness, double wall_damping, double period_s) {
  return device_damping > 0.5 * wall_stiffness * period_s + std::abs(wall_damping);
}

SampledContact sampled_contact(const Plant& plant, const Eigen::Vector3d& position, const Eigen::Vector3d& normal,
                               double period_s, bool difference_velocity, EncoderSide encoder_side) {
  const Geometry& geometry = plant.model.geometry;
  const ChainState chain = evaluate_chain(geometry, inverse_kinematics(geometry, position));
  const Eigen::Matrix3d j_inverse = chain.jacobian.inverse();
  Eigen::Matrix3d joint_mass = mass_matrix(plant.model, chain);
  joint_mass.diagonal() += plant.actuator.rotor_inertia;
  SampledContact contact;
  // T = ½ θ̇ᵀ M θ̇ = ½ Ṗᵀ Λ Ṗ and θ̇ᵀ diag(b) θ̇ = Ṗᵀ B Ṗ with θ̇ = J⁻¹ Ṗ.
  contact.mass = j_inverse.transpose() * joint_mass * j_inverse;
  contact.damping = j_inverse.transpose() * plant.actuator.viscous_friction.asDiagonal() * j_inverse;
  if (plant.hand) {
    contact.mass.diagonal().array() += plant.hand->mass_kg;
    contact.damping.diagonal().array() += plant.hand->damping_Ns_per_m;
    contact.hand_stiffness_N_per_m = plant.hand->stiffness_N_per_m;
  }
  contact.mass = 0.5 * (contact.mass + contact.mass.transpose());
  contact.damping = 0.5 * (contact.damping + contact.damping.transpose());
  contact.normal = normal.normalized();
  contact.period_s = period_s;
  contact.difference_velocity = difference_velocity;
  if (plant.transmission) {
    SampledContact::Cable cable;
    cable.arm_mass = mass_matrix(plant.model, chain);
    cable.jacobian = chain.jacobian;
    if (plant.hand) {
      cable.arm_mass += plant.hand->mass_kg * chain.jacobian.transpose() * chain.jacobian;
      cable.hand_damping_Ns_per_m = plant.hand->damping_Ns_per_m;
    }
    cable.arm_mass = 0.5 * (cable.arm_mass + cable.arm_mass.transpose());
    cable.rotor_inertia = plant.actuator.rotor_inertia;
    cable.rotor_damping = plant.actuator.viscous_friction;
    cable.stiffness = plant.transmission->stiffness;
    cable.damping = plant.transmission->damping;
    cable.motor_encoder = encoder_side == EncoderSide::motor;
    contact.cable = cable;
  }
  return contact;
}

namespace {

// e^A by scaling and squaring with a Taylor series (the matrices here are small and, scaled to
// norm <= 1/2, need 18 terms for double precision).
Eigen::MatrixXd matrix_exponential(const Eigen::MatrixXd& a) {
  const double norm = a.cwiseAbs().rowwise().sum().maxCoeff();
  const int squarings = norm > 0.5 ? static_cast<int>(std::ceil(std::log2(norm / 0.5))) : 0;
  const Eigen::MatrixXd scaled = a / std::ldexp(1.0, squarings);
  Eigen::MatrixXd term = Eigen::MatrixXd::Identity(a.rows(), a.cols());
  Eigen::MatrixXd sum = term;
  for (int k = 1; k <= 18; ++k) {
    term = term * scaled / k;
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

// The loop as a linear second-order system in generalised coordinates z about the pose:
// mass z̈ = -damping ż - stiffness z + input f, the wall's depth coordinate depth z (the wall's
// force is f = -K depth z - B v + const, d = const - depth z).
struct SecondOrder {
  Eigen::MatrixXd mass, damping, stiffness;
  Eigen::VectorXd input;
  Eigen::RowVectorXd depth;
};

SecondOrder second_order(const SampledContact& contact) {
  SecondOrder s;
  if (!contact.cable) {  // z = P, world frame
    s.mass = contact.mass;
    s.damping = contact.damping;
    s.stiffness = contact.hand_stiffness_N_per_m * Eigen::Matrix3d::Identity();
    s.input = contact.normal;
    s.depth = contact.normal.transpose();
    return s;
  }
  const SampledContact::Cable& c = *contact.cable;  // z = (θ, φ)
  const Eigen::Matrix3d jtj = c.jacobian.transpose() * c.jacobian;
  const Eigen::Matrix3d k = c.stiffness.asDiagonal(), d = c.damping.asDiagonal();
  s.mass = Eigen::MatrixXd::Zero(6, 6);
  s.mass.topLeftCorner(3, 3) = c.arm_mass;
  s.mass.bottomRightCorner(3, 3) = c.rotor_inertia.asDiagonal();
  s.damping.resize(6, 6);
  s.damping << c.hand_damping_Ns_per_m * jtj + d, -d, -d, d + Eigen::Matrix3d(c.rotor_damping.asDiagonal());
  s.stiffness.resize(6, 6);
  s.stiffness << contact.hand_stiffness_N_per_m * jtj + k, -k, -k, k;
  const Eigen::RowVector3d lever = contact.normal.transpose() * c.jacobian;  // nᵀJ [m/rad]
  s.input = Eigen::VectorXd::Zero(6);
  s.input.tail(3) = lever.transpose();  // the motors apply Jᵀ n f
  s.depth = Eigen::RowVectorXd::Zero(6);
  (c.motor_encoder ? s.depth.tail(3) : s.depth.head(3)) = lever;
  return s;
}

// An orthonormal basis (rows) of the coordinates the loop's forces depend on: the row space of
// [stiffness; depth]. The others (a free sliding along the wall) integrate their velocity and
// feed nothing back, so they are left out of the state (they would be eigenvalues 1).
Eigen::MatrixXd positions_that_matter(const SecondOrder& s, const SampledContact& contact) {
  if (!contact.cable) {  // the wall's coordinate nᵀP, or all three with a hand spring
    if (contact.hand_stiffness_N_per_m != 0) return Eigen::Matrix3d::Identity();
    return contact.normal.transpose();
  }
  Eigen::MatrixXd rows(s.stiffness.rows() + 1, s.stiffness.cols());
  rows << s.stiffness, s.depth;
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    const double norm = rows.row(i).norm();
    if (norm > 0) rows.row(i) /= norm;  // the row space does not depend on the rows' units
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(rows, Eigen::ComputeFullV);
  Eigen::Index rank = 0;
  while (rank < svd.singularValues().size() && svd.singularValues()[rank] > 1e-9 * svd.singularValues()[0]) ++rank;
  return svd.matrixV().leftCols(rank).transpose();
}

// The sampled loop's one-period map. State: the positions that matter, q = S z, the velocity ż,
// and with a difference velocity the last tick's depth coordinate. The wall's force over
// [t_k, t_k+1) is u_k = -K w z_k - B v_k, v_k = w ż_k or (w z_k - w z_{k-1}) / T.
Eigen::MatrixXd closed_loop(const SampledContact& contact, double stiffness, double damping) {
  const SecondOrder s = second_order(contact);
  const Eigen::MatrixXd select = positions_that_matter(s, contact);  // S, orthonormal rows
  const Eigen::Index positions = select.rows(), coordinates = select.cols();
  const Eigen::Index n = positions + coordinates;
  const Eigen::MatrixXd mass_inverse = s.mass.inverse();
  // ẋ = A x + g u, x = (q, ż), z = Sᵀ q in the forces; augmented with u for the exact
  // zero-order hold.
  Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(n + 1, n + 1);
  augmented.block(0, positions, positions, coordinates) = select;
  if (!s.stiffness.isZero(0)) {
    augmented.block(positions, 0, coordinates, positions) = -mass_inverse * s.stiffness * select.transpose();
  }
  augmented.block(positions, positions, coordinates, coordinates) = -mass_inverse * s.damping;
  augmented.block(positions, n, coordinates, 1) = mass_inverse * s.input;
  const Eigen::MatrixXd map = matrix_exponential(augmented * contact.period_s);
  const Eigen::MatrixXd phi = map.topLeftCorner(n, n);
  const Eigen::VectorXd gamma = map.block(0, n, n, 1);
  Eigen::RowVectorXd depth_coordinate = Eigen::RowVectorXd::Zero(n);  // w z from x
  depth_coordinate.head(positions) = s.depth * select.transpose();
  Eigen::RowVectorXd velocity_coordinate = Eigen::RowVectorXd::Zero(n);  // w ż from x
  velocity_coordinate.tail(coordinates) = s.depth;
  if (!contact.difference_velocity) {
    return phi - gamma * (stiffness * depth_coordinate + damping * velocity_coordinate);
  }
  Eigen::MatrixXd loop = Eigen::MatrixXd::Zero(n + 1, n + 1);
  const Eigen::RowVectorXd gain = (stiffness + damping / contact.period_s) * depth_coordinate;
  loop.topLeftCorner(n, n) = phi - gamma * gain;
  loop.block(0, n, n, 1) = gamma * (damping / contact.period_s);
  loop.block(n, 0, 1, n) = depth_coordinate;
  return loop;
}

}  // namespace

double contact_spectral_radius(const SampledContact& contact, double stiffness_N_per_m, double damping_Ns_per_m) {
  const Eigen::MatrixXd loop = closed_loop(contact, stiffness_N_per_m, damping_Ns_per_m);
  return Eigen::EigenSolver<Eigen::MatrixXd>(loop, false).eigenvalues().cwiseAbs().maxCoeff();
}

double contact_slowest_frequency_hz(const SampledContact& contact, double stiffness_N_per_m, double damping_Ns_per_m) {
  const Eigen::MatrixXd loop = closed_loop(contact, stiffness_N_per_m, damping_Ns_per_m);
  const Eigen::VectorXcd eigenvalues = Eigen::EigenSolver<Eigen::MatrixXd>(loop, false).eigenvalues();
  Eigen::Index largest = 0;
  eigenvalues.cwiseAbs().maxCoeff(&largest);
  return std::abs(std::arg(eigenvalues[largest])) / (2 * std::numbers::pi * contact.period_s);
}

double contact_decay_rate(const SampledContact& contact, double stiffness_N_per_m, double damping_Ns_per_m) {
  return -std::log(contact_spectral_radius(contact, stiffness_N_per_m, damping_Ns_per_m)) / contact.period_s;
}

double contact_stiffness_limit(const SampledContact& contact, double damping_Ns_per_m) {
  auto stable = [&](double k) { return contact_spectral_radius(contact, k, damping_Ns_per_m) < 1.0; };
  if (!stable(0.0)) return 0.0;
  // The first unstable K on a grid of 20 a decade from 0.01 N/m, then bisection.
  double low = 0.0;
  for (double high = 1e-2; high <= kLargestStiffnessSearched * 1.0000001; high *= std::pow(10.0, 0.05)) {
    if (stable(high)) {
      low = high;
      continue;
    }
    while (high - low > 1e-6 * high) {
      const double middle = 0.5 * (low + high);
      (stable(middle) ? low : high) = middle;
    }
    return low;
  }
  return std::numeric_limits<double>::infinity();
}

void HoldJudge::sample(double t, double depth_m, bool holding) {
  if (holding && !holding_) {
    holding_ = true;
    start_s_ = t;
    swings_.clear();
    outside_s_.clear();
    swing_count_ = 0;
    stride_ = 1;
    direction_ = 0;
    have_previous_ = have_extreme_ = was_outside_ = false;
  } else if (!holding && holding_) {
    close_hold();
  }
  if (!holding_) return;
  last_s_ = t;
  const bool outside = !(depth_m > 0);
  if (outside && !was_outside_) outside_s_.emplace_back(t, t);
  if (outside) outside_s_.back().second = t;
  was_outside_ = outside;
  if (have_previous_ && depth_m != previous_depth_) {
    const int direction = depth_m > previous_depth_ ? 1 : -1;
    if (direction_ != 0 && direction != direction_) {
      // The previous sample was an extreme: a swing from the last one to it.
      if (have_extreme_) {
        constexpr std::size_t kMostSwings = 1 << 16;  // then keep every other one, and so on
        if (swing_count_ % stride_ == 0) {
          swings_.push_back({0.5 * (extreme_s_ + previous_s_), 0.5 * std::abs(previous_depth_ - extreme_depth_)});
          if (swings_.size() >= kMostSwings) {
            for (std::size_t i = 0; 2 * i < swings_.size(); ++i) swings_[i] = swings_[2 * i];
            swings_.resize((swings_.size() + 1) / 2);
            stride_ *= 2;
          }
        }
        ++swing_count_;
      }
      have_extreme_ = true;
      extreme_depth_ = previous_depth_;
      extreme_s_ = previous_s_;
    }
    direction_ = direction;
  }
  previous_depth_ = depth_m;
  previous_s_ = t;
  have_previous_ = true;
}

void HoldJudge::finish() {
  if (holding_) close_hold();
}

void HoldJudge::close_hold() {
  holding_ = false;
  constexpr double kStillSwing = 1e-9;         // [m]: a smaller swing is no oscillation
  constexpr double kShortestQuietHold = 0.2;   // [s]
  const double middle = 0.5 * (start_s_ + last_s_);
  std::vector<Swing> late;
  for (const Swing& swing : swings_) {
    if (swing.t_s >= middle) late.push_back(swing);
  }
  std::vector<Swing> moving;
  for (const Swing& swing : late) {
    if (swing.amplitude_m >= kStillSwing) moving.push_back(swing);
  }
  const bool left_late = std::any_of(outside_s_.begin(), outside_s_.end(),
                                     [&](const std::pair<double, double>& out) { return out.second >= middle; });
  bool judged = false, stable = false;
  double decay = std::numeric_limits<double>::quiet_NaN();
  if (moving.size() >= 4) {
    // ln a = c - σ t by least squares; σ's standard error from the residuals.
    double mean_t = 0, mean_log = 0;
    for (const Swing& swing : moving) {
      mean_t += swing.t_s;
      mean_log += std::log(swing.amplitude_m);
    }
    mean_t /= static_cast<double>(moving.size());
    mean_log /= static_cast<double>(moving.size());
    double stt = 0, stl = 0;
    for (const Swing& swing : moving) {
      stt += (swing.t_s - mean_t) * (swing.t_s - mean_t);
      stl += (swing.t_s - mean_t) * (std::log(swing.amplitude_m) - mean_log);
    }
    const double slope = stl / stt;
    double residual = 0;
    for (const Swing& swing : moving) {
      const double r = std::log(swing.amplitude_m) - mean_log - slope * (swing.t_s - mean_t);
      residual += r * r;
    }
    const double standard_error = std::sqrt(residual / static_cast<double>(moving.size() - 2) / stt);
    decay = -slope;
    judged = true;
    stable = decay > 0 && decay > 3.0 * standard_error && !left_late;
  } else if ((!late.empty() && late.back().amplitude_m < kStillSwing) ||
             (moving.empty() && last_s_ - start_s_ >= kShortestQuietHold)) {
    judged = true;  // it no longer oscillates
    stable = !left_late;
  }
  if (!judged) return;
  // The verdict keeps the worst hold: unstable before stable, then the slowest decay (a hold
  // that no longer oscillates is the best).
  auto rate = [](double d) { return std::isnan(d) ? std::numeric_limits<double>::infinity() : d; };
  const bool worse = !verdict_.judged || (verdict_.stable && !stable) ||
                     (stable == verdict_.stable && rate(decay) < rate(verdict_.decay_per_s));
  if (worse) {
    verdict_.decay_per_s = decay;
    verdict_.hold_start_s = start_s_;
    verdict_.hold_end_s = last_s_;
    verdict_.left_wall = left_late;
  }
  verdict_.judged = true;
  verdict_.stable = verdict_.stable && stable;
}

}  // namespace delta
