#include "delta/model/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include <Eigen/LU>

#include "delta/cpu_dispatch.hpp"
#include "delta/errors.hpp"
#include "delta/number_text.hpp"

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

// Why a pose has no usable chain. The hot functions report it instead of throwing (they have
// CPU clones, which must not throw: cpu_dispatch.hpp); their callers throw.
enum class PoseFailure { none, collinear_tips, rods_cannot_close, singular };

struct PoseStatus {
  PoseFailure failure = PoseFailure::none;
  double parallel_measure = 1;  // |det A|/L³ where it was computed
};

[[noreturn, gnu::cold]] void throw_pose_failure(PoseStatus status, const Eigen::Vector3d& theta,
                                                const Eigen::Vector3d& position) {
  switch (status.failure) {
    case PoseFailure::collinear_tips:
      throw KinematicError(KinematicError::Kind::parallel_singularity,
                           "forward kinematics: arm tips are collinear at theta = " + format_vector(theta, "rad"));
    case PoseFailure::rods_cannot_close:
      throw KinematicError(KinematicError::Kind::out_of_workspace,
                           "forward kinematics: the rods cannot close at theta = " + format_vector(theta, "rad"));
    case PoseFailure::none:
    case PoseFailure::singular:
      break;
  }
  if (status.parallel_measure < kParallelSingularityTolerance) {
    throw KinematicError(KinematicError::Kind::parallel_singularity,
                         "parallel singularity (rods nearly coplanar, |det A|/L^3 = " +
                             format_measurement(status.parallel_measure) + ") at theta = " + format_vector(theta, "rad") +
                             ", P = " + format_vector(position, "m"));
  }
  throw KinematicError(KinematicError::Kind::serial_singularity,
                       "serial singularity (a rod aligned with its arm) at theta = " + format_vector(theta, "rad") +
                           ", P = " + format_vector(position, "m"));
}

// Intersection of the spheres |P - S_i| = L. With a = S2 - S1, b = S3 - S1, n = a × b, the
// circumcentre of the centres is S1 + c, c = (|a|² (b × n) + |b|² (n × a)) / (2|n|²), and
// P = S1 + c + sqrt((L² - |c|²)/|n|²) n with n turned to +x (assembly mode of the home pose).
// One division and one square root.
[[gnu::always_inline]] inline PoseFailure intersect_spheres(const Geometry& geometry,
                                                            const std::array<Eigen::Vector3d, 3>& centres,
                                                            Eigen::Vector3d& position) {
  const Eigen::Vector3d a = centres[1] - centres[0];
  const Eigen::Vector3d b = centres[2] - centres[0];
  const Eigen::Vector3d n = a.cross(b);
  const double n_squared = n.squaredNorm();
  if (!(n_squared > 1e-24)) return PoseFailure::collinear_tips;
  const double inverse_n_squared = 1.0 / n_squared;
  const Eigen::Vector3d c =
      (a.squaredNorm() * b.cross(n) + b.squaredNorm() * n.cross(a)) * (0.5 * inverse_n_squared);
  const double height_squared =
      (geometry.rod_length * geometry.rod_length - c.squaredNorm()) * inverse_n_squared;
  if (!(height_squared >= 0.0)) return PoseFailure::rods_cannot_close;
  const double height = n.x() < 0.0 ? -std::sqrt(height_squared) : std::sqrt(height_squared);
  position = centres[0] + c + height * n;
  return PoseFailure::none;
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
  Eigen::Vector3d position;
  const PoseFailure failure = intersect_spheres(geometry, centres, position);
  if (failure != PoseFailure::none) throw_pose_failure({failure}, theta, position);
  return position;
}

namespace {
[[gnu::always_inline]] inline double atan2_core(double y, double x) {
  // The octant reduces the argument to z = low/high in [0, 1]; then atan z = atan(k/8) + atan u with
  // u = (z - k/8)/(1 + z k/8), |u| <= 1/16, and atan u by its Taylor series (truncation below
  // 1e-19 of u). One division where atan2 from libm takes about four times as long.
  static constexpr double kAtanEighths[9] = {0.0,                 0.12435499454676144, 0.24497866312686414,
                                             0.35877067027057225, 0.4636476090008061,  0.5585993153435624,
                                             0.6435011087932844,  0.7188299996216245,  0.7853981633974483};
  const double ax = std::abs(x), ay = std::abs(y);
  const bool steep = ay > ax;
  const double high = steep ? ay : ax, low = steep ? ax : ay;
  if (!(high > 0.0 && high <= std::numeric_limits<double>::max() && low >= 0.0)) {
    return std::atan2(y, x);  // a zero, an infinity or a NaN
  }
  const int k = static_cast<int>(low / high * 8.0 + 0.5);
  const double c = 0.125 * k;
  const double u = (low - c * high) / (high + c * low);
  const double u2 = u * u;
  const double atan_u =
      u + u * u2 * (-1.0 / 3 + u2 * (1.0 / 5 + u2 * (-1.0 / 7 + u2 * (1.0 / 9 + u2 * (-1.0 / 11 + u2 * (1.0 / 13))))));
  double angle = kAtanEighths[k] + atan_u;
  if (steep) angle = std::numbers::pi / 2 - angle;
  if (x < 0.0) angle = std::numbers::pi - angle;
  return std::signbit(y) ? -angle : angle;
}
}  // namespace

