#include "delta/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include <Eigen/LU>

#include "delta/errors.hpp"

namespace delta {

namespace {

std::string format_vector(const Eigen::Vector3d& v, const char* unit) {
  std::ostringstream out;
  out.precision(6);
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ") " << unit;
  return out.str();
}

// Sphere centre S_i = B_i - r_p u_i: the platform centre P satisfies |P - S_i| = L.
Eigen::Vector3d sphere_centre(const Geometry& geometry, int arm, double theta) {
  return arm_tip(geometry, arm, theta) - geometry.platform_radius * geometry.radial[arm];
}

}  // namespace

Eigen::Vector3d arm_direction(const Geometry& geometry, int arm, double theta) {
  return std::cos(theta) * geometry.radial[arm] + std::sin(theta) * kAxialDirection;
}

Eigen::Vector3d arm_tangent(const Geometry& geometry, int arm, double theta) {
  return -std::sin(theta) * geometry.radial[arm] + std::cos(theta) * kAxialDirection;
}

Eigen::Vector3d arm_tip(const Geometry& geometry, int arm, double theta) {
  return geometry.base_radius * geometry.radial[arm] +
         geometry.disk_radius * arm_direction(geometry, arm, theta);
}

Eigen::Vector3d forward_kinematics(const Geometry& geometry, const Eigen::Vector3d& theta) {
  // Trilateration with equal radii L, in the frame (e1, e2, e3) of the three centres.
  const Eigen::Vector3d s1 = sphere_centre(geometry, 0, theta[0]);
  const Eigen::Vector3d s2 = sphere_centre(geometry, 1, theta[1]);
  const Eigen::Vector3d s3 = sphere_centre(geometry, 2, theta[2]);
  const double d = (s2 - s1).norm();
  const Eigen::Vector3d e1 = (s2 - s1) / d;
  const double i = e1.dot(s3 - s1);
  const Eigen::Vector3d e2_unnormalized = s3 - s1 - i * e1;
  const double j = e2_unnormalized.norm();
  if (!(d > 1e-12) || !(j > 1e-12)) {
    throw KinematicError(KinematicError::Kind::parallel_singularity,
                         "forward kinematics: arm tips are collinear at theta = " +
                             format_vector(theta, "rad"));
  }
  const Eigen::Vector3d e2 = e2_unnormalized / j;
  Eigen::Vector3d e3 = e1.cross(e2);
  if (e3.x() < 0.0) e3 = -e3;  // assembly mode of the home pose: platform on the +x side
  const double x = 0.5 * d;
  const double y = (i * i + j * j) / (2.0 * j) - (i / j) * x;
  const double z_squared = geometry.rod_length * geometry.rod_length - x * x - y * y;
  if (!(z_squared >= 0.0)) {
    throw KinematicError(KinematicError::Kind::out_of_workspace,
                         "forward kinematics: the rods cannot close at theta = " +
                             format_vector(theta, "rad"));
  }
  return s1 + x * e1 + y * e2 + std::sqrt(z_squared) * e3;
}

Eigen::Vector3d inverse_kinematics(const Geometry& geometry, const Eigen::Vector3d& position) {
  // Arm i: |Q - R d_i| = L with Q = P + (r_p - r_b) u_i gives a cos θ + b sin θ = K,
  // a = Q·u_i, b = Q·e_x, K = (|Q|² + R² - L²) / (2R).
  const double r = geometry.disk_radius;
  const double l = geometry.rod_length;
  Eigen::Vector3d theta;
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d q =
        position + (geometry.platform_radius - geometry.base_radius) * geometry.radial[arm];
    const double a = q.dot(geometry.radial[arm]);
    const double b = q.x();
    const double k = (q.squaredNorm() + r * r - l * l) / (2.0 * r);
    const double rho = std::hypot(a, b);
    if (!(rho > 0.0) || !(std::abs(k) <= rho)) {
      throw KinematicError(KinematicError::Kind::out_of_workspace,
                           "inverse kinematics: position " + format_vector(position, "m") +
                               " is out of reach of arm " + std::to_string(arm + 1));
    }
    double angle = std::atan2(b, a) - std::acos(k / rho);  // the home-pose branch
    if (angle <= -std::numbers::pi) angle += 2.0 * std::numbers::pi;
    if (angle > std::numbers::pi) angle -= 2.0 * std::numbers::pi;
    theta[arm] = angle;
  }
  return theta;
}

ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta) {
  ChainState chain;
  chain.theta = theta;
  chain.position = forward_kinematics(geometry, theta);
  const double r = geometry.disk_radius;
  double serial = 1.0;
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d d = arm_direction(geometry, arm, theta[arm]);
    const Eigen::Vector3d d_prime = arm_tangent(geometry, arm, theta[arm]);
    const Eigen::Vector3d rod = chain.position - sphere_centre(geometry, arm, theta[arm]);
    chain.arm_direction.row(arm) = d.transpose();
    chain.arm_tangent.row(arm) = d_prime.transpose();
    chain.rod_rows.row(arm) = rod.transpose();
    chain.rod_moment[arm] = r * rod.dot(d_prime);
    serial = std::min(serial, std::abs(rod.dot(d_prime)) / geometry.rod_length);
  }
  const double l = geometry.rod_length;
  chain.parallel_measure = std::abs(chain.rod_rows.determinant()) / (l * l * l);
  chain.serial_measure = serial;
  if (chain.parallel_measure < kParallelSingularityTolerance) {
    throw KinematicError(KinematicError::Kind::parallel_singularity,
                         "parallel singularity (rods nearly coplanar, |det A|/L^3 = " +
                             std::to_string(chain.parallel_measure) + ") at theta = " +
                             format_vector(theta, "rad") + ", P = " +
                             format_vector(chain.position, "m"));
  }
  if (chain.serial_measure < kSerialSingularityTolerance) {
    throw KinematicError(KinematicError::Kind::serial_singularity,
                         "serial singularity (a rod aligned with its arm) at theta = " +
                             format_vector(theta, "rad") + ", P = " +
                             format_vector(chain.position, "m"));
  }
  // J = A⁻¹ B with B diagonal: scale A⁻¹'s columns.
  chain.jacobian = chain.rod_rows.inverse() * chain.rod_moment.asDiagonal();
  return chain;
}

