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

// Intersection of the spheres |P - S_i| = L. With a = S2 - S1, b = S3 - S1, n = a × b, the
// circumcentre of the centres is S1 + c, c = (|a|² (b × n) + |b|² (n × a)) / (2|n|²), and
// P = S1 + c + sqrt((L² - |c|²)/|n|²) n with n turned to +x (assembly mode of the home pose).
// One division and one square root. θ only names the pose in errors.
Eigen::Vector3d intersect_spheres(const Geometry& geometry, const std::array<Eigen::Vector3d, 3>& centres,
                                  const Eigen::Vector3d& theta) {
  const Eigen::Vector3d a = centres[1] - centres[0];
  const Eigen::Vector3d b = centres[2] - centres[0];
  const Eigen::Vector3d n = a.cross(b);
  const double n_squared = n.squaredNorm();
  if (!(n_squared > 1e-24)) {
    throw KinematicError(KinematicError::Kind::parallel_singularity,
                         "forward kinematics: arm tips are collinear at theta = " +
                             format_vector(theta, "rad"));
  }
  const double inverse_n_squared = 1.0 / n_squared;
  const Eigen::Vector3d c =
      (a.squaredNorm() * b.cross(n) + b.squaredNorm() * n.cross(a)) * (0.5 * inverse_n_squared);
  const double height_squared =
      (geometry.rod_length * geometry.rod_length - c.squaredNorm()) * inverse_n_squared;
  if (!(height_squared >= 0.0)) {
    throw KinematicError(KinematicError::Kind::out_of_workspace,
                         "forward kinematics: the rods cannot close at theta = " +
                             format_vector(theta, "rad"));
  }
  const double height = n.x() < 0.0 ? -std::sqrt(height_squared) : std::sqrt(height_squared);
  return centres[0] + c + height * n;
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
  std::array<Eigen::Vector3d, 3> centres;
  for (int arm = 0; arm < 3; ++arm) centres[arm] = sphere_centre(geometry, arm, theta[arm]);
  return intersect_spheres(geometry, centres, theta);
}

int solve_inverse_kinematics(const Geometry& geometry, const Eigen::Vector3d& position, Eigen::Vector3d& theta,
                             Eigen::Vector3d* cos_theta, Eigen::Vector3d* sin_theta) {
  // Arm i: |Q - R d_i| = L with Q = P + (r_p - r_b) u_i gives a cos θ + b sin θ = K,
  // a = Q·u_i, b = Q·e_x, K = (|Q|² + R² - L²) / (2R).
  const double r = geometry.disk_radius;
  const double l = geometry.rod_length;
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d q =
        position + (geometry.platform_radius - geometry.base_radius) * geometry.radial[arm];
    const double a = q.dot(geometry.radial[arm]);
    const double b = q.x();
    const double k = (q.squaredNorm() + r * r - l * l) / (2.0 * r);
    const double rho = std::sqrt(a * a + b * b);  // |a|, |b| < 1 m: no overflow to guard against
    if (!(rho > 0.0) || !(std::abs(k) <= rho)) return arm;
    const double ratio = k / rho;
    double angle = std::atan2(b, a) - std::acos(ratio);  // the home-pose branch: θ = φ - ψ
    if (angle <= -std::numbers::pi) angle += 2.0 * std::numbers::pi;
    if (angle > std::numbers::pi) angle -= 2.0 * std::numbers::pi;
    theta[arm] = angle;
    if (cos_theta) {  // cos(φ - ψ), sin(φ - ψ) from cos φ = a/ρ, sin φ = b/ρ, cos ψ = K/ρ, sin ψ >= 0
      const double cos_phi = a / rho, sin_phi = b / rho;
      const double sin_psi = std::sqrt(std::max((1.0 - ratio) * (1.0 + ratio), 0.0));
      (*cos_theta)[arm] = cos_phi * ratio + sin_phi * sin_psi;
      (*sin_theta)[arm] = sin_phi * ratio - cos_phi * sin_psi;
    }
  }
  return -1;
}