double quick_atan2(double y, double x) { return atan2_core(y, x); }

DELTA_CLONED int solve_inverse_kinematics(const Geometry& geometry, const Eigen::Vector3d& position, Eigen::Vector3d& theta,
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
    // θ = φ - ψ (the home-pose branch) with cos φ = a/ρ, sin φ = b/ρ, cos ψ = K/ρ, sin ψ >= 0:
    // cos θ and sin θ by the difference formulas, θ from them by one atan2, in (-π, π].
    const double inverse_rho = 1.0 / rho;
    const double ratio = k * inverse_rho;
    const double cos_phi = a * inverse_rho, sin_phi = b * inverse_rho;
    const double sin_psi = std::sqrt(std::max((1.0 - ratio) * (1.0 + ratio), 0.0));
    const double cos_angle = cos_phi * ratio + sin_phi * sin_psi;
    const double sin_angle = sin_phi * ratio - cos_phi * sin_psi;
    const double angle = atan2_core(sin_angle, cos_angle);  // inlined into the CPU clones
    theta[arm] = angle > -std::numbers::pi ? angle : std::numbers::pi;  // atan2(-0, x < 0) = -π
    if (cos_theta) {
      (*cos_theta)[arm] = cos_angle;
      (*sin_theta)[arm] = sin_angle;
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

namespace {
// cos and sin of θ_ref,i + δ from those of θ_ref,i and δ; the outputs may be the references.
[[gnu::always_inline]] inline void add_angle(int i, double cos_d, double sin_d, const Eigen::Vector3d& cos_reference,
                                             const Eigen::Vector3d& sin_reference, Eigen::Vector3d& cos_theta,
                                             Eigen::Vector3d& sin_theta) {
  const double c = cos_reference[i], s = sin_reference[i];
  cos_theta[i] = c * cos_d - s * sin_d;
  sin_theta[i] = s * cos_d + c * sin_d;
}
}  // namespace

DELTA_CLONED void trig_near(const Eigen::Vector3d& theta, const Eigen::Vector3d& reference, const Eigen::Vector3d& cos_reference,
               const Eigen::Vector3d& sin_reference, Eigen::Vector3d& cos_theta, Eigen::Vector3d& sin_theta) {
  // cos δ and sin δ by their Taylor series: for |δ| <= 0.05 the truncation is below 1e-17.
  double step[3];
  bool small = true;  // every |δ| <= 1/256 (a stage's usual step): the short series, whose next
  for (int i = 0; i < 3; ++i) {  // terms are below 5e-18, for the three at once
    step[i] = theta[i] - reference[i];
    small &= step[i] * step[i] <= 1.0 / 65536;
  }
  if (small) {
    for (int i = 0; i < 3; ++i) {
      const double d = step[i], d2 = d * d;
      const double cos_d = 1.0 + d2 * (-1.0 / 2 + d2 * (1.0 / 24));
      const double sin_d = d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120)));
      add_angle(i, cos_d, sin_d, cos_reference, sin_reference, cos_theta, sin_theta);
    }
    return;
  }
  for (int i = 0; i < 3; ++i) {
    const double d = theta[i] - reference[i];
    if (!(std::abs(d) <= 0.05)) {
      cos_theta[i] = std::cos(theta[i]);
      sin_theta[i] = std::sin(theta[i]);
      continue;
    }
    const double d2 = d * d;
    const double cos_d = 1.0 + d2 * (-1.0 / 2 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320))));
    const double sin_d = d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040 + d2 * (1.0 / 362880)))));
    add_angle(i, cos_d, sin_d, cos_reference, sin_reference, cos_theta, sin_theta);
  }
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

