#include "delta/sim/plant_kernel.hpp"

#include <algorithm>
#include <cmath>

#include "delta/cpu_dispatch.hpp"
#include "delta/sim/plant.hpp"

namespace delta {

namespace {

struct Vec {
  double x, y, z;
};
inline Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec operator*(double k, Vec a) { return {k * a.x, k * a.y, k * a.z}; }
inline double dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec cross(Vec a, Vec b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

}  // namespace

PlantKernel::PlantKernel(const Plant& plant) : applies_(!plant.hand) {
  const Geometry& g = plant.model.geometry;
  const BaseParameters& p = plant.model.parameters;
  r_ = g.disk_radius;
  l_ = g.rod_length;
  offset_ = g.base_radius - g.platform_radius;
  parallel_limit_ = kParallelSingularityTolerance * l_ * l_ * l_;
  serial_limit_ = kSerialSingularityTolerance * l_;
  mass_ = p.end_effector_mass;
  coupling_mass_ = p.rod_coupling;
  coupling_ = p.rod_coupling * g.disk_radius;
  weight_ = p.end_effector_mass_gravity * plant.model.gravity;
  coulomb_velocity_ = plant.actuator.coulomb_velocity;
  for (int i = 0; i < 3; ++i) {
    uy_[i] = g.radial[i].y();
    uz_[i] = g.radial[i].z();
    arm_inertia_[i] = p.arm_inertia + plant.actuator.rotor_inertia[i];
    arm_weight_[i] = plant.model.gravity * g.cos_arm_angle[i] * p.arm_gravity_moment;
    disk_weight_[i] = plant.model.gravity * g.cos_arm_angle[i] * p.disk_gravity_moment;
    viscous_[i] = plant.actuator.viscous_friction[i];
    coulomb_[i] = plant.actuator.coulomb_friction[i];
  }
}

DELTA_CLONED bool PlantKernel::acceleration(const Eigen::Vector3d& dtheta, const Eigen::Vector3d& cos_theta,
                               const Eigen::Vector3d& sin_theta, const Eigen::Vector3d& applied_torque,
                               Eigen::Vector3d& ddtheta) const {
  const double c[3] = {cos_theta[0], cos_theta[1], cos_theta[2]};
  const double s[3] = {sin_theta[0], sin_theta[1], sin_theta[2]};
  const double rate[3] = {dtheta[0], dtheta[1], dtheta[2]};
  Vec d[3], t[3], centre[3];  // d_i, d_i', S_i = (r_b - r_p) u_i + R d_i
  for (int i = 0; i < 3; ++i) {
    d[i] = {s[i], c[i] * uy_[i], c[i] * uz_[i]};
    t[i] = {c[i], -s[i] * uy_[i], -s[i] * uz_[i]};
    const double reach = offset_ + r_ * c[i];
    centre[i] = {r_ * s[i], reach * uy_[i], reach * uz_[i]};
  }

  // Forward kinematics: the spheres |P - S_i| = L meet at S_1 + c + h n (kinematics.cpp).
  const Vec a = centre[1] - centre[0], b = centre[2] - centre[0];
  const Vec n = cross(a, b);
  const double n_squared = dot(n, n);
  if (!(n_squared > 1e-24)) return false;
  const double inverse_n_squared = 1.0 / n_squared;
  const Vec circumcentre = (0.5 * inverse_n_squared) * (dot(a, a) * cross(b, n) + dot(b, b) * cross(n, a));
  const double height_squared = (l_ * l_ - dot(circumcentre, circumcentre)) * inverse_n_squared;
  if (!(height_squared >= 0.0)) return false;
  const double height = n.x < 0.0 ? -std::sqrt(height_squared) : std::sqrt(height_squared);
  const Vec position = centre[0] + circumcentre + height * n;

  // Rods r_i = P - S_i (the rows of A), B = diag(R r_i·d_i'), A⁻¹ by cofactors, J = A⁻¹ B.
  const Vec rod[3] = {position - centre[0], position - centre[1], position - centre[2]};
  double moment[3];
  bool serial = false;  // |r_i·d_i'|/L below the tolerance, for some i
  for (int i = 0; i < 3; ++i) {
    const double along = dot(rod[i], t[i]);
    moment[i] = r_ * along;
    serial = serial || std::abs(along) < serial_limit_;
  }
  const Vec cofactor[3] = {cross(rod[1], rod[2]), cross(rod[2], rod[0]), cross(rod[0], rod[1])};
  const double determinant = dot(rod[0], cofactor[0]);
  if (std::abs(determinant) < parallel_limit_ || serial) return false;
  const double inverse_determinant = 1.0 / determinant;
  Vec inverse[3], jac[3];  // columns of A⁻¹ and of J
  for (int j = 0; j < 3; ++j) {
    inverse[j] = inverse_determinant * cofactor[j];
    jac[j] = moment[j] * inverse[j];
  }

  // Ṗ = J θ̇; J̇ θ̇ = A⁻¹ w, w_i = -R (r_i·d_i) θ̇_i² - |Ṗ - R θ̇_i d_i'|².
  const Vec velocity = rate[0] * jac[0] + rate[1] * jac[1] + rate[2] * jac[2];
  double w[3];
  for (int i = 0; i < 3; ++i) {
    const double tip_speed = r_ * rate[i];
    const Vec rod_rate = velocity - tip_speed * t[i];
    w[i] = -tip_speed * rate[i] * dot(rod[i], d[i]) - dot(rod_rate, rod_rate);
  }
  const Vec jdot_dtheta = w[0] * inverse[0] + w[1] * inverse[1] + w[2] * inverse[2];

  // M = I_arm + n² J_m + m_e JᵀJ + k R (d'J + (d'J)ᵀ), symmetric; bias = Jᵀ (m_e J̇θ̇ + k Σ B̈) +
  // k R d' J̇θ̇ + G with Σ B̈ = -R Σ_j d_j θ̇_j² (dynamics.cpp).
  double m[3][3], bias[3];
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) m[i][j] = mass_ * dot(jac[i], jac[j]);
    m[i][i] += arm_inertia_[i];
    bias[i] = weight_ * jac[i].z - arm_weight_[i] * s[i] + disk_weight_[i] * c[i] + mass_ * dot(jac[i], jdot_dtheta);
  }
  if (coupling_ != 0.0) {  // the rigid model (the lumped one has k = 0)
    const Vec tips = (-r_ * coupling_mass_) *
                     ((rate[0] * rate[0]) * d[0] + (rate[1] * rate[1]) * d[1] + (rate[2] * rate[2]) * d[2]);
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) m[i][j] += coupling_ * (dot(t[i], jac[j]) + dot(t[j], jac[i]));
      bias[i] += dot(jac[i], tips) + coupling_ * dot(t[i], jdot_dtheta);
    }
  }
  double net[3];
  for (int i = 0; i < 3; ++i) {
    double friction = viscous_[i] * rate[i];
    if (coulomb_[i] != 0.0) friction += coulomb_[i] * std::tanh(rate[i] / coulomb_velocity_);
    net[i] = applied_torque[i] - friction - bias[i];
  }

  // M θ̈ = net by cofactors of the symmetric M.
  const double c00 = m[1][1] * m[2][2] - m[1][2] * m[1][2];
  const double c01 = m[0][2] * m[1][2] - m[0][1] * m[2][2];
  const double c02 = m[0][1] * m[1][2] - m[0][2] * m[1][1];
  const double c11 = m[0][0] * m[2][2] - m[0][2] * m[0][2];
  const double c12 = m[0][1] * m[0][2] - m[0][0] * m[1][2];
  const double c22 = m[0][0] * m[1][1] - m[0][1] * m[0][1];
  const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  if (!(det > 0.0)) return false;
  const double inverse_det = 1.0 / det;
  ddtheta[0] = (c00 * net[0] + c01 * net[1] + c02 * net[2]) * inverse_det;
  ddtheta[1] = (c01 * net[0] + c11 * net[1] + c12 * net[2]) * inverse_det;
  ddtheta[2] = (c02 * net[0] + c12 * net[1] + c22 * net[2]) * inverse_det;
  return true;
}

}  // namespace delta