void set_chain_velocity(const Geometry& geometry, const Eigen::Vector3d& dtheta, ChainState& chain) {
  // Second derivative of |r_i|² = L², r_i = C_i - B_i:
  //   A P̈ = B θ̈ + w,  w_i = -R (r_i·d_i) θ̇_i² - |ṙ_i|²,  so J̇ θ̇ = A⁻¹ w.
  const double r = geometry.disk_radius;
  chain.dtheta = dtheta;
  chain.velocity = chain.jacobian * dtheta;
  Eigen::Vector3d w;
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d rod = chain.rod_rows.row(arm).transpose();
    const Eigen::Vector3d rod_rate =
        chain.velocity - r * dtheta[arm] * chain.arm_tangent.row(arm).transpose();
    w[arm] = -r * rod.dot(chain.arm_direction.row(arm).transpose()) * dtheta[arm] * dtheta[arm] -
             rod_rate.squaredNorm();
  }
  chain.jacobian_dot_dtheta = chain.rod_rows.partialPivLu().solve(w);
}

ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta,
                          const Eigen::Vector3d& dtheta) {
  ChainState chain = evaluate_chain(geometry, theta);
  set_chain_velocity(geometry, dtheta, chain);
  return chain;
}

Eigen::Matrix3d jacobian(const Geometry& geometry, const Eigen::Vector3d& theta) {
  return evaluate_chain(geometry, theta).jacobian;
}

Eigen::Matrix3d jacobian_derivative(const Geometry& geometry, const Eigen::Vector3d& theta,
                                    const Eigen::Vector3d& dtheta) {
  const ChainState chain = evaluate_chain(geometry, theta, dtheta);
  const double r = geometry.disk_radius;
  Eigen::Matrix3d rod_rows_rate;  // Ȧ: row i = ṙ_iᵀ
  Eigen::Vector3d rod_moment_rate;  // diagonal of Ḃ
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d rod = chain.rod_rows.row(arm).transpose();
    const Eigen::Vector3d d = chain.arm_direction.row(arm).transpose();
    const Eigen::Vector3d d_prime = chain.arm_tangent.row(arm).transpose();
    const Eigen::Vector3d rod_rate = chain.velocity - r * dtheta[arm] * d_prime;
    rod_rows_rate.row(arm) = rod_rate.transpose();
    rod_moment_rate[arm] = r * (rod_rate.dot(d_prime) - rod.dot(d) * dtheta[arm]);
  }
  const Eigen::Matrix3d rhs =
      Eigen::Matrix3d(rod_moment_rate.asDiagonal()) - rod_rows_rate * chain.jacobian;
  return chain.rod_rows.partialPivLu().solve(rhs);
}

Eigen::Vector3d joint_velocity(const ChainState& chain, const Eigen::Vector3d& cartesian_velocity) {
  return (chain.rod_rows * cartesian_velocity).cwiseQuotient(chain.rod_moment);
}

}  // namespace delta