namespace {

// What a pose gives before any inverse: the arms' unit vectors, P, the rods r_i = P - S_i (the rows
// of A), r_i·d_i' (B = R diag of it) and det A with the two singularity measures. Written out by
// component in locals (u_i = (0, u_y, u_z) ⊥ e_x): this runs at every control tick.
struct Pose {
  double c[3], s[3], uy[3], uz[3];
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d rod[3];
  double along[3];          // r_i·d_i' [m]
  Eigen::Vector3d c23;      // r2 × r3
  double determinant = 0;   // det A = r1·(r2 × r3) [m³]
  double parallel = 0, serial = 0;
};

[[gnu::always_inline]] inline PoseStatus pose_at(const Geometry& geometry, const Eigen::Vector3d& cos_theta,
                                                 const Eigen::Vector3d& sin_theta, const Eigen::Vector3d* position,
                                                 Pose& pose) {
  const double r = geometry.disk_radius;
  const double l = geometry.rod_length;
  const double offset = geometry.base_radius - geometry.platform_radius;
  std::array<Eigen::Vector3d, 3> centres;
  for (int arm = 0; arm < 3; ++arm) {
    pose.c[arm] = cos_theta[arm];
    pose.s[arm] = sin_theta[arm];
    pose.uy[arm] = geometry.radial[arm].y();
    pose.uz[arm] = geometry.radial[arm].z();
    const double reach = offset + r * pose.c[arm];  // S_i = (r_b - r_p) u_i + R d_i
    centres[arm] = Eigen::Vector3d(r * pose.s[arm], reach * pose.uy[arm], reach * pose.uz[arm]);
  }
  if (position) {
    pose.position = *position;
  } else if (const PoseFailure failure = intersect_spheres(geometry, centres, pose.position);
             failure != PoseFailure::none) {
    return {failure};
  }
  for (int arm = 0; arm < 3; ++arm) {
    const Eigen::Vector3d rod = pose.position - centres[arm];
    pose.rod[arm] = rod;
    pose.along[arm] = pose.c[arm] * rod.x() - pose.s[arm] * (pose.uy[arm] * rod.y() + pose.uz[arm] * rod.z());
  }
  pose.c23 = pose.rod[1].cross(pose.rod[2]);
  pose.determinant = pose.rod[0].dot(pose.c23);
  pose.parallel = std::abs(pose.determinant) / (l * l * l);
  pose.serial = std::min({1.0, std::abs(pose.along[0]) / l, std::abs(pose.along[1]) / l, std::abs(pose.along[2]) / l});
  if (pose.parallel < kParallelSingularityTolerance || pose.serial < kSerialSingularityTolerance) {
    return {PoseFailure::singular, pose.parallel};
  }
  return {};
}

DELTA_CLONED PoseStatus chain_at(const Geometry& geometry, const Eigen::Vector3d& theta,
                                 const Eigen::Vector3d& cos_theta, const Eigen::Vector3d& sin_theta,
                                 const Eigen::Vector3d* position, ChainState& chain) {
  Pose pose;
  const PoseStatus status = pose_at(geometry, cos_theta, sin_theta, position, pose);
  chain.position = pose.position;
  if (status.failure != PoseFailure::none) return status;
  const double r = geometry.disk_radius;
  const double(&c)[3] = pose.c;
  const double(&s)[3] = pose.s;
  const double(&uy)[3] = pose.uy;
  const double(&uz)[3] = pose.uz;
  const Eigen::Vector3d &r1 = pose.rod[0], &r2 = pose.rod[1], &r3 = pose.rod[2];
  chain.theta = theta;
  chain.cos_theta = Eigen::Vector3d(c[0], c[1], c[2]);
  chain.sin_theta = Eigen::Vector3d(s[0], s[1], s[2]);
  chain.rod_rows << r1.transpose(), r2.transpose(), r3.transpose();
  chain.arm_direction << s[0], c[0] * uy[0], c[0] * uz[0],  // d_i = c u_i + s e_x
      s[1], c[1] * uy[1], c[1] * uz[1],                     //
      s[2], c[2] * uy[2], c[2] * uz[2];
  chain.arm_tangent << c[0], -s[0] * uy[0], -s[0] * uz[0],  // d_i' = -s u_i + c e_x
      c[1], -s[1] * uy[1], -s[1] * uz[1],                   //
      c[2], -s[2] * uy[2], -s[2] * uz[2];
  chain.rod_moment = Eigen::Vector3d(r * pose.along[0], r * pose.along[1], r * pose.along[2]);
  chain.parallel_measure = pose.parallel;
  chain.serial_measure = pose.serial;
  // A⁻¹ by cofactors: columns r2×r3, r3×r1, r1×r2 over det A; J = A⁻¹ B.
  const double inverse_determinant = 1.0 / pose.determinant;
  const Eigen::Vector3d a1 = pose.c23 * inverse_determinant, a2 = r3.cross(r1) * inverse_determinant,
                        a3 = r1.cross(r2) * inverse_determinant;
  chain.rod_rows_inverse << a1, a2, a3;
  chain.jacobian << a1 * chain.rod_moment[0], a2 * chain.rod_moment[1], a3 * chain.rod_moment[2];
  return status;
}

// A Ṗ = B θ̇ and A P̈ = B θ̈ + w (set_chain_velocity), B diagonal: no inverse of A.
DELTA_CLONED PoseStatus rates_at(const Geometry& geometry, const Eigen::Vector3d& cos_theta,
                                 const Eigen::Vector3d& sin_theta, const Eigen::Vector3d& position,
                                 const Eigen::Vector3d& velocity, const Eigen::Vector3d& acceleration,
                                 Eigen::Vector3d& dtheta, Eigen::Vector3d& ddtheta) {
  Pose pose;
  const PoseStatus status = pose_at(geometry, cos_theta, sin_theta, &position, pose);
  if (status.failure != PoseFailure::none) return status;
  const double r = geometry.disk_radius;
  for (int arm = 0; arm < 3; ++arm) {
    const double moment = r * pose.along[arm];
    const Eigen::Vector3d& rod = pose.rod[arm];
    const double rate = rod.dot(velocity) / moment;
    const Eigen::Vector3d d(pose.s[arm], pose.c[arm] * pose.uy[arm], pose.c[arm] * pose.uz[arm]);
    const Eigen::Vector3d d_prime(pose.c[arm], -pose.s[arm] * pose.uy[arm], -pose.s[arm] * pose.uz[arm]);
    const Eigen::Vector3d rod_rate = velocity - (r * rate) * d_prime;
    const double w = -r * rate * rate * rod.dot(d) - rod_rate.squaredNorm();
    dtheta[arm] = rate;
    ddtheta[arm] = (rod.dot(acceleration) - w) / moment;
  }
  return status;
}

}  // namespace