Eigen::Vector3d inverse_kinematics(const Geometry& geometry, const Eigen::Vector3d& position) {
  Eigen::Vector3d theta;
  const int arm = solve_inverse_kinematics(geometry, position, theta);
  if (arm >= 0) {
    throw KinematicError(KinematicError::Kind::out_of_workspace,
                         "inverse kinematics: position " + format_vector(position, "m") +
                             " is out of reach of arm " + std::to_string(arm + 1));
  }
  return theta;
}

ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta) {
  Eigen::Vector3d cos_theta, sin_theta;
  for (int arm = 0; arm < 3; ++arm) {
    cos_theta[arm] = std::cos(theta[arm]);
    sin_theta[arm] = std::sin(theta[arm]);
  }
  return evaluate_chain(geometry, theta, cos_theta, sin_theta);
}

ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta,
                          const Eigen::Vector3d& cos_theta, const Eigen::Vector3d& sin_theta) {
  return evaluate_chain(geometry, theta, cos_theta, sin_theta, nullptr);
}

ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& cos_theta,
                          const Eigen::Vector3d& sin_theta, const Eigen::Vector3d* position) {
  ChainState chain;
  chain.theta = theta;
  const double r = geometry.disk_radius;
  std::array<Eigen::Vector3d, 3> centres;
  for (int arm = 0; arm < 3; ++arm) {
    const double c = cos_theta[arm];
    const double s = sin_theta[arm];
    const Eigen::Vector3d& u = geometry.radial[arm];
    const Eigen::Vector3d d = c * u + s * kAxialDirection;
    chain.cos_theta[arm] = c;
    chain.sin_theta[arm] = s;
    chain.arm_direction.row(arm) = d.transpose();
    chain.arm_tangent.row(arm) = (-s * u + c * kAxialDirection).transpose();
    centres[arm] = (geometry.base_radius - geometry.platform_radius) * u + r * d;
  }
  chain.position = position ? *position : intersect_spheres(geometry, centres, theta);
  double serial = 1.0;
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d rod = chain.position - centres[arm];
    const double along_tangent = rod.dot(chain.arm_tangent.row(arm).transpose());
    chain.rod_rows.row(arm) = rod.transpose();
    chain.rod_moment[arm] = r * along_tangent;
    serial = std::min(serial, std::abs(along_tangent) / geometry.rod_length);
  }
  const double l = geometry.rod_length;
  // A⁻¹ by cofactors: columns r2×r3, r3×r1, r1×r2 over det A = r1·(r2×r3).
  const Eigen::Vector3d r1 = chain.rod_rows.row(0).transpose();
  const Eigen::Vector3d r2 = chain.rod_rows.row(1).transpose();
  const Eigen::Vector3d r3 = chain.rod_rows.row(2).transpose();
  const Eigen::Vector3d c23 = r2.cross(r3);
  const double determinant = r1.dot(c23);
  chain.parallel_measure = std::abs(determinant) / (l * l * l);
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
  const double inverse_determinant = 1.0 / determinant;
  chain.rod_rows_inverse.col(0) = c23 * inverse_determinant;
  chain.rod_rows_inverse.col(1) = r3.cross(r1) * inverse_determinant;
  chain.rod_rows_inverse.col(2) = r1.cross(r2) * inverse_determinant;
  chain.jacobian = chain.rod_rows_inverse * chain.rod_moment.asDiagonal();  // J = A⁻¹ B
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
  chain.jacobian_dot_dtheta = chain.rod_rows_inverse * w;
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
  return chain.rod_rows_inverse * rhs;
}

Eigen::Vector3d joint_velocity(const ChainState& chain, const Eigen::Vector3d& cartesian_velocity) {
  return (chain.rod_rows * cartesian_velocity).cwiseQuotient(chain.rod_moment);
}

}  // namespace delta