ChainState evaluate_chain(const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& cos_theta,
                          const Eigen::Vector3d& sin_theta, const Eigen::Vector3d* position) {
  ChainState chain;
  const PoseStatus status = chain_at(geometry, theta, cos_theta, sin_theta, position, chain);
  if (status.failure != PoseFailure::none) throw_pose_failure(status, theta, chain.position);
  return chain;
}

void joint_rates(const Geometry& geometry, const Eigen::Vector3d& theta, const Eigen::Vector3d& cos_theta,
                 const Eigen::Vector3d& sin_theta, const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                 const Eigen::Vector3d& acceleration, Eigen::Vector3d& dtheta, Eigen::Vector3d& ddtheta) {
  const PoseStatus status = rates_at(geometry, cos_theta, sin_theta, position, velocity, acceleration, dtheta, ddtheta);
  if (status.failure != PoseFailure::none) throw_pose_failure(status, theta, position);
}

DELTA_CLONED void set_chain_velocity(const Geometry& geometry, const Eigen::Vector3d& dtheta, ChainState& chain) {
  // Second derivative of |r_i|² = L², r_i = C_i - B_i:
  //   A P̈ = B θ̈ + w,  w_i = -R (r_i·d_i) θ̇_i² - |ṙ_i|²,  ṙ_i = Ṗ - R θ̇_i d_i',  so J̇ θ̇ = A⁻¹ w.
  const double r = geometry.disk_radius;
  const Eigen::Vector3d rate = dtheta;  // a copy: dtheta may be the chain's own
  const Eigen::Vector3d velocity = chain.jacobian * rate;
  Eigen::Vector3d w;
  for (int arm = 0; arm < 3; ++arm) {
    const double tip_speed = r * rate[arm];
    const Eigen::Vector3d rod_rate = velocity - tip_speed * chain.arm_tangent.row(arm).transpose();
    w[arm] = -tip_speed * rate[arm] * chain.rod_rows.row(arm).dot(chain.arm_direction.row(arm)) -
             rod_rate.squaredNorm();
  }
  chain.dtheta = rate;
  chain.velocity = velocity;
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

DELTA_CLONED Eigen::Vector3d joint_velocity(const ChainState& chain, const Eigen::Vector3d& cartesian_velocity) {
  return (chain.rod_rows * cartesian_velocity).cwiseQuotient(chain.rod_moment);
}

}  // namespace delta
